// Controller identities and whole-run properties of the in-process simulator.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <filesystem>

#include "armada/controller.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "armada/statistics.hpp"
#include "test_support.hpp"

namespace armada {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
const std::filesystem::path kSource = ARMADA_SOURCE_DIR;

/// Records |e_i| per step and the final state of every follower.
struct capture final : step_observer {
  std::vector<std::vector<double>> e;
  std::vector<VectorXd> q_final, theta_final;
  void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override {
    e.resize(f.size());
    q_final.resize(f.size());
    theta_final.resize(f.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      e[i].push_back(f[i].out->e.norm());
      q_final[i] = *f[i].q;
      theta_final[i] = *f[i].parameters;
    }
  }
};

TEST(Controller, ReferenceVelocityIdentities) {
  // r = J s = e_dot + eps_dot-free form of eq. (7): J s = xdot - xd_d + eps, and
  // (I - J+ J) s = (I - J+ J)(qd - phi) (eq. 8), at random states (fixed seed).
  // Near-singular states (sigma_min < 1e-2) are skipped; at least kMinChecked of the
  // kTrials per n must be checked, or the identities hold for nothing.
  constexpr int kTrials = 30, kMinChecked = 27;
  constexpr double kSingular = 1e-2;
  rng r(77);
  for (int n : {2, 3, 5}) {
    int checked = 0;
    const arm_params a = test::random_arm(r, n);
    const planar_arm m(link_lengths(a), {0, 9.8});
    controller_config cfg;
    cfg.subtask.type = subtask_config::kind::joint_centering;
    cfg.subtask.gain = 1.3;
    adaptive_controller c(m, cfg, m.theta(a));
    for (int trial = 0; trial < kTrials; ++trial) {
      const VectorXd q = test::random_vector(r, n, -3, 3), qd = test::random_vector(r, n, -2, 2);
      neighbour_state nb{0.7, {r.uniform(-3, 3), r.uniform(-3, 3)}, {r.uniform(-1, 1), r.uniform(-1, 1)}};
      leader_sample L;
      L.x = {r.uniform(-3, 3), r.uniform(-3, 3)};
      L.xd = {r.uniform(-1, 1), r.uniform(-1, 1)};
      L.xdd = {r.uniform(-1, 1), r.uniform(-1, 1)};
      const controller_output& o = c.compute({q, qd, std::span<const neighbour_state>(&nb, 1), L, 0.8});
      if (o.sigma_min < kSingular) continue;
      ++checked;
      arm_workspace ws(m);
      ws.set_angles(q);
      MatrixXd J(2, n);
      jacobian(ws, J);
      const Eigen::Vector2d eps = 0.8 * (o.x - L.x) + 0.7 * (o.x - nb.x);
      EXPECT_LT((J * o.s - (J * qd - L.xd + eps)).norm(), 1e-9);
      EXPECT_LT((o.eps - eps).norm(), 1e-12);
      EXPECT_LT((o.p + o.s - qd).norm(), 1e-12);
      if (n == 2) {
        // Non-redundant law (eqs. 16, 17): J+ = J^-1, so p = J^-1 (xd_d - eps).
        EXPECT_LT((o.p - J.inverse() * (L.xd - eps)).norm(), 1e-9);
        EXPECT_LT(o.subtask_error, 1e-9);
      }
    }
    EXPECT_GE(checked, kMinChecked) << "n = " << n << ": only " << checked << " of " << kTrials << " states were not near-singular";
  }
}

TEST(Controller, PdotIsTheTimeDerivativeOfP) {
  // Along a trajectory q(t) = q0 + t v + t^2/2 w with the leader and neighbour moving with
  // constant acceleration, pdot from eq. (6) equals dp/dt by central differences.
  rng r(91);
  const arm_params a = test::paper_arm(2);
  const planar_arm m(link_lengths(a), {0, 9.8});
  controller_config cfg;
  cfg.subtask.type = subtask_config::kind::paper_eq22;
  adaptive_controller c(m, cfg, m.theta(a));
  const VectorXd q0 = test::random_vector(r, 3, -2, 2), v = test::random_vector(r, 3, -1, 1), w = test::random_vector(r, 3, -1, 1);
  const Eigen::Vector2d x0(4, 3), xv(0.3, -0.2), xa(0.1, 0.05), nx0(3.5, 3.2), nv(-0.1, 0.2), na(0.02, -0.03);
  auto eval = [&](double t) {
    const VectorXd q = q0 + t * v + 0.5 * t * t * w, qd = v + t * w;
    leader_sample L;
    L.x = x0 + t * xv + 0.5 * t * t * xa;
    L.xd = xv + t * xa;
    L.xdd = xa;
    neighbour_state nb{1.0, nx0 + t * nv + 0.5 * t * t * na, nv + t * na};
    return c.compute({q, qd, std::span<const neighbour_state>(&nb, 1), L, 1.0});
  };
  const double t = 0.3, h = 1e-5;
  const VectorXd pd = eval(t).pd;
  const VectorXd fd = (eval(t + h).p - eval(t - h).p) / (2 * h);
  EXPECT_LT((pd - fd).norm(), 1e-6 * (1 + pd.norm()));
}

TEST(Controller, NearSingularIsReportedNotNaN) {
  const planar_arm m({1.0, 1.0, 1.0}, {0, 9.8});
  arm_params a;
  a.links = {{1, 1, 0.5, 0.1}, {1, 1, 0.5, 0.1}, {1, 1, 0.5, 0.1}};
  a.friction = {1, 1, 1};
  adaptive_controller c(m, {}, m.theta(a));
  const VectorXd q = VectorXd::Zero(3), qd = VectorXd::Zero(3);  // stretched out: rank(J) = 1
  leader_sample L;
  L.x = {0.5, 2.0};
  const auto& o = c.compute({q, qd, {}, L, 1.0});
  EXPECT_TRUE(o.singular);
  EXPECT_LT(o.sigma_min, 1e-6);
  EXPECT_TRUE(o.tau.allFinite());
  EXPECT_TRUE(o.theta_hat_dot.allFinite());
}

TEST(Simulator, KnownParametersConvergeWithin15Seconds) {
  scenario sc = load_scenario((kSource / "deploy/scenarios/paper-example-4.1-known-parameters.yaml").string());
  sc.sim.duration = sim_duration::from_seconds(15.0);
  simulator sim(sc.sim);
  capture cap;
  sim.run(&cap);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT(cap.e[i].back(), 1e-3) << "follower " << i + 1;
    EXPECT_GT(cap.e[i].front(), 0.1) << "the run must start away from the leader";
  }
}

TEST(Simulator, SameScenarioSameBits) {
  scenario sc = load_scenario((kSource / "deploy/scenarios/paper-example-4.1.yaml").string());
  sc.sim.duration = sim_duration::from_seconds(0.5);
  capture a, b;
  simulator(sc.sim).run(&a);
  simulator(sc.sim).run(&b);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(a.e[i], b.e[i]);
    EXPECT_EQ(a.q_final[i], b.q_final[i]);
    EXPECT_EQ(a.theta_final[i], b.theta_final[i]);
  }
  EXPECT_EQ(a.e[0].size(), 501u);  // k = 0..500
}

TEST(Simulator, TopologyChangeTakesEffectAtItsStep) {
  const scenario sc = load_scenario((kSource / "tests/scenarios/topology-change.yaml").string());
  ASSERT_EQ(sc.sim.graph_changes.size(), 1u);
  EXPECT_EQ(sc.sim.graph_changes[0].at.ns(), 1'000'000'000);
  scenario fixed = sc;
  fixed.sim.graph_changes.clear();
  capture with, without;
  simulator(sc.sim).run(&with);
  simulator(fixed.sim).run(&without);
  for (std::size_t i = 0; i < 4; ++i) {
    // Identical up to and including t = 1 s (the change acts on the torques of step 1000).
    for (std::size_t k = 0; k <= 1000; ++k) ASSERT_EQ(with.e[i][k], without.e[i][k]) << i << " " << k;
  }
  // Follower 2 now listens to 1 instead of 4 and no longer to the leader: it moves differently.
  EXPECT_NE(with.e[1][1002], without.e[1][1002]);
  capture again;
  simulator(sc.sim).run(&again);
  EXPECT_EQ(again.e, with.e);
}

/// Every step of every follower: what a recorder sees (views) and the leader it holds.
struct trace final : step_observer {
  struct row {
    VectorXd q, qd, tau, theta;
    Eigen::Vector2d x, xd;
  };
  std::vector<std::vector<row>> f;  // [follower][k]
  void on_step(std::int64_t, sim_time, const leader_sample& L, std::span<const follower_view> v) override {
    f.resize(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) f[i].push_back({*v[i].q, *v[i].qd, *v[i].tau, *v[i].parameters, *v[i].x, L.x});
  }
};

/// Example 4.1 for 0.3 s with one crash (steps of 1 ms): `service` down from step 100 to 200.
scenario crash_scenario(const std::string& service, bool restart = true) {
  scenario sc = load_scenario((kSource / "deploy/scenarios/paper-example-4.1.yaml").string());
  override_duration(sc, 0.3);
  crash_spec c;
  c.service = service;
  c.at = sim_duration::from_seconds(0.1);
  c.kill_step = 100;
  if (restart) {
    c.restart_after = sim_duration::from_seconds(0.1);
    c.restart_step = 200;
  }
  sc.crashes = {c};
  sc.sim.crashes = schedule_of(sc.crashes, sc.sim.followers.size());
  return sc;
}

TEST(Crashes, APlantIsHeldWhileDownAndRestartsFromItsInitialState) {
  const scenario sc = crash_scenario("plant-2");
  trace t;
  simulator(sc.sim).run(&t);
  const auto& f2 = t.f[1];
  ASSERT_EQ(f2.size(), 301u);
  for (int k = 100; k < 200; ++k) {  // its last state (of step 99) is what a recorder holds
    EXPECT_EQ(f2[k].q, f2[99].q) << k;
    EXPECT_EQ(f2[k].x, f2[99].x) << k;
    EXPECT_EQ(f2[k].tau, f2[99].tau) << k;       // follower 2 ran no law: its last torque is held
    EXPECT_EQ(f2[k].theta, f2[100].theta) << k;  // ... and did not adapt (a view shows Theta_hat before step k's adaptation)
  }
  EXPECT_EQ(f2[200].q, sc.sim.followers[1].q0);  // back at its initial state at k_r
  EXPECT_EQ(f2[200].qd, sc.sim.followers[1].qd0);
  EXPECT_NE(f2[201].theta, f2[200].theta);       // and the law runs again
  // The others never stop; before the crash nothing differs from a clean run.
  scenario clean = sc;
  clean.crashes.clear();
  clean.sim.crashes = {};
  trace c;
  simulator(clean.sim).run(&c);
  for (std::size_t i = 0; i < 4; ++i)
    for (int k = 0; k < 100; ++k) ASSERT_EQ(t.f[i][k].q, c.f[i][k].q) << i << " " << k;
  // Follower 1 listens to nobody but the leader: a neighbour's crash does not touch it.
  for (int k = 0; k <= 300; ++k) ASSERT_EQ(t.f[0][k].q, c.f[0][k].q) << k;
  // Follower 3 listens to plant 2 (a_32 > 0): it goes on without x_2 (held) and differs.
  EXPECT_NE(t.f[2][150].q, c.f[2][150].q);
}

TEST(Crashes, ADeadControllerLeavesItsArmWithZeroTorqueAndRestartsFromItsInitialEstimate) {
  const scenario sc = crash_scenario("follower-3");
  trace t;
  simulator(sc.sim).run(&t);
  const auto& f3 = t.f[2];
  // Plant 3 integrates [t_k, t_k+1) with zero torque for k = 100..199: replay it open loop.
  const follower_setup& s3 = sc.sim.followers[2];
  follower_setup from99 = s3;
  from99.q0 = f3[99].q;
  from99.qd0 = f3[99].qd;
  plant_node open_loop(from99, sc.sim.gravity);
  open_loop.step(f3[99].tau, false, sc.sim.step, sc.sim.substep);  // step 99 with the torque of step 99
  EXPECT_EQ(open_loop.q(), f3[100].q);
  const VectorXd zero = VectorXd::Zero(3);
  for (int k = 100; k < 200; ++k) {
    EXPECT_EQ(f3[k].tau, f3[99].tau) << k;  // recorded: the last torque it sent (held)
    open_loop.step(zero, false, sc.sim.step, sc.sim.substep);
    ASSERT_EQ(open_loop.q(), f3[k + 1].q) << "step " << k << ": the plant applies zero torque while its controller is down";
  }
  EXPECT_EQ(f3[200].theta, s3.theta_hat0);  // restarted with its initial Theta_hat
  EXPECT_NE(f3[200].tau, f3[99].tau);
  // Killed for good: zero torque to the end, Theta_hat frozen.
  const scenario gone = crash_scenario("follower-3", false);
  trace g;
  simulator(gone.sim).run(&g);
  for (int k = 100; k <= 300; ++k) EXPECT_EQ(g.f[2][k].theta, g.f[2][100].theta) << k;
  EXPECT_NE(g.f[2][100].theta, g.f[2][99].theta);  // step 99 still adapted
}

TEST(Crashes, ADeadLeaderIsHeldUnderTheHoldPolicy) {
  const scenario sc = crash_scenario("leader");
  ASSERT_EQ(sc.sim.followers[0].missing.policy, missing_policy::hold);
  trace t;
  simulator(sc.sim).run(&t);
  for (int k = 100; k < 200; ++k) EXPECT_EQ(t.f[0][k].xd, t.f[0][99].xd) << k;  // recorded x_d held
  EXPECT_NE(t.f[0][200].xd, t.f[0][99].xd);                                    // live again at k_r
  // Held, the law sees the leader of step 99: the same torque as a run whose leader stands still?
  // Not quite (it moves), but the run is reproducible bit for bit:
  trace again;
  simulator(sc.sim).run(&again);
  for (int k = 0; k <= 300; ++k) ASSERT_EQ(t.f[3][k].q, again.f[3][k].q);
}

TEST(Statistics, TimeBelowAndTailRms) {
  const sim_duration step = sim_duration::from_ns(1'000'000'000);
  tracking_statistics s(sim_time::from_ns(4'000'000'000), step, sim_duration::from_seconds(2.0));
  const double e[] = {1.0, 0.05, 0.2, 0.005, 0.0005};  // t = 0..4 s
  for (int k = 0; k < 5; ++k) s.add(sim_time::at_step(k, step), e[k], 1.0 + k, 10.0 - k, k == 1);
  EXPECT_EQ(s.t_below(0), 3.0);   // last above 0.1 at t = 2
  EXPECT_EQ(s.t_below(1), 3.0);
  EXPECT_EQ(s.t_below(2), 4.0);
  EXPECT_NEAR(s.rms_tail(), std::sqrt((0.005 * 0.005 + 0.0005 * 0.0005) / 2), 1e-15);  // t in (2, 4]
  EXPECT_EQ(s.max_abs_tau(), 5.0);
  EXPECT_EQ(s.min_sigma(), 6.0);
  EXPECT_EQ(s.singular_steps(), 1);
  tracking_statistics never(sim_time::from_ns(1'000'000'000), step, step);
  never.add(sim_time::at_step(0, step), 0.5, 0, 1, false);
  never.add(sim_time::at_step(1, step), 0.5, 0, 1, false);
  EXPECT_FALSE(never.t_below(0).has_value());
}

}  // namespace
}  // namespace armada
