#include "armada/subtask.hpp"

#include "armada/error.hpp"

namespace armada {

linear_subtask::linear_subtask(Eigen::MatrixXd K, Eigen::VectorXd offset) : K_(std::move(K)), offset_(std::move(offset)) {}

void linear_subtask::evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                              Eigen::Ref<Eigen::VectorXd> phi, Eigen::Ref<Eigen::VectorXd> phi_dot) const {
  phi = offset_;
  phi.noalias() += K_ * q;
  phi_dot.noalias() = K_ * qd;
}

Eigen::MatrixXd paper_eq22_matrix() {
  Eigen::MatrixXd K(3, 3);
  const Eigen::RowVector3d c(0.5, -1.0, 1.0);  // q3 - q2 + 0.5 q1
  K.row(0) = -2.0 * c;
  K.row(1) = 2.0 * c;
  K.row(2) = -2.0 * c;
  return K;
}

std::unique_ptr<subtask> make_subtask(const subtask_config& c, int n) {
  const auto sz = static_cast<Eigen::Index>(n);
  auto vec_or_zero = [&](const Eigen::VectorXd& v, const char* what) {
    if (v.size() == 0) return Eigen::VectorXd(Eigen::VectorXd::Zero(sz));
    if (v.size() != sz)
      throw input_error(std::string("subtask: ") + what + " has " + std::to_string(v.size()) + " entries, expected " + std::to_string(n));
    if (!v.allFinite()) throw input_error(std::string("subtask: ") + what + " must be finite");
    return v;
  };
  switch (c.type) {
    case subtask_config::kind::none:
      return std::make_unique<linear_subtask>(Eigen::MatrixXd::Zero(sz, sz), Eigen::VectorXd::Zero(sz));
    case subtask_config::kind::paper_eq22:
      if (n != 3) throw input_error("subtask: paper_eq22 is defined for 3 joints, this arm has " + std::to_string(n));
      return std::make_unique<linear_subtask>(paper_eq22_matrix(), Eigen::VectorXd::Zero(3));
    case subtask_config::kind::linear:
      if (c.K.rows() != sz || c.K.cols() != sz)
        throw input_error("subtask: K must be " + std::to_string(n) + "x" + std::to_string(n));
      if (!c.K.allFinite()) throw input_error("subtask: K must be finite");
      return std::make_unique<linear_subtask>(c.K, vec_or_zero(c.offset, "offset"));
    case subtask_config::kind::joint_centering: {
      if (!std::isfinite(c.gain) || c.gain < 0.0) throw input_error("subtask: gain must be finite and >= 0");
      const Eigen::VectorXd center = vec_or_zero(c.center, "center");
      return std::make_unique<linear_subtask>(-c.gain * Eigen::MatrixXd::Identity(sz, sz), c.gain * center);
    }
  }
  ARMADA_INVARIANT(false);
}

}  // namespace armada
