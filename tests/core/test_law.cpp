// The controller law seam (law.hpp): the paper's law through the interface is today's
// adaptive_controller bit for bit; the PD baseline is what its equation says and knows no
// Theta_hat.
#include <gtest/gtest.h>

#include "armada/error.hpp"
#include "armada/law.hpp"
#include "armada/simulator.hpp"
#include "test_support.hpp"

namespace {

using namespace armada;
using Eigen::VectorXd;

struct random_inputs {
  VectorXd q, qd;
  neighbour_state nb;
  leader_sample L;
};

random_inputs draw(rng& r, int n) {
  random_inputs in;
  in.q = test::random_vector(r, n, -3, 3);
  in.qd = test::random_vector(r, n, -2, 2);
  in.nb = {0.7, {r.uniform(-3, 3), r.uniform(-3, 3)}, {r.uniform(-1, 1), r.uniform(-1, 1)}};
  in.L.x = {r.uniform(-3, 3), r.uniform(-3, 3)};
  in.L.xd = {r.uniform(-1, 1), r.uniform(-1, 1)};
  in.L.xdd = {r.uniform(-1, 1), r.uniform(-1, 1)};
  return in;
}

bool same_bits(const VectorXd& a, const VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

TEST(Law, ThePapersLawThroughTheInterfaceIsTheAdaptiveControllerBitForBit) {
  rng r(2026);
  for (int n : {2, 3, 4}) {
    follower_setup s;
    s.arm = test::random_arm(r, n);
    const planar_arm m(link_lengths(s.arm), {0, -9.81});
    s.controller.subtask.type = subtask_config::kind::joint_centering;
    s.controller.subtask.gain = 0.7;
    s.controller.ks = 0.3;
    s.controller.damping = 0.01;
    s.theta_hat0 = test::random_vector(r, m.num_params(), 0, 2);
    adaptive_controller direct(m, s.controller, s.theta_hat0);
    const std::unique_ptr<controller_law> law = make_law(m, s);
    ASSERT_EQ(law->kind(), law_kind::paper);
    ASSERT_EQ(law->parameter_names().size(), static_cast<std::size_t>(m.num_params()));
    EXPECT_EQ(law->parameter_names().front(), "theta_hat[0]");
    for (int k = 0; k < 200; ++k) {
      const random_inputs in = draw(r, n);
      const controller_input ci{in.q, in.qd, std::span<const neighbour_state>(&in.nb, 1), in.L, 0.8};
      const controller_output& a = direct.compute(ci);
      const controller_output& b = law->compute(ci);
      ASSERT_TRUE(same_bits(a.tau, b.tau)) << "n " << n << " step " << k;
      ASSERT_TRUE(same_bits(a.theta_hat_dot, b.theta_hat_dot));
      direct.adapt(sim_duration::from_ns(1'000'000));
      law->advance(sim_duration::from_ns(1'000'000));
      ASSERT_TRUE(same_bits(direct.theta_hat(), law->parameters()));
    }
    EXPECT_FALSE(same_bits(law->parameters(), s.theta_hat0)) << "it adapted";
    law->reset();
    EXPECT_TRUE(same_bits(law->parameters(), s.theta_hat0)) << "a restart begins from the initial estimate";
  }
}

TEST(Law, PdIsTaskSpacePdWithDampingAndGravityFromTheNominalModel) {
  rng r(7);
  const int n = 3;
  follower_setup s;
  s.law = law_kind::pd;
  s.arm = test::random_arm(r, n);
  const planar_arm m(link_lengths(s.arm), {0, -9.81});
  s.theta_hat0 = m.theta(s.arm);
  s.pd.kp = 12;
  s.pd.kd = 3;
  s.pd.joint_damping = 0.4;
  const std::unique_ptr<controller_law> law = make_law(m, s);
  EXPECT_EQ(law->kind(), law_kind::pd);
  EXPECT_TRUE(law->parameter_names().empty());
  EXPECT_EQ(law->parameters().size(), 0);
  arm_workspace ws(m);
  Eigen::MatrixXd J(2, n);
  for (int k = 0; k < 50; ++k) {
    const random_inputs in = draw(r, n);
    const double b = 0.8;
    const controller_output& o = law->compute({in.q, in.qd, std::span<const neighbour_state>(&in.nb, 1), in.L, b});
    // The equation, written out again: eps, epsdot from eq. (6), gravity from Theta.
    ws.set_angles(in.q);
    Eigen::Vector2d x;
    forward_kinematics(ws, x);
    jacobian(ws, J);
    const Eigen::Vector2d xd = J * in.qd;
    const Eigen::Vector2d eps = b * (x - in.L.x) + in.nb.weight * (x - in.nb.x);
    const Eigen::Vector2d epsd = b * (xd - in.L.xd) + in.nb.weight * (xd - in.nb.xd);
    VectorXd g(n);
    gravity_vector(ws, s.theta_hat0, g);
    const VectorXd want = -J.transpose() * (12 * eps + 3 * epsd) - 0.4 * in.qd + g;
    EXPECT_LT((o.tau - want).norm(), 1e-9 * (1 + want.norm())) << k;
    EXPECT_LT((o.eps - eps).norm(), 1e-12);
  }
  s.pd.gravity_compensation = false;
  s.theta_hat0.resize(0);  // no nominal model needed without gravity compensation
  EXPECT_NO_THROW(make_law(m, s));
  s.pd.gravity_compensation = true;
  EXPECT_THROW(make_law(m, s), input_error);
}

}  // namespace

namespace {

// The composite law's identity: over an exchange step [t_k-1, t_k] with the torque held,
// W_k Theta = tau_k-1 with W_k = (Y_M(k) - Y_M(k-1)) / dt + (Y_R(k) + Y_R(k-1)) / 2 (law.hpp).
// It rests on M' = C + C^T (the Christoffel form of C): checked first, by differences. The
// trapezoid leaves an O(dt^2) error: halving dt must quarter it (the identity, not luck).
double worst_identity_error(double dt, rng& r, int n) {
  follower_setup s;
  s.arm = test::random_arm(r, n);
  s.q0 = test::random_vector(r, n, -1.5, 1.5);
  s.qd0 = test::random_vector(r, n, -1, 1);
  const planar_arm m(link_lengths(s.arm), {0, -9.81});
  const VectorXd theta = m.theta(s.arm);
  auto plant = make_builtin_plant(s, m);
  arm_workspace ws(m);
  const int np = m.num_params();
  Eigen::MatrixXd YM(n, np), YR(n, np), YMp(n, np), YRp(n, np), scratch(n, np);
  auto regressors_now = [&](Eigen::MatrixXd& a, Eigen::MatrixXd& b) {
    ws.set_angles(plant->q());
    dynamics_regressors(ws, plant->qd(), a, b, scratch);
  };
  regressors_now(YMp, YRp);
  double worst = 0.0;
  const sim_duration sub = sim_duration::from_seconds(dt / 50);
  for (int k = 0; k < 40; ++k) {
    const VectorXd tau = test::random_vector(r, n, -20, 20);
    plant->step(tau, sim_duration::from_seconds(dt), sub);
    regressors_now(YM, YR);
    const Eigen::MatrixXd W = (YM - YMp) / dt + 0.5 * (YR + YRp);
    worst = std::max(worst, (W * theta - tau).norm() / (1.0 + tau.norm()));
    YMp = YM;
    YRp = YR;
  }
  return worst;
}

TEST(Law, TheMassMatrixRateIsCPlusCTransposed) {
  rng r(11);
  for (int n : {2, 3, 5}) {
    const arm_params a = test::random_arm(r, n);
    const planar_arm m(link_lengths(a), {0, -9.81});
    const VectorXd theta = m.theta(a);
    arm_workspace ws(m);
    const VectorXd q = test::random_vector(r, n, -2, 2), qd = test::random_vector(r, n, -1, 1);
    const double h = 1e-6;
    Eigen::MatrixXd Mp(n, n), Mm(n, n), C(n, n);
    ws.set_angles(q + h * qd);
    mass_matrix(ws, theta, Mp);
    ws.set_angles(q - h * qd);
    mass_matrix(ws, theta, Mm);
    ws.set_angles(q);
    coriolis_matrix(ws, qd, theta, C);
    const Eigen::MatrixXd Mdot = (Mp - Mm) / (2 * h);
    EXPECT_LT((Mdot - C - C.transpose()).norm(), 1e-6 * (1 + Mdot.norm())) << "n " << n;
  }
}

TEST(Law, TheIntegratedDynamicsIdentityHoldsToSecondOrderInTheStep) {
  for (int n : {2, 3, 4}) {
    rng r1(5 + n), r2(5 + n);
    const double coarse = worst_identity_error(2e-3, r1, n), fine = worst_identity_error(1e-3, r2, n);
    EXPECT_LT(fine, 1e-3) << "n " << n;
    EXPECT_LT(fine, 0.35 * coarse) << "n " << n << ": the error must fall as dt^2 (coarse " << coarse << ", fine " << fine << ")";
  }
}

}  // namespace
