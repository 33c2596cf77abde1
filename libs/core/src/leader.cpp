#include "armada/leader.hpp"

#include <cmath>

#include "armada/error.hpp"

namespace armada {

leader_sample paper_eq21_leader::at(sim_time time) const {
  const double t = time.seconds();
  leader_sample s;
  s.x = {4.2 + 0.76 * std::sin(0.5 * t), 3.6 + 0.3 * std::cos(t)};
  s.xd = {0.38 * std::cos(0.5 * t), -0.3 * std::sin(t)};
  s.xdd = {-0.19 * std::sin(0.5 * t), -0.3 * std::cos(t)};
  return s;
}

leader_sample constant_leader::at(sim_time) const {
  leader_sample s;
  s.x = p_;
  return s;
}

sinusoid_leader::sinusoid_leader(Eigen::Vector2d offset, std::vector<sinusoid_term> terms)
    : offset_(std::move(offset)), terms_(std::move(terms)) {}

leader_sample sinusoid_leader::at(sim_time time) const {
  const double t = time.seconds();
  leader_sample s;
  s.x = offset_;
  for (const auto& term : terms_)
    for (int k = 0; k < 2; ++k) {
      const double arg = term.omega * t + term.phase[k];
      const double a = term.amplitude[k];
      s.x[k] += a * std::sin(arg);
      s.xd[k] += a * term.omega * std::cos(arg);
      s.xdd[k] -= a * term.omega * term.omega * std::sin(arg);
    }
  return s;
}

std::unique_ptr<leader_trajectory> make_leader(const leader_config& c) {
  if (!c.position.allFinite()) throw input_error("leader: position must be finite");
  switch (c.type) {
    case leader_config::kind::paper_eq21: return std::make_unique<paper_eq21_leader>();
    case leader_config::kind::constant: return std::make_unique<constant_leader>(c.position);
    case leader_config::kind::sinusoids:
      for (const auto& t : c.terms)
        if (!t.amplitude.allFinite() || !std::isfinite(t.omega) || !t.phase.allFinite())
          throw input_error("leader: sinusoid terms must be finite");
      return std::make_unique<sinusoid_leader>(c.position, c.terms);
  }
  ARMADA_INVARIANT(false);
}

}  // namespace armada
