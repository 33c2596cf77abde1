// Identities of the planar arm model: closed forms of the paper (with the errata), the
// regressor, M, C, G, J and Jdot against independent derivations and finite differences.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

#include "armada/controller.hpp"
#include "armada/error.hpp"
#include "armada/planar_arm.hpp"
#include "test_support.hpp"

namespace armada {
namespace {

using test::random_arm;
using test::random_vector;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kTol = 1e-12;

/// The paper's printed closed forms for n = 3 (Example 4.1), with docs/paper-errata.md E1, E2, E8.
struct paper3 {
  double c2, c3, c23, s1, s12, s123, s2, s3, s23;
  explicit paper3(const VectorXd& q) {
    c2 = std::cos(q[1]); c3 = std::cos(q[2]); c23 = std::cos(q[1] + q[2]);
    s2 = std::sin(q[1]); s3 = std::sin(q[2]); s23 = std::sin(q[1] + q[2]);
    s1 = std::sin(q[0]); s12 = std::sin(q[0] + q[1]); s123 = std::sin(q[0] + q[1] + q[2]);
  }
  MatrixXd M(const VectorXd& T) const {
    MatrixXd m(3, 3);
    m(0, 0) = T[0] + 2 * (T[1] * c2 + T[2] * c3 + T[3] * c23);
    m(0, 1) = m(1, 0) = T[4] + T[1] * c2 + 2 * T[2] * c3 + T[3] * c23;
    m(0, 2) = m(2, 0) = T[5] + T[2] * c3 + T[3] * c23;
    m(1, 1) = T[4] + 2 * T[2] * c3;
    m(1, 2) = m(2, 1) = T[5] + T[2] * c3;
    m(2, 2) = T[5];
    return m;
  }
  MatrixXd C(const VectorXd& T, const VectorXd& qd) const {
    const double d1 = qd[0], d2 = qd[1], d3 = qd[2], d123 = d1 + d2 + d3;
    MatrixXd c(3, 3);
    c(0, 0) = -T[1] * s2 * d2 - T[3] * s23 * (d2 + d3) - T[2] * s3 * d3;
    c(0, 1) = -T[1] * s2 * (d1 + d2) - T[3] * s23 * d123 - T[2] * s3 * d3;
    c(0, 2) = -T[2] * s3 * d123 - T[3] * s23 * d123;
    c(1, 0) = T[1] * s2 * d1 + T[3] * s23 * d1 - T[2] * s3 * d3;
    c(1, 1) = -T[2] * s3 * d3;
    c(1, 2) = -T[2] * s3 * d123;
    c(2, 0) = T[2] * s3 * (d1 + d2) + T[3] * s23 * d1;
    c(2, 1) = T[2] * s3 * (d1 + d2);
    c(2, 2) = 0;
    return c;
  }
  VectorXd G(const VectorXd& T) const {
    return Eigen::Vector3d(T[6] * s1 + T[7] * s12 + T[8] * s123, T[7] * s12 + T[8] * s123, T[8] * s123);
  }
  MatrixXd Y(const VectorXd& qd, const VectorXd& p, const VectorXd& pd) const {
    const double d1 = qd[0], d2 = qd[1], d3 = qd[2], d123 = d1 + d2 + d3;
    const double a1 = 2 * c2 * pd[0] + c2 * pd[1] - s2 * d2 * p[0] - s2 * (d1 + d2) * p[1];
    const double a2 = 2 * c3 * pd[0] + 2 * c3 * pd[1] + c3 * pd[2] - s3 * (d3 * p[0] + d3 * p[1] + d123 * p[2]);
    const double a3 = c23 * (2 * pd[0] + pd[1] + pd[2]) - s23 * ((d2 + d3) * p[0] + d123 * (p[1] + p[2]));
    const double b1 = c2 * pd[0] + s2 * d1 * p[0];
    const double b2 = c3 * (2 * pd[0] + 2 * pd[1] + pd[2]) - s3 * (d3 * p[0] + d3 * p[1] + d123 * p[2]);  // E1 (docs/paper-errata.md)
    const double b3 = c23 * pd[0] + s23 * d1 * p[0];
    const double g1 = c3 * (pd[0] + pd[1]) + s3 * (d1 + d2) * (p[0] + p[1]);  // E2 (docs/paper-errata.md)
    const double g2 = c23 * pd[0] + s23 * d1 * p[0];
    MatrixXd y(3, 12);
    y.row(0) << pd[0], a1, a2, a3, pd[1], pd[2], s1, s12, s123, p[0], 0, 0;
    y.row(1) << 0, b1, b2, b3, pd[0] + pd[1], pd[2], 0, s12, s123, 0, p[1], 0;
    y.row(2) << 0, 0, g1, g2, 0, pd[0] + pd[1] + pd[2], 0, 0, s123, 0, 0, p[2];
    return y;
  }
};

/// Theta_1..Theta_12 computed from the paper's own definitions (Sec. 4).
VectorXd paper_theta(const arm_params& a, double g) {
  const auto& L = a.links;
  const double m1 = L[0].mass, m2 = L[1].mass, m3 = L[2].mass;
  const double l1 = L[0].length, l2 = L[1].length;
  const double c1 = L[0].com, c2 = L[1].com, c3 = L[2].com;
  VectorXd T(12);
  T << c1 * c1 * m1 + (l1 * l1 + c2 * c2) * m2 + (l1 * l1 + l2 * l2 + c3 * c3) * m3 + L[0].inertia + L[1].inertia + L[2].inertia,
      l1 * c2 * m2 + l1 * l2 * m3, l2 * c3 * m3, l1 * c3 * m3,
      c2 * c2 * m2 + (l2 * l2 + c3 * c3) * m3 + L[1].inertia + L[2].inertia, c3 * c3 * m3 + L[2].inertia,
      (c1 * m1 + l1 * m2 + l1 * m3) * g, (c2 * m2 + l2 * m3) * g, c3 * m3 * g, a.friction[0], a.friction[1], a.friction[2];
  return T;
}

TEST(PlanarArm, ParameterCountAndLayout) {
  const planar_arm m2({1, 1}, {0, 9.8}), m3({1, 1, 1}, {0, 9.8}), m5({1, 1, 1, 1, 1}, {0, 9.8});
  EXPECT_EQ(m2.num_params(), 7);
  EXPECT_EQ(m3.num_params(), 12);
  EXPECT_EQ(m5.num_params(), 25);
  // The paper's order for n = 3: Z1, c12, c23, c13, Z2, Z3, g w1..w3, f1..f3.
  EXPECT_EQ(m3.index_Z(0), 0);
  EXPECT_EQ(m3.index_pair(0, 1), 1);
  EXPECT_EQ(m3.index_pair(1, 2), 2);
  EXPECT_EQ(m3.index_pair(0, 2), 3);
  EXPECT_EQ(m3.index_Z(1), 4);
  EXPECT_EQ(m3.index_Z(2), 5);
  EXPECT_EQ(m3.index_gravity(0), 6);
  EXPECT_EQ(m3.index_friction(2), 11);
}

TEST(PlanarArm, ThetaMatchesPaperDefinitions) {
  for (int i = 1; i <= 4; ++i) {
    const arm_params a = test::paper_arm(i);
    const planar_arm m(link_lengths(a), {0, 9.8});
    EXPECT_LT((m.theta(a) - paper_theta(a, 9.8)).norm(), kTol) << "follower " << i;
  }
}

TEST(PlanarArm, MatchesPaperClosedFormsWithErrata) {
  rng r(20261214);
  for (int trial = 0; trial < 200; ++trial) {
    const arm_params a = test::paper_arm(1 + trial % 4);
    const planar_arm m(link_lengths(a), {0, 9.8});
    arm_workspace ws(m);
    const VectorXd th = random_vector(r, 12, -3, 3);  // linear in Theta: any values
    const VectorXd q = random_vector(r, 3, -std::numbers::pi, std::numbers::pi), qd = random_vector(r, 3, -2, 2);
    const VectorXd p = random_vector(r, 3, -2, 2), pd = random_vector(r, 3, -2, 2);
    ws.set_angles(q);
    const paper3 ref(q);
    MatrixXd M(3, 3), C(3, 3), Y(3, 12);
    VectorXd G(3);
    mass_matrix(ws, th, M);
    coriolis_matrix(ws, qd, th, C);
    gravity_vector(ws, th, G);
    regressor(ws, qd, p, pd, Y);
    EXPECT_LT((M - ref.M(th)).norm(), kTol);
    EXPECT_LT((C - ref.C(th, qd)).norm(), kTol);
    EXPECT_LT((G - ref.G(th)).norm(), kTol);
    EXPECT_LT((Y - ref.Y(qd, p, pd)).norm(), kTol);
  }
}

TEST(PlanarArm, PrintedRegressorTyposAreWrong) {
  // docs/paper-errata.md E1, E2 are real: the printed beta2 and gamma1 break Y Theta = M pd + ...
  rng r(7);
  const arm_params a = test::paper_arm(2);
  const planar_arm m(link_lengths(a), {0, 9.8});
  arm_workspace ws(m);
  const VectorXd th = m.theta(a);
  const VectorXd q = random_vector(r, 3, -std::numbers::pi, std::numbers::pi), qd = random_vector(r, 3, -2, 2);
  const VectorXd p = random_vector(r, 3, -2, 2), pd = random_vector(r, 3, -2, 2);
  ws.set_angles(q);
  const paper3 ref(q);
  MatrixXd Y = ref.Y(qd, p, pd);
  const double b2_printed = ref.c3 * (2 * pd[0] + 2 * pd[1] + pd[2]) - ref.s3 * (qd[2] * p[0] + pd[2] * p[1] + qd.sum() * p[2]);
  const double g1_printed = ref.c3 * (pd[0] + pd[1]) + ref.s3 * (pd[0] + pd[1]) * (p[0] + p[1]);
  VectorXd tau(3);
  inverse_dynamics(ws, qd, p, pd, th, tau);
  EXPECT_LT((Y * th - tau).norm(), 1e-10);
  MatrixXd Yb = Y;
  Yb(1, 2) = b2_printed;
  EXPECT_GT((Yb * th - tau).norm(), 1e-3);
  MatrixXd Yg = Y;
  Yg(2, 2) = g1_printed;
  EXPECT_GT((Yg * th - tau).norm(), 1e-3);
}

class PlanarArmN : public ::testing::TestWithParam<int> {};

TEST_P(PlanarArmN, RegressorTimesThetaIsInverseDynamics) {
  const int n = GetParam();
  rng r(1000 + static_cast<std::uint64_t>(n));
  for (int trial = 0; trial < 100; ++trial) {
    const arm_params a = random_arm(r, n);
    const Eigen::Vector2d g(r.uniform(-10, 10), r.uniform(-10, 10));
    const planar_arm m(link_lengths(a), g);
    arm_workspace ws(m);
    const VectorXd th = m.theta(a);
    const VectorXd q = random_vector(r, n, -std::numbers::pi, std::numbers::pi), qd = random_vector(r, n, -2, 2);
    const VectorXd p = random_vector(r, n, -2, 2), pd = random_vector(r, n, -2, 2);
    ws.set_angles(q);
    MatrixXd M(n, n), C(n, n), Y(n, m.num_params());
    VectorXd G(n), tau(n);
    mass_matrix(ws, th, M);
    coriolis_matrix(ws, qd, th, C);
    gravity_vector(ws, th, G);
    regressor(ws, qd, p, pd, Y);
    inverse_dynamics(ws, qd, p, pd, th, tau);
    const VectorXd F = Eigen::Map<const VectorXd>(a.friction.data(), n);
    const VectorXd model = M * pd + C * p + G + F.cwiseProduct(p);
    EXPECT_LT((Y * th - model).norm(), kTol * (1 + model.norm()));
    EXPECT_LT((tau - model).norm(), kTol * (1 + model.norm()));
  }
}

TEST_P(PlanarArmN, MassMatrixIsSpdAndEqualsComJacobianForm) {
  const int n = GetParam();
  rng r(2000 + static_cast<std::uint64_t>(n));
  for (int trial = 0; trial < 100; ++trial) {
    const arm_params a = random_arm(r, n);
    const planar_arm m(link_lengths(a), {0, 9.8});
    arm_workspace ws(m);
    const VectorXd q = random_vector(r, n, -std::numbers::pi, std::numbers::pi);
    ws.set_angles(q);
    MatrixXd M(n, n);
    mass_matrix(ws, m.theta(a), M);
    // Independent form: sum_k m_k Jc_k^T Jc_k + I_k Jw_k^T Jw_k from the COM positions.
    MatrixXd Mref = MatrixXd::Zero(n, n);
    for (int k = 0; k < n; ++k) {
      MatrixXd Jc = MatrixXd::Zero(2, n);
      for (int i = 0; i <= k; ++i) {
        for (int j = i; j <= k; ++j) {
          const double lj = j < k ? a.links[static_cast<std::size_t>(j)].length : a.links[static_cast<std::size_t>(k)].com;
          const double ph = q.head(j + 1).sum();
          Jc(0, i) -= lj * std::cos(ph);
          Jc(1, i) -= lj * std::sin(ph);
        }
      }
      VectorXd Jw = VectorXd::Zero(n);
      Jw.head(k + 1).setOnes();
      Mref += a.links[static_cast<std::size_t>(k)].mass * Jc.transpose() * Jc +
              a.links[static_cast<std::size_t>(k)].inertia * Jw * Jw.transpose();
    }
    EXPECT_LT((M - Mref).norm(), kTol * (1 + Mref.norm()));
    EXPECT_LT((M - M.transpose()).norm(), 1e-15);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
  }
}

TEST_P(PlanarArmN, CoriolisIsChristoffelAndMdotMinus2CIsSkew) {
  const int n = GetParam();
  rng r(3000 + static_cast<std::uint64_t>(n));
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const arm_params a = random_arm(r, n);
    const planar_arm m(link_lengths(a), {0, 9.8});
    arm_workspace ws(m);
    const VectorXd th = m.theta(a);
    const VectorXd q = random_vector(r, n, -std::numbers::pi, std::numbers::pi), qd = random_vector(r, n, -2, 2);
    auto M_at = [&](const VectorXd& qq) {
      MatrixXd M(n, n);
      ws.set_angles(qq);
      mass_matrix(ws, th, M);
      return M;
    };
    std::vector<MatrixXd> dM;  // dM/dq_k by central differences
    for (int k = 0; k < n; ++k) {
      VectorXd e = VectorXd::Zero(n);
      e[k] = h;
      dM.push_back((M_at(q + e) - M_at(q - e)) / (2 * h));
    }
    MatrixXd Cref = MatrixXd::Zero(n, n), Mdot = MatrixXd::Zero(n, n);
    for (int k = 0; k < n; ++k) {
      Mdot += dM[static_cast<std::size_t>(k)] * qd[k];
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          Cref(i, j) += 0.5 * (dM[static_cast<std::size_t>(k)](i, j) + dM[static_cast<std::size_t>(j)](i, k) -
                               dM[static_cast<std::size_t>(i)](j, k)) * qd[k];
    }
    ws.set_angles(q);
    MatrixXd C(n, n);
    coriolis_matrix(ws, qd, th, C);
    EXPECT_LT((C - Cref).norm(), 1e-7 * (1 + C.norm()));
    const MatrixXd S = Mdot - 2 * C;
    EXPECT_LT((S + S.transpose()).norm(), 1e-7 * (1 + S.norm()));
  }
}

TEST_P(PlanarArmN, GravityIsGradientOfPotential) {
  const int n = GetParam();
  rng r(4000 + static_cast<std::uint64_t>(n));
  for (int trial = 0; trial < 50; ++trial) {
    const arm_params a = random_arm(r, n);
    const Eigen::Vector2d g(r.uniform(-10, 10), r.uniform(-10, 10));
    const planar_arm m(link_lengths(a), g);
    arm_workspace ws(m);
    const VectorXd q = random_vector(r, n, -std::numbers::pi, std::numbers::pi);
    // U = -sum_k m_k g . r_ck with r_ck from eq. (19)'s convention.
    auto U = [&](const VectorXd& qq) {
      double u = 0, ph = 0;
      Eigen::Vector2d joint = Eigen::Vector2d::Zero();
      for (int k = 0; k < n; ++k) {
        const auto& L = a.links[static_cast<std::size_t>(k)];
        ph += qq[k];
        const Eigen::Vector2d dir(-std::sin(ph), std::cos(ph));
        u -= L.mass * g.dot(joint + L.com * dir);
        joint += L.length * dir;
      }
      return u;
    };
    VectorXd Gref(n);
    for (int k = 0; k < n; ++k) {
      VectorXd e = VectorXd::Zero(n);
      e[k] = 1e-6;
      Gref[k] = (U(q + e) - U(q - e)) / 2e-6;
    }
    ws.set_angles(q);
    VectorXd G(n);
    gravity_vector(ws, m.theta(a), G);
    EXPECT_LT((G - Gref).norm(), 1e-6 * (1 + G.norm()));
  }
}

TEST_P(PlanarArmN, JacobianAndRateMatchFiniteDifferences) {
  const int n = GetParam();
  rng r(5000 + static_cast<std::uint64_t>(n));
  for (int trial = 0; trial < 50; ++trial) {
    const arm_params a = random_arm(r, n);
    const planar_arm m(link_lengths(a), {0, 9.8});
    arm_workspace ws(m);
    const VectorXd q = random_vector(r, n, -std::numbers::pi, std::numbers::pi), qd = random_vector(r, n, -2, 2);
    auto x_at = [&](const VectorXd& qq) {
      Eigen::Vector2d x;
      ws.set_angles(qq);
      forward_kinematics(ws, x);
      return x;
    };
    auto J_at = [&](const VectorXd& qq) {
      MatrixXd J(2, n);
      ws.set_angles(qq);
      jacobian(ws, J);
      return J;
    };
    MatrixXd Jfd(2, n);
    for (int k = 0; k < n; ++k) {
      VectorXd e = VectorXd::Zero(n);
      e[k] = 1e-6;
      Jfd.col(k) = (x_at(q + e) - x_at(q - e)) / 2e-6;
    }
    const double h = 1e-6;
    const MatrixXd Jdfd = (J_at(q + h * qd) - J_at(q - h * qd)) / (2 * h);
    ws.set_angles(q);
    MatrixXd J(2, n), Jd(2, n);
    jacobian(ws, J);
    jacobian_dot(ws, qd, Jd);
    EXPECT_LT((J - Jfd).norm(), 1e-7 * (1 + J.norm()));
    EXPECT_LT((Jd - Jdfd).norm(), 1e-7 * (1 + Jd.norm()));

    // d(J+)/dt (docs/paper-errata.md E3), plain and damped, against differences of J+ along qd.
    for (double lambda2 : {0.0, 0.05}) {
      auto pinv = [&](const VectorXd& qq) {
        const MatrixXd Jq = J_at(qq);
        return MatrixXd(Jq.transpose() * (Jq * Jq.transpose() + lambda2 * MatrixXd::Identity(2, 2)).inverse());
      };
      MatrixXd Jp(n, 2), Jpd(n, 2), scratch(n, 2);
      pseudo_inverse_and_rate(J, Jd, lambda2, Jp, Jpd, scratch);
      const MatrixXd Jpdfd = (pinv(q + h * qd) - pinv(q - h * qd)) / (2 * h);
      EXPECT_LT((Jp - pinv(q)).norm(), 1e-10 * (1 + Jp.norm()));
      EXPECT_LT((Jpd - Jpdfd).norm(), 1e-6 * (1 + Jpd.norm())) << "lambda2 " << lambda2;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Links, PlanarArmN, ::testing::Values(2, 3, 4, 6));

TEST(PlanarArm, PaperJacobianAndRate) {
  rng r(99);
  const arm_params a = test::paper_arm(3);
  const planar_arm m(link_lengths(a), {0, 9.8});
  arm_workspace ws(m);
  const double l1 = a.links[0].length, l2 = a.links[1].length, l3 = a.links[2].length;
  for (int trial = 0; trial < 50; ++trial) {
    const VectorXd q = random_vector(r, 3, -std::numbers::pi, std::numbers::pi), qd = random_vector(r, 3, -2, 2);
    const double s1 = std::sin(q[0]), s12 = std::sin(q[0] + q[1]), s123 = std::sin(q.sum());
    const double c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]), c123 = std::cos(q.sum());
    MatrixXd Jp(2, 3), Jdp(2, 3);
    Jp << -l3 * c123 - l2 * c12 - l1 * c1, -l3 * c123 - l2 * c12, -l3 * c123,
        -l3 * s123 - l2 * s12 - l1 * s1, -l3 * s123 - l2 * s12, -l3 * s123;
    // eq. (20)
    MatrixXd A1(2, 3), A2(2, 3), A3(2, 3);
    A1 << l3 * s123 + l2 * s12 + l1 * s1, l3 * s123 + l2 * s12, l3 * s123, -l3 * c123 - l2 * c12 - l1 * c1,
        -l3 * c123 - l2 * c12, -l3 * c123;
    A2 << l3 * s123 + l2 * s12, l3 * s123 + l2 * s12, l3 * s123, -l3 * c123 - l2 * c12, -l3 * c123 - l2 * c12, -l3 * c123;
    A3 << l3 * s123, l3 * s123, l3 * s123, -l3 * c123, -l3 * c123, -l3 * c123;
    Jdp = A1 * qd[0] + A2 * qd[1] + A3 * qd[2];
    Eigen::Vector2d x, xp(-l3 * s123 - l2 * s12 - l1 * s1, l3 * c123 + l2 * c12 + l1 * c1);
    ws.set_angles(q);
    MatrixXd J(2, 3), Jd(2, 3);
    forward_kinematics(ws, x);
    jacobian(ws, J);
    jacobian_dot(ws, qd, Jd);
    EXPECT_LT((x - xp).norm(), kTol);
    EXPECT_LT((J - Jp).norm(), kTol);
    EXPECT_LT((Jd - Jdp).norm(), kTol);
  }
}

TEST(PlanarArm, ForwardDynamicsInvertsInverseDynamics) {
  rng r(31);
  for (int n : {2, 3, 5}) {
    const arm_params a = random_arm(r, n);
    const planar_arm m(link_lengths(a), {0.3, 9.8});
    arm_workspace ws(m);
    const VectorXd th = m.theta(a);
    const VectorXd q = random_vector(r, n, -std::numbers::pi, std::numbers::pi), qd = random_vector(r, n, -2, 2), qdd = random_vector(r, n, -2, 2);
    VectorXd tau(n), qdd2(n);
    ws.set_angles(q);
    inverse_dynamics(ws, qd, qd, qdd, th, tau);
    ASSERT_TRUE(forward_dynamics(ws, qd, tau, th, qdd2));
    EXPECT_LT((qdd2 - qdd).norm(), 1e-9);
  }
}

TEST(PlanarArm, RejectsBadInput) {
  EXPECT_THROW(planar_arm({1.0}, {0, 9.8}), input_error);
  EXPECT_THROW(planar_arm({1.0, -1.0}, {0, 9.8}), input_error);
  const planar_arm m({1.0, 1.0}, {0, 9.8});
  arm_params a;
  a.links = {{1, 1, 0.5, 0}, {1, 1, 0.5, 0}};
  a.friction = {0, 0};
  EXPECT_NO_THROW(m.theta(a));
  a.links[1].mass = 0;
  EXPECT_THROW(m.theta(a), input_error);
  a.links[1].mass = 1;
  a.links[0].length = 2;
  EXPECT_THROW(m.theta(a), input_error);
}

}  // namespace
}  // namespace armada
