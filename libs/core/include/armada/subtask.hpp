#pragma once
/// Sub-tasks for the redundant law: phi(q, qd) is projected into the null space of J
/// (eq. 6), so it shapes self-motion without disturbing the end effector.
#include <Eigen/Core>
#include <memory>

namespace armada {

class subtask {
public:
  virtual ~subtask() = default;
  /// phi and dphi/dt at (q, qd); all vectors of size n. Must not allocate.
  virtual void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                        Eigen::Ref<Eigen::VectorXd> phi, Eigen::Ref<Eigen::VectorXd> phi_dot) const = 0;
};

struct subtask_config {
  enum class kind {
    none,             ///< phi = 0
    paper_eq22,       ///< eq. (22), n = 3 only
    linear,           ///< phi = K q + offset
    joint_centering,  ///< phi = -gain (q - center): pulls joints toward a preferred posture
  };
  kind type = kind::none;
  Eigen::MatrixXd K;         ///< linear: n x n
  Eigen::VectorXd offset;    ///< linear: n (empty = 0)
  double gain = 1.0;         ///< joint_centering
  Eigen::VectorXd center;    ///< joint_centering: n (empty = 0)
};

/// phi = K q + offset, phi_dot = K qd.
class linear_subtask final : public subtask {
public:
  linear_subtask(Eigen::MatrixXd K, Eigen::VectorXd offset);
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                Eigen::Ref<Eigen::VectorXd> phi, Eigen::Ref<Eigen::VectorXd> phi_dot) const override;

private:
  Eigen::MatrixXd K_;
  Eigen::VectorXd offset_;
};

/// The matrix K of eq. (22): phi = -2 (q3 - q2 + 0.5 q1) (1, -1, 1).
Eigen::MatrixXd paper_eq22_matrix();

/// Builds the sub-task for an n-joint arm. Throws input_error on wrong sizes.
std::unique_ptr<subtask> make_subtask(const subtask_config& c, int n);

}  // namespace armada
