// The distributed leader observer (observer.hpp), the leaders' exosystems, and the
// non-redundant (n = m = 2) law of eqs. (16), (17) checked against its own identities.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <filesystem>

#include "armada/controller.hpp"
#include "armada/error.hpp"
#include "armada/graph.hpp"
#include "armada/observer.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "test_support.hpp"

namespace armada {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
const std::filesystem::path kSource = ARMADA_SOURCE_DIR;
const sim_duration kStep = sim_duration::from_ns(1'000'000);

// Example 4.1: b = (1, 1, 0, 0); 2 <- 4, 3 <- 2, 4 <- 1, 4 <- 3.
network_graph paper_graph() {
  MatrixXd H(4, 4);
  H << 1, 0, 0, 0, 0, 2, 0, -1, 0, -1, 1, 0, -1, 0, -1, 2;
  return network_graph::from_H(H);
}

sinusoid_leader random_sinusoid_leader(rng& r) {
  std::vector<sinusoid_term> terms;
  for (int k = 0; k < 3; ++k)
    terms.push_back({{r.uniform(-1, 1), r.uniform(-1, 1)}, r.uniform(-2, 2), {r.uniform(-3, 3), r.uniform(-3, 3)}});
  terms.push_back({{0.2, -0.1}, 0.0, {0.4, 1.0}});           // omega = 0: a constant
  terms.push_back({{0.3, 0.1}, terms[0].omega, {0.0, 0.5}});  // a repeated frequency
  return sinusoid_leader({r.uniform(-3, 3), r.uniform(-3, 3)}, terms);
}

void expect_same_sample(const leader_sample& a, const leader_sample& b, double tol) {
  EXPECT_LT((a.x - b.x).norm(), tol);
  EXPECT_LT((a.xd - b.xd).norm(), tol);
  EXPECT_LT((a.xdd - b.xdd).norm(), tol);
}

TEST(Exosystem, GeneratesEachLeaderExactly) {
  // C v(t), C S v(t), C S^2 v(t) equal the leader's x_d, xd_d, xdd_d; exp(S dt) v(t) =
  // v(t + dt); S v equals dv/dt by central differences. Fixed seed.
  rng r(5);
  const sinusoid_leader sl = random_sinusoid_leader(r);
  const paper_eq21_leader pl;
  const constant_leader cl({1.5, -2.0});
  for (const leader_trajectory* L : std::initializer_list<const leader_trajectory*>{&pl, &sl, &cl}) {
    const std::optional<exosystem> exo = L->exosystem();
    ASSERT_TRUE(exo.has_value());
    const MatrixXd S = exo->S();
    EXPECT_LT((S + S.transpose()).norm(), 1e-15);  // skew: exp(S dt) is a rotation
    for (double t : {0.0, 0.37, 5.2, 59.9}) {
      const leader_sample s = L->at(sim_time::from_ns(sim_duration::from_seconds(t).ns()));
      ASSERT_EQ(s.v.size(), exo->dim());
      EXPECT_LT((s.v - exo->state_at(t)).norm(), 1e-15);
      expect_same_sample(exo->output(s.v), s, 1e-12);
      const double dt = 0.013, h = 1e-6;
      EXPECT_LT((exo->transition(dt) * exo->state_at(t) - exo->state_at(t + dt)).norm(), 1e-12);
      const VectorXd fd = (exo->state_at(t + h) - exo->state_at(t - h)) / (2 * h);
      EXPECT_LT((S * exo->state_at(t) - fd).norm(), 1e-8);
    }
  }
}

/// Runs one observer per follower of `g` for `steps` steps with the DDS timing (each uses
/// its neighbours' states of the same step; only b_i > 0 followers get the leader's v(k)).
/// Returns the largest estimate error over followers at each step.
std::vector<double> run_observers(const network_graph& g, const leader_trajectory& L, double mu, std::int64_t steps,
                                  std::vector<leader_observer>& obs) {
  const exosystem exo = *L.exosystem();
  obs.clear();
  for (int i = 0; i < g.size(); ++i) obs.emplace_back(exo, observer_gains{mu, {}}, kStep);
  std::vector<double> worst;
  std::vector<exo_vector> published(obs.size());
  std::vector<neighbour_estimate> inbox;
  for (std::int64_t k = 0; k <= steps; ++k) {
    const leader_sample s = L.at(sim_time::at_step(k, kStep));
    double w = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      published[i] = obs[i].state();
      const leader_sample e = obs[i].estimate();
      w = std::max({w, (e.x - s.x).norm(), (e.xd - s.xd).norm(), (e.xdd - s.xdd).norm()});
    }
    worst.push_back(w);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      inbox.clear();
      for (const neighbour& nb : g.neighbours(static_cast<int>(i)))
        inbox.push_back({nb.weight, published[static_cast<std::size_t>(nb.index)]});
      const double b = g.leader_weights()[static_cast<Eigen::Index>(i)];
      obs[i].advance(inbox, b > 0 ? &s.v : nullptr, b);
    }
  }
  return worst;
}

TEST(LeaderObserver, ConvergesOnThePaperGraphFromZero) {
  const paper_eq21_leader L;
  std::vector<leader_observer> obs;
  const std::vector<double> worst = run_observers(paper_graph(), L, 10.0, 10'000, obs);
  EXPECT_GT(worst.front(), 4.0);  // v_hat(0) = 0: x_d_hat = 0, far from (4.2, 4.9)
  EXPECT_LT(worst[2000], 0.1);    // rate mu * min Re lambda(H) = 10 * 0.53
  EXPECT_LT(worst.back(), 1e-9);
  // Decreasing until it reaches the rounding floor (the leader's v(t) comes from sin/cos
  // of t, the estimate from repeated rotations).
  for (std::size_t k = 1000; k < worst.size(); k += 500)
    if (worst[k - 500] > 1e-10) {
      EXPECT_LT(worst[k], worst[k - 500]) << k;
    }
}

TEST(LeaderObserver, ConvergesOnRandomSpanningGraphs) {
  rng r(2024);
  for (int trial = 0; trial < 4; ++trial) {
    const network_graph g = random_spanning_graph(r, 6, 0.2);
    const sinusoid_leader L = random_sinusoid_leader(r);
    std::vector<leader_observer> obs;
    const std::vector<double> worst = run_observers(g, L, 20.0, 20'000, obs);
    EXPECT_GT(worst.front(), 0.1) << trial;
    EXPECT_LT(worst.back(), 1e-6) << trial;
  }
}

TEST(LeaderObserver, UninformedFollowerNeverUsesTheLeader) {
  const paper_eq21_leader L;
  const exosystem exo = *L.exosystem();
  rng r(11);
  exo_vector v0(exo.dim()), nbv(exo.dim()), lead_a(exo.dim()), lead_b(exo.dim());
  for (int k = 0; k < exo.dim(); ++k) {
    v0[k] = r.uniform(-1, 1);
    nbv[k] = r.uniform(-1, 1);
    lead_a[k] = r.uniform(-1, 1);
    lead_b[k] = r.uniform(-5, 5);
  }
  const neighbour_estimate nb{0.8, nbv};
  auto one_step = [&](const exo_vector* lead, double b) {
    leader_observer o(exo, {10.0, v0}, kStep);
    o.advance(std::span<const neighbour_estimate>(&nb, 1), lead, b);
    return exo_vector(o.state());
  };
  // b_i = 0: the leader value passed has no effect at all, nor does passing none.
  EXPECT_EQ(one_step(&lead_a, 0.0), one_step(&lead_b, 0.0));
  EXPECT_EQ(one_step(&lead_a, 0.0), one_step(nullptr, 0.0));
  // b_i > 0: it does (so the check above could fail).
  EXPECT_NE(one_step(&lead_a, 1.0), one_step(&lead_b, 1.0));
}

/// Records each follower's estimate of the leader per step.
struct estimates final : step_observer {
  std::vector<std::vector<leader_sample>> est;
  std::vector<std::vector<double>> e;
  void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override {
    est.resize(f.size());
    e.resize(f.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      EXPECT_NE(f[i].estimate, nullptr);
      if (f[i].estimate) est[i].push_back(*f[i].estimate);
      e[i].push_back(f[i].out->e.norm());
    }
  }
};

scenario observer_scenario() {
  return load_scenario((kSource / "deploy/scenarios/paper-example-4.1-observer.yaml").string());
}

TEST(SimulatorObserver, LeaderReachesUninformedFollowersOneHopPerStep) {
  // Two runs whose leaders differ (constant points): at step 1 only the informed
  // followers 1 and 2 have moved apart; follower 3 (hears 2) and 4 (hears 1 and 3) see
  // the difference one step later through their neighbours' published estimates, never
  // from the leader itself.
  scenario a = observer_scenario(), b = observer_scenario();
  a.sim.duration = b.sim.duration = sim_duration::from_seconds(0.005);
  a.sim.leader = {leader_config::kind::constant, {4.0, 3.0}, {}};
  b.sim.leader = {leader_config::kind::constant, {4.5, 2.0}, {}};
  for (scenario* sc : {&a, &b})
    for (auto& f : sc->sim.followers) f.observer = observer_gains{500.0, {}, false};  // v_i(0) = 0 in both
  estimates ea, eb;
  simulator(a.sim).run(&ea);
  simulator(b.sim).run(&eb);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(ea.est[i][0].x, eb.est[i][0].x);  // all start from 0
  EXPECT_NE(ea.est[0][1].x, eb.est[0][1].x);
  EXPECT_NE(ea.est[1][1].x, eb.est[1][1].x);
  EXPECT_EQ(ea.est[2][1].x, eb.est[2][1].x);
  EXPECT_EQ(ea.est[3][1].x, eb.est[3][1].x);
  EXPECT_NE(ea.est[2][2].x, eb.est[2][2].x);
  EXPECT_NE(ea.est[3][2].x, eb.est[3][2].x);
}

TEST(SimulatorObserver, EstimatesConvergeInTheClosedLoop) {
  scenario sc = load_scenario((kSource / "deploy/scenarios/paper-example-4.1-recommended-observer.yaml").string());
  sc.sim.duration = sim_duration::from_seconds(8.0);
  for (auto& f : sc.sim.followers) f.observer = observer_gains{20.0, {}, false};  // from zero, slowly
  simulator sim(sc.sim);
  estimates cap;
  sim.run(&cap);
  paper_eq21_leader L;
  for (std::size_t i = 0; i < 4; ++i) {
    const leader_sample truth = L.at(sim_time::at_step(8000, kStep));
    EXPECT_LT((cap.est[i].back().x - truth.x).norm(), 1e-6) << "follower " << i + 1;
    EXPECT_GT((cap.est[i].front().x - L.at(sim_time::from_ns(0)).x).norm(), 4.0);
  }
}

TEST(SimulatorObserver, OwnPositionStartsTheEstimateAtTheEndEffector) {
  scenario sc = observer_scenario();
  sc.sim.duration = sim_duration::from_seconds(0.002);
  simulator sim(sc.sim);
  estimates cap;
  struct both final : step_observer {
    estimates* est;
    std::vector<Eigen::Vector2d> x;
    void on_step(std::int64_t k, sim_time t, const leader_sample& L, std::span<const follower_view> f) override {
      est->on_step(k, t, L, f);
      if (k == 0)
        for (const auto& v : f) x.push_back(*v.x);
    }
  } obs;
  obs.est = &cap;
  sim.run(&obs);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_LT((cap.est[i][0].x - obs.x[i]).norm(), 1e-12) << "follower " << i + 1;
  // A constant leader's C has rank 1: the estimate starts at the nearest point it can reach.
  const constant_leader cl({3.0, 4.0});
  const exo_vector v = least_norm_state(*cl.exosystem(), {6.0, 8.0});
  EXPECT_NEAR(v[0], 2.0, 1e-12);
}

TEST(SimulatorObserver, OffLeavesRunsUnchanged) {
  // Without the key the scenario is the paper's, bit for bit.
  scenario with = observer_scenario();
  const scenario paper = load_scenario((kSource / "deploy/scenarios/paper-example-4.1.yaml").string());
  for (auto& f : with.sim.followers) f.observer.reset();
  with.sim.duration = sim_duration::from_seconds(0.3);
  scenario p = paper;
  p.sim.duration = with.sim.duration;
  struct errs final : step_observer {
    std::vector<double> e;
    void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override {
      for (const auto& v : f) {
        EXPECT_EQ(v.estimate, nullptr);
        e.push_back(v.out->e.norm());
        e.push_back(v.out->tau.norm());
      }
    }
  } a, b;
  simulator(with.sim).run(&a);
  simulator(p.sim).run(&b);
  EXPECT_EQ(a.e, b.e);
}

TEST(SimulatorObserver, GainConditionIsChecked) {
  const MatrixXd H = paper_graph().H();
  EXPECT_LT(observer_spectral_radius(H, VectorXd::Constant(4, 10.0), 0.001), 1.0);
  EXPECT_GT(observer_spectral_radius(H, VectorXd::Constant(4, 2000.0), 0.001), 1.0);
  scenario sc = observer_scenario();
  for (auto& f : sc.sim.followers) f.observer->mu = 2000.0;
  EXPECT_THROW({ simulator s(sc.sim); }, input_error);
  scenario some = observer_scenario();
  some.sim.followers[2].observer.reset();
  EXPECT_THROW({ simulator s(some.sim); }, input_error);
}

// --- Non-redundant arms: eqs. (16), (17) ---------------------------------------------

TEST(NonRedundant, LawSatisfiesItsIdentities) {
  // n = m = 2: J+ = J^-1, the null-space term vanishes, and
  //   y = J^-1 (xd_d - eps),  J s = -xd_d + eps + J qd  (eq. 16),
  //   ydot = J^-1 (xdd_d - epsdot) + d(J^-1)/dt (xd_d - eps), d(J^-1)/dt = -J^-1 Jdot J^-1.
  // Closed loop (eq. 12): with tau of eq. (17) applied to the true arm,
  //   M sdot + C s + F s = Y (Theta_hat - Theta) - kp J^T e.
  rng r(1616);
  for (int trial = 0; trial < 40; ++trial) {
    const arm_params a = test::random_arm(r, 2);
    const planar_arm m(link_lengths(a), {0, 9.8});
    const VectorXd theta = m.theta(a);
    const VectorXd theta_hat = theta + test::random_vector(r, theta.size(), -0.5, 0.5);
    controller_config cfg;
    cfg.kp = 9.5;
    cfg.subtask.type = subtask_config::kind::joint_centering;  // must have no effect at n = 2
    cfg.subtask.gain = 2.0;
    adaptive_controller c(m, cfg, theta_hat);
    const VectorXd q = test::random_vector(r, 2, -3, 3), qd = test::random_vector(r, 2, -2, 2);
    const neighbour_state nb{0.6, {r.uniform(-2, 2), r.uniform(-2, 2)}, {r.uniform(-1, 1), r.uniform(-1, 1)}};
    leader_sample L;
    L.x = {r.uniform(-2, 2), r.uniform(-2, 2)};
    L.xd = {r.uniform(-1, 1), r.uniform(-1, 1)};
    L.xdd = {r.uniform(-1, 1), r.uniform(-1, 1)};
    const double b = 1.2;
    const controller_output o = c.compute({q, qd, std::span<const neighbour_state>(&nb, 1), L, b});
    if (o.sigma_min < 0.05) continue;
    arm_workspace ws(m);
    ws.set_angles(q);
    MatrixXd J(2, 2), Jd(2, 2);
    jacobian(ws, J);
    jacobian_dot(ws, qd, Jd);
    const Eigen::Matrix2d Ji = J.inverse();
    const Eigen::Vector2d x = o.x, xdot = J * qd;
    const Eigen::Vector2d eps = b * (x - L.x) + nb.weight * (x - nb.x);
    const Eigen::Vector2d epsd = b * (xdot - L.xd) + nb.weight * (xdot - nb.xd);
    EXPECT_LT((o.p - Ji * (L.xd - eps)).norm(), 1e-9 * (1 + o.p.norm()));
    EXPECT_LT((J * o.s - (-L.xd + eps + J * qd)).norm(), 1e-9 * (1 + o.s.norm()));
    const Eigen::Vector2d yd = Ji * (L.xdd - epsd) - Ji * Jd * Ji * (L.xd - eps);
    EXPECT_LT((o.pd - yd).norm(), 1e-8 * (1 + yd.norm()));
    EXPECT_LT(o.subtask_error, 1e-9);
    // Closed loop.
    VectorXd qdd(2);
    ASSERT_TRUE(forward_dynamics(ws, qd, o.tau, theta, qdd));
    const VectorXd sd = qdd - o.pd;
    MatrixXd M(2, 2), C(2, 2), Y(2, theta.size());
    mass_matrix(ws, theta, M);
    coriolis_matrix(ws, qd, theta, C);
    regressor(ws, qd, o.p, o.pd, Y);
    const Eigen::Matrix2d F = Eigen::Vector2d(a.friction[0], a.friction[1]).asDiagonal();
    const VectorXd lhs = M * sd + C * o.s + F * o.s;
    const VectorXd rhs = Y * (theta_hat - theta) - cfg.kp * J.transpose() * (x - L.x);
    EXPECT_LT((lhs - rhs).norm(), 1e-8 * (1 + rhs.norm())) << trial;
  }
}

TEST(NonRedundant, SingularJacobianIsDampedNotNaN) {
  // q2 = 0: the 2-link arm is stretched, det J = 0, J^-1 does not exist.
  const planar_arm m({1.2, 0.9}, {0, 9.8});
  arm_params a;
  a.links = {{1, 1.2, 0.6, 0.1}, {1, 0.9, 0.45, 0.1}};
  a.friction = {1, 1};
  controller_config cfg;
  cfg.damping = 0.05;
  adaptive_controller c(m, cfg, m.theta(a));
  const VectorXd q = (VectorXd(2) << 0.4, 0.0).finished(), qd = (VectorXd(2) << 0.1, -0.2).finished();
  leader_sample L;
  L.x = {0.5, 1.0};
  const auto& o = c.compute({q, qd, {}, L, 1.0});
  EXPECT_LT(o.sigma_min, 1e-9);
  EXPECT_TRUE(o.tau.allFinite());
  EXPECT_TRUE(o.p.allFinite());
  EXPECT_TRUE(o.pd.allFinite());
  EXPECT_LT(o.p.norm(), 1e3);
}

// --- Scenarios ------------------------------------------------------------------------

/// RMS of |e_i| over the last 10 s (t > 50 s of a 60 s run), per follower.
struct tail_rms final : step_observer {
  std::vector<double> sq;
  std::vector<int> n;
  std::vector<double> first;
  void on_step(std::int64_t k, sim_time t, const leader_sample&, std::span<const follower_view> f) override {
    sq.resize(f.size());
    n.resize(f.size());
    first.resize(f.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (k == 0) first[i] = f[i].out->e.norm();
      if (t.seconds() > 50.0) {
        sq[i] += f[i].out->e.squaredNorm();
        ++n[i];
      }
    }
  }
  double rms(std::size_t i) const { return std::sqrt(sq[i] / n[i]); }
};

TEST(Scenarios, MixedTwoAndThreeLinkNetworkTracks) {
  // 3-link (eqs. 6, 9) and 2-link (eqs. 16, 17) arms in one network, Theta_hat(0) = 0;
  // with the leader at every follower and with the leader observer.
  scenario sc = load_scenario((kSource / "deploy/scenarios/mixed-dof.yaml").string());
  bool two = false, three = false;
  for (const auto& f : sc.sim.followers) {
    two = two || f.arm.links.size() == 2;
    three = three || f.arm.links.size() == 3;
  }
  ASSERT_TRUE(two && three);
  ASSERT_EQ(sc.sim.duration.ns(), 60'000'000'000);
  tail_rms full, est;
  simulator(sc.sim).run(&full);
  for (auto& f : sc.sim.followers) f.observer = observer_gains{500.0, {}, true};
  simulator(sc.sim).run(&est);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_GT(full.first[i], 1.0) << "follower " << i + 1 << " must start away from the leader";
    EXPECT_LT(full.rms(i), 0.01) << "follower " << i + 1;  // measured 1.4-2.9 mm at seed 3
    EXPECT_LT(est.rms(i), 0.01) << "follower " << i + 1;
  }
}

TEST(Scenarios, ObserverPresetsTrackLikeFullInformation) {
  // The acceptance check, in-process: with the leader only at followers 1 and 2,
  // every follower's RMS |e| over the last 10 s is within 10% of the same scenario with
  // the leader's state at every follower.
  for (const char* base : {"paper-example-4.1", "paper-example-4.1-recommended"}) {
    const scenario with = load_scenario((kSource / "deploy/scenarios" / (std::string(base) + "-observer.yaml")).string());
    scenario without = with;
    for (auto& f : without.sim.followers) f.observer.reset();
    const scenario original = load_scenario((kSource / "deploy/scenarios" / (std::string(base) + ".yaml")).string());
    tail_rms a, b;
    simulator(with.sim).run(&a);
    simulator(without.sim).run(&b);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_LT(std::abs(a.rms(i) / b.rms(i) - 1.0), 0.1) << base << " follower " << i + 1 << ": " << a.rms(i) << " vs " << b.rms(i);
      // The observer file is the original plus the observer, nothing else.
      EXPECT_EQ(without.sim.followers[i].q0, original.sim.followers[i].q0);
      EXPECT_EQ(without.sim.followers[i].controller.kp, original.sim.followers[i].controller.kp);
      EXPECT_EQ(without.sim.followers[i].controller.adaptation_gain, original.sim.followers[i].controller.adaptation_gain);
      EXPECT_EQ(without.sim.followers[i].theta_hat0, original.sim.followers[i].theta_hat0);
    }
  }
}

}  // namespace
}  // namespace armada
