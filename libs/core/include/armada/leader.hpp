#pragma once
/// Leader trajectories x_d(t) in the task plane, with exact first and second derivatives.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "armada/sim_time.hpp"

namespace armada {

struct leader_sample {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();    ///< x_d [m]
  Eigen::Vector2d xd = Eigen::Vector2d::Zero();   ///< dx_d/dt [m/s]
  Eigen::Vector2d xdd = Eigen::Vector2d::Zero();  ///< d2x_d/dt2 [m/s^2]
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
  virtual leader_sample at(sim_time t) const = 0;
};

/// Paper eq. (21): x_d = (4.2 + 0.76 sin(0.5 t), 3.6 + 0.3 cos t), with ERRATA item 7's
/// second derivative (-0.19 sin(0.5 t), -0.3 cos t).
class paper_eq21_leader final : public leader_trajectory {
public:
  leader_sample at(sim_time t) const override;
};

class constant_leader final : public leader_trajectory {
public:
  explicit constant_leader(Eigen::Vector2d p) : p_(std::move(p)) {}
  leader_sample at(sim_time t) const override;

private:
  Eigen::Vector2d p_;
};

/// x_d(t) = offset + sum_k A_k sin(omega_k t + phase_k).
class sinusoid_leader final : public leader_trajectory {
public:
  sinusoid_leader(Eigen::Vector2d offset, std::vector<sinusoid_term> terms);
  leader_sample at(sim_time t) const override;

private:
  Eigen::Vector2d offset_;
  std::vector<sinusoid_term> terms_;
};

/// Throws input_error on non-finite values.
std::unique_ptr<leader_trajectory> make_leader(const leader_config& c);

}  // namespace armada
