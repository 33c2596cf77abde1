#include "armada/planar_arm.hpp"

#include <cmath>
#include <string>

#include "armada/error.hpp"

namespace armada {

namespace {

std::string num(double v) { return std::to_string(v); }

/// In place: row i += row i+1 (from the bottom), then column j += column j+1. Turns a
/// phi-space matrix D into T^T D T with T the lower-triangular matrix of ones.
void reverse_cumsum_both(Eigen::Ref<Eigen::MatrixXd> A) {
  const Eigen::Index n = A.rows();
  for (Eigen::Index i = n - 2; i >= 0; --i) A.row(i) += A.row(i + 1);
  for (Eigen::Index j = n - 2; j >= 0; --j) A.col(j) += A.col(j + 1);
}

void reverse_cumsum(Eigen::Ref<Eigen::VectorXd> v) {
  for (Eigen::Index i = v.size() - 2; i >= 0; --i) v[i] += v[i + 1];
}

void cumsum(const Eigen::Ref<const Eigen::VectorXd>& in, Eigen::Ref<Eigen::VectorXd> out) {
  double acc = 0.0;
  for (Eigen::Index i = 0; i < in.size(); ++i) out[i] = (acc += in[i]);
}

}  // namespace

/// Read access to the model's private layout for the free functions below.
struct arm_access {
  static const Eigen::Vector2d& ghat(const planar_arm& m) { return m.ghat_; }
};

planar_arm::planar_arm(std::vector<double> lengths, Eigen::Vector2d gravity)
    : n_(static_cast<int>(lengths.size())), l_(std::move(lengths)), g_(gravity) {
  if (n_ < 2) throw input_error("planar arm needs at least 2 links, got " + std::to_string(n_));
  for (std::size_t a = 0; a < l_.size(); ++a)
    if (!(std::isfinite(l_[a]) && l_[a] > 0.0))
      throw input_error("link " + std::to_string(a + 1) + " length must be positive and finite, got " + num(l_[a]));
  if (!g_.allFinite()) throw input_error("gravity must be finite");
  npairs_ = n_ * (n_ - 1) / 2;
  np_ = 3 * n_ + npairs_;
  const double gn = g_.norm();
  ghat_ = gn > 0.0 ? Eigen::Vector2d(g_ / gn) : Eigen::Vector2d::Zero();
  pair_index_.assign(static_cast<std::size_t>(n_ * n_), -1);
  int idx = 1;  // Z_1 occupies index 0
  for (int d = 1; d < n_; ++d)
    for (int a = 0; a + d < n_; ++a) {
      pair_index_[static_cast<std::size_t>(a * n_ + a + d)] = idx;
      pair_index_[static_cast<std::size_t>((a + d) * n_ + a)] = idx;
      ++idx;
    }
  ARMADA_INVARIANT(idx == npairs_ + 1);
}

Eigen::VectorXd planar_arm::theta(const arm_params& p) const {
  const auto n = static_cast<std::size_t>(n_);
  if (p.links.size() != n)
    throw input_error("arm has " + std::to_string(p.links.size()) + " links, model expects " + std::to_string(n_));
  if (p.friction.size() != n)
    throw input_error("friction has " + std::to_string(p.friction.size()) + " entries, expected " + std::to_string(n_));
  for (std::size_t a = 0; a < n; ++a) {
    const auto& k = p.links[a];
    const std::string where = "link " + std::to_string(a + 1) + ": ";
    if (!(std::isfinite(k.mass) && k.mass > 0.0)) throw input_error(where + "mass must be positive, got " + num(k.mass));
    if (!std::isfinite(k.com)) throw input_error(where + "com must be finite, got " + num(k.com));
    if (!(std::isfinite(k.inertia) && k.inertia >= 0.0))
      throw input_error(where + "inertia must be non-negative, got " + num(k.inertia));
    if (k.length != l_[a]) throw input_error(where + "length differs from the model's");
    if (!(std::isfinite(p.friction[a]) && p.friction[a] >= 0.0))
      throw input_error("friction " + std::to_string(a + 1) + " must be non-negative, got " + num(p.friction[a]));
  }
  std::vector<double> z(n), w(n);
  double mass_beyond = 0.0;  // sum of masses of links after a
  for (std::size_t a = n; a-- > 0;) {
    const auto& k = p.links[a];
    z[a] = k.inertia + k.mass * k.com * k.com + l_[a] * l_[a] * mass_beyond;
    w[a] = k.mass * k.com + l_[a] * mass_beyond;
    mass_beyond += k.mass;
  }
  Eigen::VectorXd th(np_);
  double Z = 0.0;
  for (int a = n_ - 1; a >= 0; --a) th[index_Z(a)] = (Z += z[static_cast<std::size_t>(a)]);
  for (int a = 0; a < n_; ++a)
    for (int b = a + 1; b < n_; ++b) th[index_pair(a, b)] = l_[static_cast<std::size_t>(a)] * w[static_cast<std::size_t>(b)];
  const double gn = g_.norm();
  for (int a = 0; a < n_; ++a) {
    th[index_gravity(a)] = gn * w[static_cast<std::size_t>(a)];
    th[index_friction(a)] = p.friction[static_cast<std::size_t>(a)];
  }
  return th;
}

arm_workspace::arm_workspace(const planar_arm& m)
    : model(&m), phi(m.dof()), sphi(m.dof()), cphi(m.dof()), omega(m.dof()), rho(m.dof()), rhod(m.dof()),
      h(m.dof()), M(m.dof(), m.dof()), llt(m.dof()), rhs(m.dof()) {
  set_angles(Eigen::VectorXd::Zero(m.dof()));
  M.setIdentity();
  llt.compute(M);
}

void arm_workspace::set_angles(const Eigen::Ref<const Eigen::VectorXd>& q) {
  cumsum(q, phi);
  for (Eigen::Index a = 0; a < phi.size(); ++a) {
    sphi[a] = std::sin(phi[a]);
    cphi[a] = std::cos(phi[a]);
  }
}

void forward_kinematics(const arm_workspace& ws, Eigen::Ref<Eigen::Vector2d> x) {
  const auto& l = ws.model->lengths();
  x.setZero();
  for (Eigen::Index a = 0; a < ws.phi.size(); ++a) {
    x[0] -= l[static_cast<std::size_t>(a)] * ws.sphi[a];
    x[1] += l[static_cast<std::size_t>(a)] * ws.cphi[a];
  }
}

void jacobian(const arm_workspace& ws, Eigen::Ref<Eigen::MatrixXd> J) {
  const auto& l = ws.model->lengths();
  const Eigen::Index n = ws.phi.size();
  double j0 = 0.0, j1 = 0.0;
  for (Eigen::Index a = n - 1; a >= 0; --a) {
    j0 -= l[static_cast<std::size_t>(a)] * ws.cphi[a];
    j1 -= l[static_cast<std::size_t>(a)] * ws.sphi[a];
    J(0, a) = j0;
    J(1, a) = j1;
  }
}

void jacobian_dot(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::MatrixXd> Jdot) {
  const auto& l = ws.model->lengths();
  const Eigen::Index n = ws.phi.size();
  cumsum(qd, ws.omega);
  double j0 = 0.0, j1 = 0.0;
  for (Eigen::Index a = n - 1; a >= 0; --a) {
    const double lw = l[static_cast<std::size_t>(a)] * ws.omega[a];
    j0 += lw * ws.sphi[a];
    j1 -= lw * ws.cphi[a];
    Jdot(0, a) = j0;
    Jdot(1, a) = j1;
  }
}

namespace {

// Theta accessors in phi-space terms.
inline double z_of(const planar_arm& m, const Eigen::Ref<const Eigen::VectorXd>& th, int a) {
  return a + 1 < m.dof() ? th[m.index_Z(a)] - th[m.index_Z(a + 1)] : th[m.index_Z(a)];
}
inline double cos_diff(const arm_workspace& ws, Eigen::Index a, Eigen::Index b) {
  return ws.cphi[a] * ws.cphi[b] + ws.sphi[a] * ws.sphi[b];
}
inline double sin_diff(const arm_workspace& ws, Eigen::Index a, Eigen::Index b) {
  return ws.sphi[a] * ws.cphi[b] - ws.cphi[a] * ws.sphi[b];
}
inline double gravity_shape(const arm_workspace& ws, const Eigen::Vector2d& ghat, Eigen::Index a) {
  return ghat[0] * ws.cphi[a] + ghat[1] * ws.sphi[a];
}

/// tau = T^T h + F p with h_a = z_a rhod_a + sum_b c_ab [cos(phi_a-phi_b) rhod_b +
/// sin(phi_a-phi_b) omega_b rho_b] + g w_a (ghat . dU shape). `with_pd` false means pd = 0.
void generalised_force(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                       const Eigen::Ref<const Eigen::VectorXd>& p, const Eigen::Ref<const Eigen::VectorXd>* pd,
                       const Eigen::Ref<const Eigen::VectorXd>& th, Eigen::Ref<Eigen::VectorXd> tau) {
  const planar_arm& m = *ws.model;
  const int n = m.dof();
  const Eigen::Vector2d& ghat = arm_access::ghat(m);
  cumsum(qd, ws.omega);
  cumsum(p, ws.rho);
  if (pd) cumsum(*pd, ws.rhod); else ws.rhod.setZero();
  for (int a = 0; a < n; ++a) {
    double h = z_of(m, th, a) * ws.rhod[a] + th[m.index_gravity(a)] * gravity_shape(ws, ghat, a);
    for (int b = 0; b < n; ++b) {
      if (b == a) continue;
      h += th[m.index_pair(a, b)] * (cos_diff(ws, a, b) * ws.rhod[b] + sin_diff(ws, a, b) * ws.omega[b] * ws.rho[b]);
    }
    ws.h[a] = h;
  }
  reverse_cumsum(ws.h);
  for (int i = 0; i < n; ++i) tau[i] = ws.h[i] + th[m.index_friction(i)] * p[i];
}

}  // namespace

void mass_matrix(const arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& th, Eigen::Ref<Eigen::MatrixXd> M) {
  const planar_arm& m = *ws.model;
  const int n = m.dof();
  for (int a = 0; a < n; ++a) {
    M(a, a) = z_of(m, th, a);
    for (int b = a + 1; b < n; ++b) M(a, b) = M(b, a) = th[m.index_pair(a, b)] * cos_diff(ws, a, b);
  }
  reverse_cumsum_both(M);
  for (int a = 0; a < n; ++a)  // exact symmetry despite the summation order
    for (int b = a + 1; b < n; ++b) M(b, a) = M(a, b);
}

void coriolis_matrix(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                     const Eigen::Ref<const Eigen::VectorXd>& th, Eigen::Ref<Eigen::MatrixXd> C) {
  const planar_arm& m = *ws.model;
  const int n = m.dof();
  cumsum(qd, ws.omega);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      C(a, b) = a == b ? 0.0 : th[m.index_pair(a, b)] * sin_diff(ws, a, b) * ws.omega[b];
  reverse_cumsum_both(C);
}

void gravity_vector(const arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& th, Eigen::Ref<Eigen::VectorXd> G) {
  const planar_arm& m = *ws.model;
  for (int a = 0; a < m.dof(); ++a) G[a] = th[m.index_gravity(a)] * gravity_shape(ws, arm_access::ghat(m), a);
  reverse_cumsum(G);
}

void inverse_dynamics(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                      const Eigen::Ref<const Eigen::VectorXd>& p, const Eigen::Ref<const Eigen::VectorXd>& pd,
                      const Eigen::Ref<const Eigen::VectorXd>& th, Eigen::Ref<Eigen::VectorXd> tau) {
  generalised_force(ws, qd, p, &pd, th, tau);
}

void regressor(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& p,
               const Eigen::Ref<const Eigen::VectorXd>& pd, Eigen::Ref<Eigen::MatrixXd> Y) {
  const planar_arm& m = *ws.model;
  const int n = m.dof();
  const Eigen::Vector2d& ghat = arm_access::ghat(m);
  cumsum(qd, ws.omega);
  cumsum(p, ws.rho);
  cumsum(pd, ws.rhod);
  Y.setZero();
  for (int a = 0; a < n; ++a) {
    Y(a, m.index_Z(a)) += ws.rhod[a];
    if (a + 1 < n) Y(a, m.index_Z(a + 1)) -= ws.rhod[a];
    for (int b = 0; b < n; ++b) {
      if (b == a) continue;
      Y(a, m.index_pair(a, b)) += cos_diff(ws, a, b) * ws.rhod[b] + sin_diff(ws, a, b) * ws.omega[b] * ws.rho[b];
    }
    Y(a, m.index_gravity(a)) = gravity_shape(ws, ghat, a);
  }
  for (int i = n - 2; i >= 0; --i) Y.row(i) += Y.row(i + 1);
  for (int i = 0; i < n; ++i) Y(i, m.index_friction(i)) = p[i];
}

bool forward_dynamics(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                      const Eigen::Ref<const Eigen::VectorXd>& tau, const Eigen::Ref<const Eigen::VectorXd>& th,
                      Eigen::Ref<Eigen::VectorXd> qdd) {
  generalised_force(ws, qd, qd, nullptr, th, ws.rhs);  // C qd + G + F qd
  ws.rhs = tau - ws.rhs;
  mass_matrix(ws, th, ws.M);
  ws.llt.compute(ws.M);
  if (ws.llt.info() != Eigen::Success) return false;
  qdd = ws.rhs;
  ws.llt.solveInPlace(qdd);
  return true;
}

}  // namespace armada
