#include "armada/planar_arm.hpp"

#include <cmath>
#include <string>

#include "armada/error.hpp"
#include "armada/fast_trig.hpp"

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
  int idx = 1;  // Z_1 occupies index 0; pair_index must enumerate 1..npairs in order
  for (int d = 1; d < n_; ++d)
    for (int a = 0; a + d < n_; ++a) ARMADA_INVARIANT(pair_index(n_, a, a + d) == idx++);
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
      h(m.dof()), M(m.dof(), m.dof()), rhs(m.dof()) {
  set_angles(Eigen::VectorXd::Zero(m.dof()));
  M.setIdentity();
}

void arm_workspace::set_angles(const Eigen::Ref<const Eigen::VectorXd>& q) {
  const Eigen::Index n = phi.size();
  const double* qa = q.data();
  double *p = phi.data(), *s = sphi.data(), *c = cphi.data();
  double acc = 0.0;
  for (Eigen::Index a = 0; a < n; ++a) {
    p[a] = (acc += qa[a]);
    fast_sincos(acc, s[a], c[a]);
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

namespace {

/// forward_dynamics for N links (N = 0: any n). With N fixed the loops unroll and the
/// parameter indices fold to constants; the plant calls this 4 times per RK4 sub-step.
/// The algebra is that of mass_matrix and generalised_force (p = qd, pd = 0).
template <int N>
bool forward_dynamics_n(arm_workspace& ws, const double* __restrict qd, const double* __restrict tau,
                        const double* __restrict th, double* __restrict qdd) {
  const planar_arm& m = *ws.model;
  const int n = N > 0 ? N : m.dof();
  const int np = n * (n - 1) / 2;
  const Eigen::Vector2d& ghat = arm_access::ghat(m);
  const double gx = ghat[0], gy = ghat[1];
  const double* __restrict sp = ws.sphi.data();
  const double* __restrict cp = ws.cphi.data();
  // With N fixed, scratch lives in local arrays the compiler can keep in registers.
  constexpr int S = N > 0 ? N : 1;
  double wl[S], hl[S], Ml[S * S];
  double* __restrict w = N > 0 ? wl : ws.omega.data();
  double* __restrict h = N > 0 ? hl : ws.h.data();
  double* __restrict M = N > 0 ? Ml : ws.M.data();  // column-major: M(i,j) = M[i + j n]
  double acc = 0.0;
  for (int a = 0; a < n; ++a) w[a] = (acc += qd[a]);
  for (int a = 0; a < n; ++a) {
    h[a] = th[n + np + a] * (gx * cp[a] + gy * sp[a]);
    const int za = a == 0 ? 0 : np + a;
    M[a + a * n] = a + 1 < n ? th[za] - th[np + a + 1] : th[za];
  }
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const double cab = th[planar_arm::pair_index(n, a, b)];
      const double sd = sp[a] * cp[b] - cp[a] * sp[b];  // sin(phi_a - phi_b)
      M[a + b * n] = M[b + a * n] = cab * (cp[a] * cp[b] + sp[a] * sp[b]);
      h[a] += cab * sd * w[b] * w[b];
      h[b] -= cab * sd * w[a] * w[a];
    }
  // phi space -> joint space: M = T^T D T, bias = T^T h + F qd.
  for (int i = n - 2; i >= 0; --i) {
    h[i] += h[i + 1];
    for (int b = 0; b < n; ++b) M[i + b * n] += M[(i + 1) + b * n];
  }
  for (int j = n - 2; j >= 0; --j)
    for (int i = 0; i < n; ++i) M[i + j * n] += M[i + (j + 1) * n];
  double* x = qdd;
  for (int i = 0; i < n; ++i) x[i] = tau[i] - h[i] - th[2 * n + np + i] * qd[i];
  // Cholesky M = L L^T in the lower triangle, then L y = x, L^T qdd = y.
  for (int j = 0; j < n; ++j) {
    double d = M[j + j * n];
    for (int k = 0; k < j; ++k) d -= M[j + k * n] * M[j + k * n];
    if (!(d > 0.0)) return false;
    const double ljj = std::sqrt(d);
    M[j + j * n] = ljj;
    for (int i = j + 1; i < n; ++i) {
      double v = M[i + j * n];
      for (int k = 0; k < j; ++k) v -= M[i + k * n] * M[j + k * n];
      M[i + j * n] = v / ljj;
    }
  }
  for (int i = 0; i < n; ++i) {
    double v = x[i];
    for (int k = 0; k < i; ++k) v -= M[i + k * n] * x[k];
    x[i] = v / M[i + i * n];
  }
  for (int i = n - 1; i >= 0; --i) {
    double v = x[i];
    for (int k = i + 1; k < n; ++k) v -= M[k + i * n] * x[k];
    x[i] = v / M[i + i * n];
  }
  return true;
}

}  // namespace

namespace {
template <int N>
bool forward_dynamics_at_n(arm_workspace& ws, const double* q, const double* qd, const double* tau, const double* th,
                           double* qdd) {
  const int n = N > 0 ? N : ws.model->dof();
  double *p = ws.phi.data(), *sp = ws.sphi.data(), *cp = ws.cphi.data();
  double acc = 0.0;
  for (int a = 0; a < n; ++a) {
    p[a] = (acc += q[a]);
    fast_sincos(acc, sp[a], cp[a]);
  }
  return forward_dynamics_n<N>(ws, qd, tau, th, qdd);
}
}  // namespace

bool forward_dynamics_at(arm_workspace& ws, const double* q, const double* qd, const double* tau, const double* th,
                         double* qdd) {
  switch (ws.model->dof()) {
    case 2: return forward_dynamics_at_n<2>(ws, q, qd, tau, th, qdd);
    case 3: return forward_dynamics_at_n<3>(ws, q, qd, tau, th, qdd);
    case 4: return forward_dynamics_at_n<4>(ws, q, qd, tau, th, qdd);
    default: return forward_dynamics_at_n<0>(ws, q, qd, tau, th, qdd);
  }
}

bool forward_dynamics(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                      const Eigen::Ref<const Eigen::VectorXd>& tau, const Eigen::Ref<const Eigen::VectorXd>& th,
                      Eigen::Ref<Eigen::VectorXd> qdd) {
  double* out = ws.rhs.data();  // qdd is written only on success
  bool ok = false;
  switch (ws.model->dof()) {
    case 2: ok = forward_dynamics_n<2>(ws, qd.data(), tau.data(), th.data(), out); break;
    case 3: ok = forward_dynamics_n<3>(ws, qd.data(), tau.data(), th.data(), out); break;
    case 4: ok = forward_dynamics_n<4>(ws, qd.data(), tau.data(), th.data(), out); break;
    default: ok = forward_dynamics_n<0>(ws, qd.data(), tau.data(), th.data(), out); break;
  }
  if (ok) qdd = ws.rhs;
  return ok;
}

}  // namespace armada
