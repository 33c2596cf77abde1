#pragma once
/// Planar n-link revolute manipulator (n >= 2, task space m = 2), Eigen only.
///
/// Conventions follow the paper (eq. 19): joint angles are measured from the x2 axis,
/// absolute link angles are phi_a = q_1 + ... + q_a, and the end effector is
///   x = sum_a l_a * (-sin phi_a, cos phi_a).
/// Each link's centre of mass lies on the link axis at distance `com` from its joint.
///
/// Dynamics M(q) qdd + C(q, qd) qd + G(q) + F qd = tau (eq. 1) are linear in a parameter
/// vector Theta whose layout, for n links and npairs = n(n-1)/2, is
///   [ Z_1, c_(a,b) for a<b ordered by (b-a, a), Z_2..Z_n, g*w_1..g*w_n, f_1..f_n ]
/// with z_a = I_a + m_a lc_a^2 + l_a^2 sum_{k>a} m_k, Z_k = sum_{a>=k} z_a,
/// w_a = m_a lc_a + l_a sum_{k>a} m_k, c_(a,b) = l_a w_b, g = |gravity|, f_a viscous
/// friction. For n = 3 this is exactly the paper's Theta_1..Theta_12 (Example 4.1).
///
/// C is the Christoffel form, so Mdot - 2C is skew-symmetric. Gravity is a vector in the
/// task plane; (0, +9.8) reproduces the printed G (docs/paper-errata.md E9: x2 points "down").
///
/// Per-step functions take a `arm_workspace` prepared by `arm_workspace::set_angles`, write
/// into caller-provided storage and do not allocate.
#include <Eigen/Core>
#include <vector>

namespace armada {

/// Physical parameters of one link. SI units.
struct link_params {
  double mass = 1.0;     ///< [kg]
  double length = 1.0;   ///< joint-to-joint length l [m]
  double com = 0.5;      ///< distance from the joint to the centre of mass lc [m]
  double inertia = 0.0;  ///< moment of inertia about the centre of mass [kg m^2]
};

/// Physical parameters of one arm: links and viscous joint friction [N m s / rad].
struct arm_params {
  std::vector<link_params> links;
  std::vector<double> friction;
};

/// The joint-to-joint lengths of `p`'s links, in order: what a planar_arm is built from.
inline std::vector<double> link_lengths(const arm_params& p) {
  std::vector<double> l;
  l.reserve(p.links.size());
  for (const auto& k : p.links) l.push_back(k.length);
  return l;
}

/// The const model of an arm: what the controller may know (geometry, parameter layout,
/// gravity), not the dynamic parameter values.
class planar_arm {
public:
  /// `lengths` has n >= 2 positive entries; `gravity` is the gravity vector [m/s^2] in the
  /// task plane. Throws input_error on bad values.
  planar_arm(std::vector<double> lengths, Eigen::Vector2d gravity);

  int dof() const { return n_; }
  static constexpr int task_dim() { return 2; }
  /// Number of dynamic parameters, n(n+5)/2 (12 for n = 3).
  int num_params() const { return np_; }
  const std::vector<double>& lengths() const { return l_; }
  const Eigen::Vector2d& gravity() const { return g_; }
  /// Unit gravity direction (zero if there is no gravity).
  const Eigen::Vector2d& gravity_direction() const { return ghat_; }

  // Parameter layout (0-based link indices).
  int index_Z(int k) const { return k == 0 ? 0 : npairs_ + k; }
  int index_pair(int a, int b) const { return pair_index(n_, a, b); }  ///< a != b
  /// Index of c_(a,b) for n links, a != b: pairs ordered by (|b-a|, min(a,b)), after Z_1.
  static constexpr int pair_index(int n, int a, int b) {
    const int lo = a < b ? a : b, d = a < b ? b - a : a - b;
    return 1 + (d - 1) * n - (d - 1) * d / 2 + lo;
  }
  int index_gravity(int a) const { return n_ + npairs_ + a; }
  int index_friction(int a) const { return 2 * n_ + npairs_ + a; }

  /// The true parameter vector Theta (size num_params()) of an arm with these lengths.
  /// Throws input_error if `p` does not match the model (link count, lengths) or has
  /// non-physical values.
  Eigen::VectorXd theta(const arm_params& p) const;

private:
  int n_;
  int npairs_;
  int np_;
  std::vector<double> l_;
  Eigen::Vector2d g_;
  Eigen::Vector2d ghat_;
  friend struct arm_workspace;
  friend struct arm_access;
};

/// Preallocated scratch for one arm. `set_angles(q)` must be called before any
/// kinematic/dynamic evaluation at a new q.
struct arm_workspace {
  explicit arm_workspace(const planar_arm& model);
  /// Computes absolute angles phi and their sines/cosines for q (size n).
  void set_angles(const Eigen::Ref<const Eigen::VectorXd>& q);

  const planar_arm* model;
  Eigen::VectorXd phi, sphi, cphi;   // absolute angles and their sin/cos
  Eigen::VectorXd omega, rho, rhod;  // cumulative sums of qd, p, pd (phi-space)
  Eigen::VectorXd h;                 // phi-space generalised force
  Eigen::MatrixXd M;                 // mass matrix / Cholesky factor for forward dynamics
  Eigen::VectorXd rhs;
};

/// Kinematics. All take a workspace whose angles were set at the q of interest.
/// x: 2, J: 2 x n, Jdot: 2 x n, qd: n.
void forward_kinematics(const arm_workspace& ws, Eigen::Ref<Eigen::Vector2d> x);
void jacobian(const arm_workspace& ws, Eigen::Ref<Eigen::MatrixXd> J);
void jacobian_dot(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                  Eigen::Ref<Eigen::MatrixXd> Jdot);

/// Dynamics terms for parameters theta (size num_params()). M, C: n x n; G: n.
void mass_matrix(const arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& theta,
                 Eigen::Ref<Eigen::MatrixXd> M);
void coriolis_matrix(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                     const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::Ref<Eigen::MatrixXd> C);
void gravity_vector(const arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& theta,
                    Eigen::Ref<Eigen::VectorXd> G);

/// tau = M pd + C(q, qd) p + G + F p = Y(q, qd, p, pd) theta, without forming Y.
void inverse_dynamics(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                      const Eigen::Ref<const Eigen::VectorXd>& p,
                      const Eigen::Ref<const Eigen::VectorXd>& pd,
                      const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::Ref<Eigen::VectorXd> tau);

/// The regressor Y(q, qd, p, pd): n x num_params(), with Y theta = M pd + C p + G + F p.
void regressor(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
               const Eigen::Ref<const Eigen::VectorXd>& p, const Eigen::Ref<const Eigen::VectorXd>& pd,
               Eigen::Ref<Eigen::MatrixXd> Y);

/// qdd = M^-1 (tau - C qd - G - F qd). Returns false (qdd untouched) if M is not
/// positive definite for theta (a non-physical parameter vector).
bool forward_dynamics(arm_workspace& ws, const Eigen::Ref<const Eigen::VectorXd>& qd,
                      const Eigen::Ref<const Eigen::VectorXd>& tau,
                      const Eigen::Ref<const Eigen::VectorXd>& theta, Eigen::Ref<Eigen::VectorXd> qdd);

/// set_angles(q) and forward_dynamics on raw arrays of n entries: the plant's hot path.
/// qdd may be written even when it returns false.
bool forward_dynamics_at(arm_workspace& ws, const double* q, const double* qd, const double* tau, const double* theta,
                         double* qdd);

}  // namespace armada
