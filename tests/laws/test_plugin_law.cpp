// Law plugins (include/armada/law_plugin.h, libs/laws): the example plugin is the law its
// comment says, integrates and resets its state and names its parameters; every way a
// plugin can be wrong is refused with a message naming the library and the follower; and
// a scenario's plugin is checked where it is written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "armada/error.hpp"
#include "armada/plants.hpp"
#include "armada/plugin_law.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"
#include "test_support.hpp"

namespace {

using namespace armada;
using Eigen::VectorXd;

follower_setup plugin_follower(rng& r, const std::string& library, const std::string& config = "") {
  follower_setup s;
  s.id = 3;
  s.law = law_kind::plugin;
  s.arm = test::random_arm(r, 3);
  s.plugin.library = library;
  s.plugin.config = config;
  const planar_arm m(link_lengths(s.arm), {0, 9.8});
  s.theta_hat0 = m.theta(s.arm);
  return s;
}

/// The message of what `f` throws (of type E); "" if it throws nothing.
template <class E, class F>
std::string thrown(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

TEST(PluginLaw, TheExampleIsATaskSpacePidThatIntegratesResetsAndNamesItsState) {
  rng r(11);
  const follower_setup s = plugin_follower(r, ARMADA_EXAMPLE_LAW, "kp: 50\nkd: 5\nki: 7\njoint_damping: 0.25\nintegral_limit: 0.5");
  const planar_arm m(link_lengths(s.arm), {0, 9.8});
  const std::unique_ptr<controller_law> law = make_plugin_law(m, s);
  EXPECT_EQ(law->kind(), law_kind::plugin);
  EXPECT_EQ(law->name(), "task-pid");
  EXPECT_EQ(law->parameter_names(), (std::vector<std::string>{"integral_x", "integral_y"}));
  arm_workspace ws(m);
  Eigen::MatrixXd J(2, 3);
  Eigen::Vector2d z = Eigen::Vector2d::Zero();  // the integral, as the plugin's comment defines it
  const double dt = 1e-3;
  for (int k = 0; k < 200; ++k) {
    const VectorXd q = test::random_vector(r, 3, -3, 3), qd = test::random_vector(r, 3, -2, 2);
    neighbour_state nb{0.6, {r.uniform(-3, 3), r.uniform(-3, 3)}, {r.uniform(-1, 1), r.uniform(-1, 1)}};
    leader_sample L;
    L.x = {r.uniform(-3, 3), r.uniform(-3, 3)};
    L.xd = {r.uniform(-1, 1), r.uniform(-1, 1)};
    const double b = 0.9;
    const controller_output& o = law->compute({q, qd, std::span<const neighbour_state>(&nb, 1), L, b});
    ws.set_angles(q);
    Eigen::Vector2d x;
    forward_kinematics(ws, x);
    jacobian(ws, J);
    const Eigen::Vector2d xd = J * qd;
    const Eigen::Vector2d eps = b * (x - L.x) + nb.weight * (x - nb.x);
    const Eigen::Vector2d epsd = b * (xd - L.xd) + nb.weight * (xd - nb.xd);
    const VectorXd tau = -J.transpose() * (50.0 * eps + 5.0 * epsd + 7.0 * z) - 0.25 * qd;
    ASSERT_LT((o.tau - tau).norm(), 1e-9 * (1 + tau.norm())) << "step " << k;
    EXPECT_LT((o.eps - eps).norm(), 1e-12);
    law->advance(sim_duration::from_seconds(dt));
    z = (z + dt * eps).cwiseMax(-0.5).cwiseMin(0.5);
    ASSERT_LT((law->parameters() - z).norm(), 1e-12) << "step " << k;
  }
  EXPECT_GT(law->parameters().norm(), 0.0);
  law->reset();
  EXPECT_EQ(law->parameters().norm(), 0.0);
}

TEST(PluginLaw, EveryWrongPluginIsRefusedNamingTheLibraryAndTheFollower) {
  struct refusal {
    std::string library, expect;
  };
  const std::vector<refusal> cases = {
      {"/nonexistent/liblaw.so", "cannot be loaded"},
      {ARMADA_BAD_LAW_NO_ENTRY, "does not export armada_law_entry"},
      {ARMADA_BAD_LAW_ABI, "is built for law plugin ABI version 99, this armada has version 1"},
      {ARMADA_BAD_LAW_NULL_FN, "its function table has no compute"},
      {ARMADA_BAD_LAW_REFUSE, "refused its config: gain must be positive"},
  };
  for (const refusal& c : cases) {
    rng r(3);
    const follower_setup s = plugin_follower(r, c.library);
    const planar_arm m(link_lengths(s.arm), {0, 9.8});
    const std::string msg = thrown<input_error>([&] { static_cast<void>(make_plugin_law(m, s)); });
    EXPECT_NE(msg.find("follower 3: law plugin " + c.library + ": "), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << msg;
  }
  rng r(3);
  const follower_setup s = plugin_follower(r, ARMADA_EXAMPLE_LAW, "kp: 1\nsurprise: 2");
  const planar_arm m(link_lengths(s.arm), {0, 9.8});
  EXPECT_NE(thrown<input_error>([&] { static_cast<void>(make_plugin_law(m, s)); }).find("unknown key 'surprise'"), std::string::npos);
}

TEST(PluginLaw, APluginErrorOrANonFiniteTorqueEndsTheRunNamingThem) {
  for (const auto& [library, expect] : {std::pair<std::string, std::string>{ARMADA_BAD_LAW_COMPUTE_FAILS, "compute failed: the sensor is on fire"},
                                        {ARMADA_BAD_LAW_NAN, "compute gave a torque that is not finite (tau[2]"}}) {
    scenario sc = load_scenario(std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1.yaml", std::nullopt, plant_engines(),
                                {"followers[1].controller={law: plugin, library: " + library + "}"});
    simulator sim(sc.sim);
    const std::string msg = thrown<std::runtime_error>([&] { sim.run(nullptr); });
    EXPECT_NE(msg.find("follower 2: law plugin " + library + ": " + expect), std::string::npos) << msg;
  }
}

TEST(PluginLaw, AScenariosPluginIsCheckedWhereItIsWritten) {
  const std::string file = ::testing::TempDir() + "/plugin-scenario.yaml";
  std::ifstream in(std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text += "\n";  // (the overrides below put the plugin in)
  std::ofstream(file) << text;
  const std::string msg = thrown<scenario_error>([&] {
    static_cast<void>(load_scenario(file, std::nullopt, plant_engines(), {"followers[0].controller={law: plugin, library: " +
                                                                          std::string(ARMADA_BAD_LAW_ABI) + "}"}));
  });
  EXPECT_EQ(msg.rfind("--set followers[0].controller={law: plugin", 0), 0u) << msg;
  EXPECT_NE(msg.find("followers[0].controller.library: follower 1: law plugin"), std::string::npos) << msg;
  // The builtin registry (no loader; replay's rules-only parse) reads it without loading it.
  const scenario sc = load_scenario(file, std::nullopt, builtin_plant_registry(),
                                    {"followers[0].controller={law: plugin, library: libmissing.so, config: {kp: 3}}"});
  EXPECT_EQ(sc.sim.followers[0].law, law_kind::plugin);
  EXPECT_EQ(sc.sim.followers[0].plugin.config, "kp: 3");
  EXPECT_EQ(std::filesystem::path(sc.sim.followers[0].plugin.library).filename(), "libmissing.so");
  EXPECT_TRUE(std::filesystem::path(sc.sim.followers[0].plugin.library).is_absolute());  // against the scenario's folder
  // ... and a program without a loader refuses to build it, by name.
  const std::string no_loader = thrown<input_error>([&] { simulator s(sc.sim); });
  EXPECT_NE(no_loader.find("follower 1: law plugin"), std::string::npos) << no_loader;
  EXPECT_NE(no_loader.find("needs a program that loads plugins"), std::string::npos) << no_loader;
}

}  // namespace
