// MuJoCo as a plant engine (libs/mujoco, libs/plants): the generated model's own M(q) and
// bias equal planar_arm's; MuJoCo's RK4 follows the builtin plant; user models are checked
// against the arm; divergence, determinism, no allocation; the known-parameters scenario.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "armada/error.hpp"
#include "armada/mujoco/model.hpp"
#include "armada/mujoco/plant.hpp"
#include "armada/plants.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "test_support.hpp"

namespace armada {
namespace {

const std::string kSource = ARMADA_SOURCE_DIR;
const sim_duration kStep = sim_duration::from_ns(1'000'000), kSub = sim_duration::from_ns(100'000);

struct named_arm {
  std::string name;
  arm_params arm;
  Eigen::Vector2d gravity;
};

/// The paper's arms as the shipped scenario reads them, and seeded random arms with n = 2,
/// 4, 6 under a gravity vector with both components (so its mapping to MuJoCo is checked).
std::vector<named_arm> test_arms() {
  std::vector<named_arm> out;
  const scenario sc = load_scenario(kSource + "/deploy/scenarios/paper-example-4.1.yaml", std::nullopt, plant_engines());
  for (const follower_setup& f : sc.sim.followers) out.push_back({"paper arm " + std::to_string(f.id), f.arm, sc.sim.gravity});
  rng r(1414);
  for (int n : {2, 4, 6}) out.push_back({"random arm n=" + std::to_string(n), test::random_arm(r, n), {2.5, -9.1}});
  return out;
}

follower_setup mujoco_setup(const arm_params& a, const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0,
                            plant_integrator integrator = plant_integrator::rk4) {
  follower_setup s;
  s.arm = a;
  s.q0 = q0;
  s.qd0 = qd0;
  s.plant.engine = plant_engine_kind::mujoco;
  s.plant.integrator = integrator;
  return s;
}

mujoco::mujoco_plant& as_mujoco(plant_engine& p) {
  auto* m = dynamic_cast<mujoco::mujoco_plant*>(&p);
  if (!m) throw std::logic_error("not a MuJoCo plant");
  return *m;
}

/// max |a - b| / max |b|.
double relative_error(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-300);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const input_error& e) {
    return e.what();
  }
  return "(no error)";
}

// Friction: MuJoCo models the viscous friction F qd as joint damping, a passive force
// (qfrc_passive = -F qd), not part of qfrc_bias. So qfrc_bias is compared with C qd + G
// and -qfrc_passive with F qd, each to 1e-10 relative.
TEST(MuJoCo, GeneratedModelHasTheArmsMassMatrixAndBias) {
  for (const named_arm& t : test_arms()) {
    SCOPED_TRACE(t.name);
    const int n = static_cast<int>(t.arm.links.size());
    const planar_arm model(link_lengths(t.arm), t.gravity);
    const Eigen::VectorXd theta = model.theta(t.arm);
    auto p = make_plant(mujoco_setup(t.arm, Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)), model);
    mujoco::mujoco_plant& mp = as_mujoco(*p);
    const mjModel* m = mp.raw_model();
    mjData* d = mp.raw_data();
    ASSERT_EQ(m->nv, n);
    arm_workspace ws(model);
    Eigen::MatrixXd M(n, n), C(n, n), Mmj(n, n);
    Eigen::VectorXd G(n), bias(n), passive(n);
    std::vector<mjtNum> full(static_cast<std::size_t>(n * n));
    rng r(77);
    double worst_M = 0, worst_bias = 0, worst_friction = 0;
    for (int k = 0; k < 25; ++k) {
      const Eigen::VectorXd q = test::random_vector(r, n, -std::numbers::pi, std::numbers::pi);
      const Eigen::VectorXd qd = test::random_vector(r, n, -3.0, 3.0);
      for (int a = 0; a < n; ++a) {
        d->qpos[mp.joints().qpos[static_cast<std::size_t>(a)]] = q[a];
        d->qvel[mp.joints().dofs[static_cast<std::size_t>(a)]] = qd[a];
      }
      mj_forward(m, d);
      mj_fullM(m, full.data(), d->qM);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) Mmj(i, j) = full[static_cast<std::size_t>(i * n + j)];
      for (int i = 0; i < n; ++i) {
        bias[i] = d->qfrc_bias[i];
        passive[i] = -d->qfrc_passive[i];
      }
      ws.set_angles(q);
      mass_matrix(ws, theta, M);
      coriolis_matrix(ws, qd, theta, C);
      gravity_vector(ws, theta, G);
      Eigen::VectorXd friction(n);
      for (int i = 0; i < n; ++i) friction[i] = theta[model.index_friction(i)] * qd[i];
      worst_M = std::max(worst_M, relative_error(Mmj, M));
      worst_bias = std::max(worst_bias, relative_error(bias, C * qd + G));
      worst_friction = std::max(worst_friction, relative_error(passive, friction));
    }
    EXPECT_LE(worst_M, 1e-10);
    EXPECT_LE(worst_bias, 1e-10);
    EXPECT_LE(worst_friction, 1e-10);
    std::printf("  %-16s M %.2e  C qd + G %.2e  F qd %.2e (largest relative differences)\n", t.name.c_str(), worst_M, worst_bias,
                worst_friction);
  }
}

// The same torque sequence into both engines: MuJoCo's RK4 and the builtin RK4 at 0.1 ms.
TEST(MuJoCo, OpenLoopTrajectoryMatchesTheBuiltinPlant) {
  for (const named_arm& t : test_arms()) {
    SCOPED_TRACE(t.name);
    const int n = static_cast<int>(t.arm.links.size());
    const planar_arm model(link_lengths(t.arm), t.gravity);
    rng r(2718);
    const Eigen::VectorXd q0 = test::random_vector(r, n, -1.0, 1.0), qd0 = test::random_vector(r, n, -1.0, 1.0);
    const Eigen::VectorXd amp = test::random_vector(r, n, -15.0, 15.0), omega = test::random_vector(r, n, 1.0, 6.0);
    plant builtin(model, model.theta(t.arm), q0, qd0);
    auto mj = make_plant(mujoco_setup(t.arm, q0, qd0), model);
    Eigen::VectorXd tau(n);
    double worst = 0, travel = 0;
    for (int k = 0; k < 1000; ++k) {
      const double tk = 1e-3 * k;
      for (int i = 0; i < n; ++i) tau[i] = amp[i] * std::sin(omega[i] * tk + i);
      ASSERT_TRUE(builtin.step(tau, kStep, kSub));
      ASSERT_TRUE(mj->step(tau, kStep, kSub));
      worst = std::max(worst, (builtin.q() - mj->q()).cwiseAbs().maxCoeff());
      travel = std::max(travel, (builtin.q() - q0).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst, 1e-6);
    EXPECT_GE(travel, 0.2) << "the arm must move for the comparison to mean something";
    std::printf("  %-16s largest |q_mujoco - q_builtin| over 1 s: %.2e rad (joints travel up to %.2f rad)\n", t.name.c_str(), worst,
                travel);
  }
}

TEST(MuJoCo, EulerAndImplicitDifferFromRk4ButStayClose) {  // the integrator key reaches MuJoCo
  const arm_params a = test::paper_arm(2);
  const planar_arm model(link_lengths(a), {0, 9.8});
  const Eigen::Vector3d q0(0.4, -0.3, 0.8), qd0(0.0, 0.5, -0.5);
  auto rk4 = make_plant(mujoco_setup(a, q0, qd0), model);
  auto euler = make_plant(mujoco_setup(a, q0, qd0, plant_integrator::euler), model);
  auto implicit = make_plant(mujoco_setup(a, q0, qd0, plant_integrator::implicit), model);
  EXPECT_EQ(as_mujoco(*euler).raw_model()->opt.integrator, mjINT_EULER);
  EXPECT_EQ(as_mujoco(*implicit).raw_model()->opt.integrator, mjINT_IMPLICIT);
  const Eigen::Vector3d tau(3.0, -2.0, 1.0);
  for (int k = 0; k < 200; ++k)
    for (plant_engine* p : {rk4.get(), euler.get(), implicit.get()}) ASSERT_TRUE(p->step(tau, kStep, kSub));
  for (plant_engine* p : {euler.get(), implicit.get()}) {
    const double d = (p->q() - rk4->q()).cwiseAbs().maxCoeff();
    EXPECT_GT(d, 1e-9);  // a first-order scheme is not RK4
    EXPECT_LT(d, 1e-2);  // but integrates the same arm
  }
}

TEST(MuJoCo, SameInputsGiveTheSameBits) {
  const arm_params a = test::paper_arm(3);
  const planar_arm model(link_lengths(a), {0, 9.8});
  const Eigen::Vector3d q0(0.4, -0.3, 0.8), qd0(0.0, 0.5, -0.5);
  auto run = [&](plant_engine& p) {
    std::vector<double> out;
    Eigen::Vector3d tau;
    for (int k = 0; k < 500; ++k) {
      tau << 5 * std::sin(0.01 * k), -3 * std::cos(0.02 * k), 1.0;
      EXPECT_TRUE(p.step(tau, kStep, kSub));
      out.insert(out.end(), p.q().data(), p.q().data() + 3);
      out.insert(out.end(), p.qd().data(), p.qd().data() + 3);
    }
    return out;
  };
  auto p1 = make_plant(mujoco_setup(a, q0, qd0), model);
  auto p2 = make_plant(mujoco_setup(a, q0, qd0), model);
  const auto first = run(*p1), second = run(*p2);
  p1->reset(q0, qd0);
  const auto again = run(*p1);  // reset leaves nothing behind
  ASSERT_EQ(first.size(), second.size());
  EXPECT_EQ(std::memcmp(first.data(), second.data(), first.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(first.data(), again.data(), first.size() * sizeof(double)), 0);
}

TEST(MuJoCo, DivergenceStopsAtTheLastGoodSubstep) {
  const arm_params a = test::paper_arm(1);
  const planar_arm model(link_lengths(a), {0, 9.8});
  const Eigen::Vector3d q0(0.4, -0.3, 0.8), qd0 = Eigen::Vector3d::Zero();
  auto p = make_plant(mujoco_setup(a, q0, qd0), model);
  // |qd| passes max_speed within the first sub-step: the state stays at q0.
  EXPECT_FALSE(p->step(Eigen::Vector3d(1e9, 0, 0), kStep, kSub));
  EXPECT_EQ(p->q(), Eigen::VectorXd(q0));
  EXPECT_EQ(p->qd(), Eigen::VectorXd(qd0));
  // So large that MuJoCo itself finds qacc bad (and would reset the state to qpos0).
  p->reset(q0, qd0);
  EXPECT_FALSE(p->step(Eigen::Vector3d(1e14, 0, 0), kStep, kSub));
  EXPECT_EQ(p->q(), Eigen::VectorXd(q0));
  // A milder blow-up: some sub-steps are good, the state is theirs (finite, within max_speed).
  p->reset(q0, qd0);
  bool ok = true;
  int steps = 0;
  for (; steps < 2000 && ok; ++steps) ok = p->step(Eigen::Vector3d(1e7, 0, 0), kStep, kSub);
  EXPECT_GT(steps, 1);
  EXPECT_FALSE(ok);
  EXPECT_TRUE(p->q().allFinite());
  EXPECT_LE(p->qd().cwiseAbs().maxCoeff(), plant::max_speed);
  EXPECT_NE(p->q(), Eigen::VectorXd(q0));
}

TEST(MuJoCo, PlantStepDoesNotAllocate) {
  const arm_params a = test::paper_arm(1);
  const planar_arm model(link_lengths(a), {0, 9.8});
  auto p = make_plant(mujoco_setup(a, Eigen::Vector3d(0.4, -0.3, 0.8), Eigen::Vector3d::Zero()), model);
  const Eigen::Vector3d tau(3.0, -2.0, 1.0);
  ASSERT_TRUE(p->step(tau, kStep, kSub));
  armada::test::allocation_counter counter;
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(p->step(tau, kStep, kSub));
  EXPECT_EQ(counter.count(), 0u);
}

TEST(MuJoCo, GeneratedModelIsTheArm) {
  const arm_params a = test::paper_arm(4);
  const planar_arm model(link_lengths(a), {0, 9.8});
  follower_setup s = mujoco_setup(a, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const std::string xml = generated_mjcf(s, model, kSub);
  const mujoco::model m = mujoco::model::from_text(xml, "generated");
  EXPECT_EQ(m.get()->opt.timestep, 1e-4);
  EXPECT_EQ(m.get()->opt.gravity[0], 0.0);
  EXPECT_EQ(m.get()->opt.gravity[1], 9.8);
  EXPECT_EQ(m.get()->opt.gravity[2], 0.0);
  const mujoco::chain c = mujoco::check_chain(m, model);
  ASSERT_EQ(c.lengths.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(c.lengths[i], a.links[i].length, 1e-12);
  for (int b = 1; b <= 3; ++b) EXPECT_EQ(m.get()->body_mass[b], a.links[static_cast<std::size_t>(b - 1)].mass);  // read back exactly
  EXPECT_EQ(m.get()->opt.integrator, mjINT_RK4);
  // A point-mass link (inertia 0) cannot be a MuJoCo body.
  arm_params point = a;
  point.links[1].inertia = 0.0;
  EXPECT_NE(error_of([&] { mujoco::generate_mjcf(point, {0, 9.8}); }).find("link 2: MuJoCo needs an inertia"), std::string::npos);
}

TEST(MuJoCo, PayloadModelIsAcceptedAndHeavier) {
  const scenario sc = load_scenario(kSource + "/deploy/scenarios/mujoco-payload.yaml", std::nullopt, plant_engines());
  const follower_setup& f = sc.sim.followers[0];
  ASSERT_EQ(f.plant.engine, plant_engine_kind::mujoco);
  ASSERT_NE(f.plant.model.find("deploy/models/"), std::string::npos) << f.plant.model;
  const planar_arm model(link_lengths(f.arm), sc.sim.gravity);
  const mujoco::model m = mujoco::model::from_file(f.plant.model);
  mujoco::check_chain(m, model);
  double model_mass = 0, scenario_mass = 0;
  for (int b = 1; b < m.get()->nbody; ++b) model_mass += m.get()->body_mass[b];
  for (const link_params& k : f.arm.links) scenario_mass += k.mass;
  EXPECT_NEAR(model_mass - scenario_mass, 0.3 * f.arm.links.back().mass, 1e-12);  // +30 % of the last link
  for (std::size_t i = 1; i < sc.sim.followers.size(); ++i) EXPECT_TRUE(sc.sim.followers[i].plant.model.empty());
}

TEST(MuJoCo, SimulatorNeedsAFactoryForMujocoPlants) {
  scenario sc = load_scenario(kSource + "/deploy/scenarios/paper-example-4.1-mujoco.yaml", std::nullopt, plant_engines());
  // The parser sets every engine's factory; a configuration built without it says so.
  ASSERT_TRUE(static_cast<bool>(sc.sim.make_plant));
  EXPECT_EQ(error_of([&] { simulator sim(sc.sim); }), "(no error)");
  sc.sim.make_plant = nullptr;
  EXPECT_NE(error_of([&] { simulator sim(sc.sim); }).find("follower 1: plant engine mujoco needs a plant factory"), std::string::npos);
}

/// The last time each follower's |x_i - x_d| was above `bound`.
struct last_above final : step_observer {
  explicit last_above(double b) : bound(b) {}
  double bound;
  std::vector<double> t;
  std::vector<bool> diverged;
  std::int64_t steps = 0;  // steps observed
  void on_step(std::int64_t, sim_time now, const leader_sample& L, std::span<const follower_view> f) override {
    ++steps;
    t.resize(f.size(), 0.0);
    diverged.resize(f.size(), false);
    for (std::size_t i = 0; i < f.size(); ++i) {
      if ((*f[i].x - L.x).norm() >= bound) t[i] = now.seconds();
      diverged[i] = f[i].diverged.has_value();
    }
  }
};

TEST(MuJoCo, KnownParametersScenarioTracksWithin15Seconds) {
  scenario sc = load_scenario(kSource + "/deploy/scenarios/paper-example-4.1-mujoco.yaml", std::nullopt, plant_engines());
  for (const follower_setup& f : sc.sim.followers) {
    ASSERT_EQ(f.plant.engine, plant_engine_kind::mujoco);
    ASSERT_EQ(f.plant.integrator, plant_integrator::rk4);
    ASSERT_FALSE(f.controller.adapt);
  }
  ASSERT_EQ(sc.sim.substep, sim_duration::from_ns(500'000));  // the preset's (docs/performance.md: 7e-8 m from 0.1 ms)
  override_duration(sc, 20.0);  // 5 s past the bound: the error must stay below
  sc.sim.make_plant = make_plant;
  simulator sim(sc.sim);
  last_above obs(1e-3);
  sim.run(&obs);
  // Every step of every follower was seen: else the bound below holds for nothing.
  ASSERT_EQ(obs.steps, sim.steps() + 1);
  ASSERT_EQ(obs.t.size(), sc.sim.followers.size());
  for (std::size_t i = 0; i < obs.t.size(); ++i) {
    EXPECT_GT(obs.t[i], 0.0) << "follower " << i + 1 << " must start away from the leader";
    EXPECT_FALSE(obs.diverged[i]) << "follower " << i + 1;
    EXPECT_LE(obs.t[i], 15.0) << "follower " << i + 1;
    std::printf("  follower %zu: |e| < 1e-3 m from t = %.3f s\n", i + 1, obs.t[i]);
  }
}

}  // namespace
}  // namespace armada
