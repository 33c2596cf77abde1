#include "armada/services/wire.hpp"

namespace armada::svc {

std::optional<reject> check_joint(const armada_JointState& s, int n) {
  if (s.header.sender_id != s.id) return reject::unknown_sender;
  if (s.q._length != static_cast<std::uint32_t>(n) || s.q_dot._length != static_cast<std::uint32_t>(n))
    return reject::wrong_dimension;
  if (!all_finite(s.q) || !all_finite(s.q_dot)) return reject::not_finite;
  return std::nullopt;
}

std::optional<reject> check_ee(const armada_EndEffectorState& s) {
  if (s.header.sender_id != s.id) return reject::unknown_sender;
  if (s.x._length != 2 || s.x_dot._length != 2) return reject::wrong_dimension;
  if (!all_finite(s.x) || !all_finite(s.x_dot)) return reject::not_finite;
  return std::nullopt;
}

std::optional<reject> check_leader(const armada_LeaderState& s, std::uint32_t sender) {
  if (s.header.sender_id != sender) return reject::unknown_sender;
  if (s.x_d._length != 2 || s.xd_dot._length != 2 || s.xd_ddot._length != 2 || s.v._length > max_exo_states)
    return reject::wrong_dimension;
  if (!all_finite(s.x_d) || !all_finite(s.xd_dot) || !all_finite(s.xd_ddot) || !all_finite(s.v)) return reject::not_finite;
  return std::nullopt;
}

std::optional<reject> check_torque(const armada_TorqueCommand& s, int n) {
  if (s.header.sender_id != s.id) return reject::unknown_sender;
  if (s.tau._length != static_cast<std::uint32_t>(n)) return reject::wrong_dimension;
  if (!s.diverged && !all_finite(s.tau)) return reject::not_finite;  // a diverged controller's last output may be NaN
  return std::nullopt;
}

leader_sample to_leader(const armada_LeaderState& s) {
  leader_sample L;
  L.x = {s.x_d._buffer[0], s.x_d._buffer[1]};
  L.xd = {s.xd_dot._buffer[0], s.xd_dot._buffer[1]};
  L.xdd = {s.xd_ddot._buffer[0], s.xd_ddot._buffer[1]};
  L.v = as_eigen(s.v);
  return L;
}

joint_payload to_joint(const armada_JointState& s) {
  return {as_eigen(s.q), as_eigen(s.q_dot), s.diverged};
}

ee_payload to_ee(const armada_EndEffectorState& s) {
  return {{s.x._buffer[0], s.x._buffer[1]}, {s.x_dot._buffer[0], s.x_dot._buffer[1]}};
}

torque_payload to_torque(const armada_TorqueCommand& s) { return {as_eigen(s.tau), s.diverged}; }

}  // namespace armada::svc
