// The sub-step check (armada/substep_check.hpp): its deviation between h and h / 4 is the
// integration error of the run at h, measured against a much finer run (h / 64); RK4's
// error falls as h^4; the candidates of `auto` divide the step; a tolerance no candidate
// meets is refused.
#include <gtest/gtest.h>

#include <filesystem>

#include "armada/scenario.hpp"
#include "armada/substep_check.hpp"

namespace armada {
namespace {

const std::filesystem::path kSource = ARMADA_SOURCE_DIR;

simulation_config example(double substep, double duration) {
  scenario sc = load_scenario((kSource / "deploy/scenarios/paper-example-4.1.yaml").string());
  sc.sim.substep = sim_duration::from_seconds(substep);
  sc.sim.duration = sim_duration::from_seconds(duration);
  return sc.sim;
}

/// Each follower's largest |x_a - x_b| over the run, two configurations side by side.
std::vector<double> max_dx(const simulation_config& a, const simulation_config& b) {
  struct views : step_observer {
    std::span<const follower_view> v;
    void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override { v = f; }
  } va, vb;
  simulator sa(a), sb(b);
  std::vector<double> out(a.followers.size(), 0.0);
  while (sa.advance(&va) & sb.advance(&vb))
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = std::max(out[i], (*va.v[i].x - *vb.v[i].x).norm());
  return out;
}

TEST(SubstepCheck, TheDeviationIsTheErrorAgainstAMuchFinerRun) {
  const simulation_config cfg = example(0.001, 1.0);
  const substep_check c = check_substep(cfg);
  EXPECT_EQ(c.reference.ns(), 250'000);
  EXPECT_EQ(c.horizon.ns(), 1'000'000'000);
  simulation_config fine = cfg;
  fine.substep = sim_duration::from_ns(cfg.substep.ns() / 64);
  const std::vector<double> err = max_dx(cfg, fine);
  ASSERT_EQ(c.followers.size(), err.size());
  for (std::size_t i = 0; i < err.size(); ++i) {
    SCOPED_TRACE("follower " + std::to_string(i + 1));
    EXPECT_GT(err[i], 1e-10) << "an error well above rounding";
    EXPECT_NEAR(c.followers[i].max_dx / err[i], 1.0, 0.05) << c.followers[i].max_dx << " vs " << err[i];
    EXPECT_FALSE(c.followers[i].diverged);
  }
}

TEST(SubstepCheck, Rk4ErrorFallsAsTheFourthPowerOfTheSubstep) {
  const substep_check a = check_substep(example(0.001, 1.0));
  const substep_check b = check_substep(example(0.0005, 1.0));
  for (std::size_t i = 0; i < a.followers.size(); ++i) {
    const double ratio = a.followers[i].max_dx / b.followers[i].max_dx;
    EXPECT_GT(ratio, 10.0) << "follower " << i + 1;
    EXPECT_LT(ratio, 24.0) << "follower " << i + 1;
  }
}

TEST(SubstepCheck, AutoPicksTheLargestCandidateWithinTheTolerance) {
  const sim_duration ms = sim_duration::from_ns(1'000'000);
  const std::vector<sim_duration> c = substep_candidates(ms, sim_duration::from_ns(100'000));
  ASSERT_FALSE(c.empty());
  EXPECT_EQ(c.front().ns(), 1'000'000);
  EXPECT_EQ(c.back().ns(), 100'000);
  for (const sim_duration s : c) EXPECT_EQ(ms.ns() % s.ns(), 0) << s.ns();
  const simulation_config cfg = example(0.0001, 0.5);
  const substep_choice loose = choose_substep(cfg, 1e-6, cfg.duration, sim_duration::from_ns(10'000));
  const substep_choice tight = choose_substep(cfg, 1e-11, cfg.duration, sim_duration::from_ns(10'000));
  EXPECT_GT(loose.substep.ns(), tight.substep.ns());
  EXPECT_LE(loose.tried.back().max_dx(), 1e-6);
  for (std::size_t k = 0; k + 1 < loose.tried.size(); ++k) EXPECT_GT(loose.tried[k].max_dx(), 1e-6) << "a larger one would have done";
  try {
    choose_substep(cfg, 1e-30, cfg.duration, sim_duration::from_ns(100'000));
    FAIL() << "no sub-step meets 1e-30 m";
  } catch (const input_error& e) {
    EXPECT_NE(std::string(e.what()).find("time.tolerance"), std::string::npos) << e.what();
  }
}

// `time.substep: auto` in a scenario: chosen when it is read, recorded, refused where no
// candidate meets the tolerance; time.tolerance needs auto.
TEST(SubstepCheck, AutoInAScenarioIsChosenOnceAndRecorded) {
  const std::string file = (kSource / "deploy/scenarios/paper-example-4.1.yaml").string();
  const scenario sc = load_scenario(file, std::nullopt, builtin_plant_registry(), {"time.substep=auto", "time.tolerance=1e-8"});
  ASSERT_TRUE(sc.substep_auto);
  EXPECT_EQ(sc.substep_auto->tolerance, 1e-8);
  EXPECT_EQ(sc.substep_auto->horizon.ns(), auto_substep_trial.ns());
  EXPECT_LE(sc.substep_auto->estimate, 1e-8);
  EXPECT_EQ(sc.sim.step.ns() % sc.sim.substep.ns(), 0);
  simulation_config again = sc.sim;
  again.duration = auto_substep_trial;
  EXPECT_EQ(check_substep(again).max_dx(), sc.substep_auto->estimate) << "the estimate is the chosen sub-step's check";
  const scenario twice = load_scenario(file, std::nullopt, builtin_plant_registry(), {"time.substep=auto", "time.tolerance=1e-8"});
  EXPECT_EQ(twice.sim.substep.ns(), sc.sim.substep.ns()) << "deterministic: every service of a run chooses the same";
  EXPECT_THROW(load_scenario(file, std::nullopt, builtin_plant_registry(), {"time.tolerance=1e-8"}), scenario_error);
  EXPECT_THROW(load_scenario(file, std::nullopt, builtin_plant_registry(), {"time.substep=auto", "time.tolerance=1e-16"}), scenario_error);
}

}  // namespace
}  // namespace armada
