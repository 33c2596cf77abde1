#pragma once
/// Leader trajectories x_d(t) in the task plane, with exact first and second derivatives,
/// and, for leaders that a known linear exosystem generates, that exosystem's state v(t).
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armada/sim_time.hpp"

namespace armada {

/// Largest exosystem state: 2 constant states plus 7 frequencies.
inline constexpr int max_exo_states = 16;
/// An exosystem state: dynamic size, fixed capacity (no heap allocation on copy).
using exo_vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_exo_states, 1>;

struct leader_sample {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();    ///< x_d [m]
  Eigen::Vector2d xd = Eigen::Vector2d::Zero();   ///< dx_d/dt [m/s]
  Eigen::Vector2d xdd = Eigen::Vector2d::Zero();  ///< d2x_d/dt2 [m/s^2]
  /// The exosystem state v(t) (see `exosystem`), what the distributed leader observer
  /// needs from the leader; empty for leaders without an exosystem.
  exo_vector v;
};

/// A known linear exosystem  dv/dt = S v,  x_d = C v,  made of `constant_states` states
/// with zero dynamics followed by one oscillator (sin w t, cos w t) per entry w of `omega`
/// (w > 0, distinct), whose block of S is [[0, w], [-w, 0]]. Every leader here (a sum of
/// sinusoids on an offset, eq. 21 included) is of this form; S is skew-symmetric, so
/// exp(S dt) is a rotation and is computed exactly.
struct exosystem {
  int constant_states = 0;
  std::vector<double> omega;                    ///< [rad/s]
  Eigen::Matrix<double, 2, Eigen::Dynamic> C;   ///< 2 x dim()

  int dim() const { return constant_states + 2 * static_cast<int>(omega.size()); }
  /// S: dim() x dim().
  Eigen::MatrixXd S() const;
  /// exp(S dt): dim() x dim(), exactly (rotation blocks).
  Eigen::MatrixXd transition(double dt) const;
  /// v(t) of the solution with v(0) = (1 .. 1 for constants, then (0, 1) per oscillator),
  /// i.e. (1.., sin w t, cos w t, ...): the state that C maps to the leader's x_d(t).
  exo_vector state_at(double t) const;
  /// (C v, C S v, C S^2 v): x_d, its velocity and acceleration for state v (size dim()).
  leader_sample output(const exo_vector& v) const;
};

/// One term A_k sin(omega t + phase_k) per task coordinate k.
struct sinusoid_term {
  Eigen::Vector2d amplitude = Eigen::Vector2d::Zero();  ///< [m]
  double omega = 0.0;                                    ///< [rad/s]
  Eigen::Vector2d phase = Eigen::Vector2d::Zero();      ///< [rad]
};

struct leader_config {
  enum class kind { paper_eq21, constant, sinusoids };
  kind type = kind::paper_eq21;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< constant point, or the offset of sinusoids
  std::vector<sinusoid_term> terms;                    ///< sinusoids only
};

class leader_trajectory {
public:
  virtual ~leader_trajectory() = default;
  /// x_d, its derivatives and, if the leader has an exosystem, v(t), at time t.
  virtual leader_sample at(sim_time t) const = 0;
  /// The exosystem that generates this leader, if it is one of known linear form.
  virtual std::optional<armada::exosystem> exosystem() const { return std::nullopt; }
};

/// Paper eq. (21): x_d = (4.2 + 0.76 sin(0.5 t), 3.6 + 0.3 cos t), with the second
/// derivative the paper omits (-0.19 sin(0.5 t), -0.3 cos t; docs/paper-errata.md E7).
/// Its exosystem: v = (1, sin 0.5t, cos 0.5t, sin t, cos t).
class paper_eq21_leader final : public leader_trajectory {
public:
  leader_sample at(sim_time t) const override;
  std::optional<armada::exosystem> exosystem() const override;
};

/// Its exosystem: v = (1), C = p.
class constant_leader final : public leader_trajectory {
public:
  explicit constant_leader(Eigen::Vector2d p) : p_(std::move(p)) {}
  leader_sample at(sim_time t) const override;
  std::optional<armada::exosystem> exosystem() const override;

private:
  Eigen::Vector2d p_;
};

/// x_d(t) = offset + sum_k A_k sin(omega_k t + phase_k). Its exosystem has one constant
/// state and one oscillator per distinct |omega_k| > 0 (terms of equal |omega| share it;
/// omega = 0 terms are constants). Throws input_error (from the constructor) if there are
/// more distinct frequencies than an exo_vector holds.
class sinusoid_leader final : public leader_trajectory {
public:
  sinusoid_leader(Eigen::Vector2d offset, std::vector<sinusoid_term> terms);
  leader_sample at(sim_time t) const override;
  std::optional<armada::exosystem> exosystem() const override { return exo_; }

private:
  Eigen::Vector2d offset_;
  std::vector<sinusoid_term> terms_;
  armada::exosystem exo_;
};

/// Throws input_error on non-finite values.
std::unique_ptr<leader_trajectory> make_leader(const leader_config& c);

}  // namespace armada
