// The per-step path allocates nothing: controller, plant and whole simulator steps, once
// constructed, run with a heap-allocation counter at zero.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "armada/controller.hpp"
#include "armada/plant.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "test_support.hpp"

namespace armada {
namespace {

TEST(NoAllocation, CounterSeesAllocations) {  // the checks below could not fail otherwise
  armada::test::allocation_counter counter;
  auto* v = new Eigen::VectorXd(50);
  v->setZero();
  delete v;
  EXPECT_GE(counter.count(), 2u);
}

TEST(NoAllocation, ControllerAndPlantSteps) {
  const arm_params a = test::paper_arm(1);
  const planar_arm m(link_lengths(a), {0, 9.8});
  controller_config cfg;
  cfg.subtask.type = subtask_config::kind::paper_eq22;
  cfg.damping = 0.01;
  cfg.ks = 1.0;
  cfg.torque_limit = 100.0;
  adaptive_controller c(m, cfg, m.theta(a));
  plant p(m, m.theta(a), Eigen::Vector3d(0.3, -0.4, 0.5), Eigen::Vector3d::Zero());
  const neighbour_state nbs[2] = {{1.0, {4.0, 3.0}, {0.1, 0.0}}, {0.5, {4.1, 3.2}, {0.0, 0.1}}};
  paper_eq21_leader leader;
  const sim_duration step = sim_duration::from_ns(1'000'000), sub = sim_duration::from_ns(100'000);
  armada::test::allocation_counter counter;
  for (int k = 0; k < 200; ++k) {
    const leader_sample L = leader.at(sim_time::at_step(k, step));
    const controller_output& o = c.compute({p.q(), p.qd(), nbs, L, 1.0});
    ASSERT_TRUE(p.step(o.tau, step, sub));
    c.adapt(step);
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST(NoAllocation, SimulatorSteps) {
  scenario sc = load_scenario(std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1.yaml");
  simulator sim(sc.sim);
  ASSERT_TRUE(sim.advance(nullptr));  // the first step may size buffers
  armada::test::allocation_counter counter;
  for (int k = 0; k < 500; ++k) ASSERT_TRUE(sim.advance(nullptr));
  EXPECT_EQ(counter.count(), 0u);
}

TEST(NoAllocation, SimulatorStepsWithLeaderObserver) {
  scenario sc = load_scenario(std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1-observer.yaml");
  ASSERT_TRUE(sc.sim.followers[0].observer.has_value());
  simulator sim(sc.sim);
  ASSERT_TRUE(sim.advance(nullptr));
  armada::test::allocation_counter counter;
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(sim.advance(nullptr));
  EXPECT_EQ(counter.count(), 0u);
}

}  // namespace
}  // namespace armada
