#include "armada/leader.hpp"

#include <algorithm>
#include <cmath>

#include "armada/error.hpp"

namespace armada {

Eigen::MatrixXd exosystem::S() const {
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(dim(), dim());
  for (std::size_t k = 0; k < omega.size(); ++k) {
    const auto a = static_cast<Eigen::Index>(constant_states + 2 * static_cast<int>(k));
    s(a, a + 1) = omega[k];
    s(a + 1, a) = -omega[k];
  }
  return s;
}

Eigen::MatrixXd exosystem::transition(double dt) const {
  Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(dim(), dim());
  for (std::size_t k = 0; k < omega.size(); ++k) {
    const auto a = static_cast<Eigen::Index>(constant_states + 2 * static_cast<int>(k));
    const double c = std::cos(omega[k] * dt), s = std::sin(omega[k] * dt);
    // d/dt (sin wt, cos wt) = w (cos wt, -sin wt): the block rotates by -w dt.
    phi(a, a) = c;
    phi(a, a + 1) = s;
    phi(a + 1, a) = -s;
    phi(a + 1, a + 1) = c;
  }
  return phi;
}

exo_vector exosystem::state_at(double t) const {
  exo_vector v(dim());
  for (int k = 0; k < constant_states; ++k) v[k] = 1.0;
  for (std::size_t k = 0; k < omega.size(); ++k) {
    const auto a = static_cast<Eigen::Index>(constant_states + 2 * static_cast<int>(k));
    v[a] = std::sin(omega[k] * t);
    v[a + 1] = std::cos(omega[k] * t);
  }
  return v;
}

leader_sample exosystem::output(const exo_vector& v) const {
  ARMADA_INVARIANT(v.size() == dim());
  leader_sample s;
  s.x.noalias() = C * v;
  // S v and S^2 v without forming S: zero on constants, per oscillator (w c, -w s) and
  // (-w^2 s, -w^2 c).
  exo_vector sv = exo_vector::Zero(dim()), s2v = exo_vector::Zero(dim());
  for (std::size_t k = 0; k < omega.size(); ++k) {
    const auto a = static_cast<Eigen::Index>(constant_states + 2 * static_cast<int>(k));
    const double w = omega[k];
    sv[a] = w * v[a + 1];
    sv[a + 1] = -w * v[a];
    s2v[a] = -w * w * v[a];
    s2v[a + 1] = -w * w * v[a + 1];
  }
  s.xd.noalias() = C * sv;
  s.xdd.noalias() = C * s2v;
  s.v = v;
  return s;
}

leader_sample paper_eq21_leader::at(sim_time time) const {
  const double t = time.seconds();
  leader_sample s;
  s.x = {4.2 + 0.76 * std::sin(0.5 * t), 3.6 + 0.3 * std::cos(t)};
  s.xd = {0.38 * std::cos(0.5 * t), -0.3 * std::sin(t)};
  s.xdd = {-0.19 * std::sin(0.5 * t), -0.3 * std::cos(t)};
  s.v.resize(5);
  s.v << 1.0, std::sin(0.5 * t), std::cos(0.5 * t), std::sin(t), std::cos(t);
  return s;
}

std::optional<exosystem> paper_eq21_leader::exosystem() const {
  armada::exosystem e;
  e.constant_states = 1;
  e.omega = {0.5, 1.0};
  e.C.setZero(2, 5);
  e.C(0, 0) = 4.2;
  e.C(1, 0) = 3.6;
  e.C(0, 1) = 0.76;  // 0.76 sin 0.5t
  e.C(1, 4) = 0.3;   // 0.3 cos t
  return e;
}

leader_sample constant_leader::at(sim_time) const {
  leader_sample s;
  s.x = p_;
  s.v = exo_vector::Ones(1);
  return s;
}

std::optional<exosystem> constant_leader::exosystem() const {
  armada::exosystem e;
  e.constant_states = 1;
  e.C = p_;
  return e;
}

sinusoid_leader::sinusoid_leader(Eigen::Vector2d offset, std::vector<sinusoid_term> terms)
    : offset_(std::move(offset)), terms_(std::move(terms)) {
  // One oscillator per distinct |omega| > 0. A sin(w t + ph) = A cos(ph) sgn(w) sin(|w| t)
  // + A sin(ph) cos(|w| t).
  exo_.constant_states = 1;
  for (const auto& term : terms_) {
    const double w = std::abs(term.omega);
    if (w > 0 && std::find(exo_.omega.begin(), exo_.omega.end(), w) == exo_.omega.end()) exo_.omega.push_back(w);
  }
  if (exo_.dim() > max_exo_states)
    throw input_error("leader: at most " + std::to_string((max_exo_states - 1) / 2) + " distinct frequencies, got " +
                      std::to_string(exo_.omega.size()));
  exo_.C.setZero(2, exo_.dim());
  exo_.C.col(0) = offset_;
  for (const auto& term : terms_)
    for (int k = 0; k < 2; ++k) {
      const double A = term.amplitude[k], ph = term.phase[k];
      if (term.omega == 0.0) {
        exo_.C(k, 0) += A * std::sin(ph);
        continue;
      }
      const double w = std::abs(term.omega), sgn = term.omega > 0 ? 1.0 : -1.0;
      const auto a = 1 + 2 * (std::find(exo_.omega.begin(), exo_.omega.end(), w) - exo_.omega.begin());
      exo_.C(k, a) += A * std::cos(ph) * sgn;
      exo_.C(k, a + 1) += A * std::sin(ph);
    }
}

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
  s.v = exo_.state_at(t);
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
