// Scenario files: the shipped presets parse to the paper's values; every malformed file in
// tests/scenarios/bad fails with the error fragment its first line announces.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>

#include "armada/error.hpp"
#include "armada/limits.hpp"
#include "armada/plants.hpp"
#include "armada/scenario.hpp"

#ifndef ARMADA_SOURCE_DIR
#error "ARMADA_SOURCE_DIR must be defined"
#endif

namespace armada {
namespace {

namespace fs = std::filesystem;
const fs::path kSource = ARMADA_SOURCE_DIR;

TEST(Scenario, PaperExampleHasThePrintedValues) {
  const scenario sc = load_scenario((kSource / "deploy/scenarios/paper-example-4.1.yaml").string());
  EXPECT_EQ(sc.name, "paper-example-4.1");
  EXPECT_EQ(sc.sim.step.ns(), 1'000'000);
  EXPECT_EQ(sc.sim.substep.ns(), 1'000'000);  // 1 ms: measured against 0.1 ms in docs/performance.md (issue #28)
  EXPECT_EQ(sc.sim.duration.seconds(), 60.0);
  EXPECT_EQ(sc.sim.gravity, Eigen::Vector2d(0, 9.8));
  EXPECT_EQ(sc.sim.leader.type, leader_config::kind::paper_eq21);
  Eigen::MatrixXd H(4, 4);
  H << 1, 0, 0, 0, 0, 2, 0, -1, 0, -1, 1, 0, -1, 0, -1, 2;
  EXPECT_EQ(network_graph(sc.sim.adjacency, sc.sim.leader_weights).H(), H);
  EXPECT_TRUE(sc.P_given);
  EXPECT_EQ(sc.P, 9.5 * Eigen::MatrixXd::Identity(4, 4));
  ASSERT_EQ(sc.sim.followers.size(), 4u);
  for (int i = 1; i <= 4; ++i) {
    const follower_setup& f = sc.sim.followers[static_cast<std::size_t>(i - 1)];
    EXPECT_EQ(f.id, i);
    const double m[3] = {0.52 + 0.1 * i, 0.61 + 0.06 * i, 0.54 + 0.08 * i};
    const double l[3] = {3.2 + 0.08 * i, 2.3 + 0.04 * i, 3.38 + 0.06 * i};
    const double F[3] = {5.81 + 0.02 * i, 5.81 + 0.021 * i, 5.81 + 0.023 * i};
    for (std::size_t a = 0; a < 3; ++a) {
      EXPECT_NEAR(f.arm.links[a].mass, m[a], 1e-12);
      EXPECT_NEAR(f.arm.links[a].length, l[a], 1e-12);
      EXPECT_NEAR(f.arm.links[a].com, l[a] / 2, 1e-12);
      const double lc = l[a] / 2;
      EXPECT_NEAR(f.arm.links[a].inertia, m[a] * lc * lc / 3, 1e-12);
      EXPECT_NEAR(f.arm.friction[a], F[a], 1e-12);
    }
    EXPECT_EQ(f.controller.term, torque_term::paper);
    EXPECT_EQ(f.controller.kp, 9.5);
    EXPECT_TRUE(f.controller.adapt);
    ASSERT_EQ(f.controller.adaptation_gain.size(), 12);
    EXPECT_TRUE((f.controller.adaptation_gain.array() == 1.0 / 8.5).all());
    EXPECT_EQ(f.controller.subtask.type, subtask_config::kind::paper_eq22);
    for (const Eigen::VectorXd* v : {&f.q0, &f.qd0, &f.theta_hat0}) {
      EXPECT_TRUE((v->array() > -std::numbers::pi).all() && (v->array() < std::numbers::pi).all());
    }
    EXPECT_EQ(f.theta_hat0.size(), 12);
  }
  // Draws are independent per follower and per field.
  EXPECT_NE(sc.sim.followers[0].q0, sc.sim.followers[1].q0);
  EXPECT_NE(sc.sim.followers[0].q0, sc.sim.followers[0].qd0);
}

TEST(Scenario, DrawsAreReproducibleAndFollowTheSeed) {
  const std::string path = (kSource / "deploy/scenarios/paper-example-4.1.yaml").string();
  const scenario a = load_scenario(path), b = load_scenario(path);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(a.sim.followers[i].q0, b.sim.followers[i].q0);
    EXPECT_EQ(a.sim.followers[i].theta_hat0, b.sim.followers[i].theta_hat0);
  }
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.replace(text.find("seed: 3\n"), 7, "seed: 42");
  const scenario c = parse_scenario(text, "seed42.yaml");
  EXPECT_NE(a.sim.followers[0].q0, c.sim.followers[0].q0);
}

TEST(Scenario, KnownParametersPresetStartsFromTrueTheta) {
  const scenario sc = load_scenario((kSource / "deploy/scenarios/paper-example-4.1-known-parameters.yaml").string());
  const scenario paper = load_scenario((kSource / "deploy/scenarios/paper-example-4.1.yaml").string());
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& f = sc.sim.followers[i];
    EXPECT_EQ(f.theta_hat0, planar_arm(link_lengths(f.arm), sc.sim.gravity).theta(f.arm));
    EXPECT_FALSE(f.controller.adapt);
    EXPECT_EQ(f.q0, paper.sim.followers[i].q0);  // same seed, same initial state
  }
}

TEST(Scenario, MinimalScenarioWithDefaultsAndComputedP) {
  const scenario sc = load_scenario((kSource / "tests/scenarios/good-minimal.yaml").string());
  EXPECT_FALSE(sc.P_given);
  EXPECT_GT(network_graph(sc.sim.adjacency, sc.sim.leader_weights).lyapunov_eigenvalues(sc.P).minCoeff(), 0.0);
  EXPECT_EQ(sc.sim.followers[1].controller.term, torque_term::local);  // from follower_defaults
  EXPECT_NEAR(sc.sim.followers[0].arm.links[0].com, 0.75, 1e-15);     // default: half the length
  EXPECT_NEAR(sc.sim.followers[0].arm.links[1].com, 0.7, 1e-15);
  EXPECT_EQ(sc.output.sample_period.ns(), 10'000'000);
}

TEST(Scenario, CrashesParseInTimeOrderWithTheLockstepTimeout) {
  std::ifstream in(kSource / "tests/scenarios/good-minimal.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const scenario plain = parse_scenario(text, "good-minimal.yaml");
  EXPECT_TRUE(plain.crashes.empty());
  EXPECT_DOUBLE_EQ(plain.lockstep_timeout, 10.0);
  const auto pos = text.find("duration: 0.5}");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 14, "duration: 0.5, lockstep_timeout: 1.5}");
  text += "\nfaults:\n  crashes:\n    - {service: follower-2, at: 0.47}\n    - {service: plant-1, at: 0.1, restart_after: 0.25}\n"
          "    - {service: logger, at: 0.36, restart_after: 0.1}\n";
  scenario sc = parse_scenario(text, "crashes.yaml");
  EXPECT_DOUBLE_EQ(sc.lockstep_timeout, 1.5);
  ASSERT_EQ(sc.crashes.size(), 3u);
  const std::int64_t per_s = 1'000'000'000 / sc.sim.step.ns();
  EXPECT_EQ(sc.crashes[0].service, "plant-1");  // sorted by time
  EXPECT_EQ(sc.crashes[0].at.ns(), 100'000'000);
  ASSERT_TRUE(sc.crashes[0].restart_after.has_value());
  EXPECT_EQ(sc.crashes[0].restart_after->ns(), 250'000'000);  // simulated time, not wall time
  EXPECT_EQ(sc.crashes[0].kill_step, per_s / 10);
  EXPECT_EQ(sc.crashes[0].restart_step, per_s / 10 + per_s / 4);
  EXPECT_EQ(sc.crashes[1].service, "logger");
  EXPECT_EQ(sc.crashes[1].restart_step, per_s * 46 / 100);
  EXPECT_EQ(sc.crashes[2].service, "follower-2");
  EXPECT_FALSE(sc.crashes[2].restart_after.has_value());
  EXPECT_FALSE(sc.crashes[2].restart_step.has_value());
  EXPECT_FALSE(sc.sim.faults.any());  // crashes are not link faults
  // The simulator's schedule: the outages that move arms (the logger's does not).
  ASSERT_TRUE(sc.sim.crashes.any());
  EXPECT_FALSE(sc.sim.crashes.leader.has_value());
  ASSERT_TRUE(sc.sim.crashes.plant(0).has_value());
  EXPECT_EQ(sc.sim.crashes.plant(0)->from, per_s / 10);
  EXPECT_EQ(sc.sim.crashes.plant(0)->until, per_s / 10 + per_s / 4);
  EXPECT_FALSE(sc.sim.crashes.follower(0).has_value());
  ASSERT_TRUE(sc.sim.crashes.follower(1).has_value());
  EXPECT_FALSE(sc.sim.crashes.follower(1)->until.has_value());
  EXPECT_TRUE(up_at(sc.sim.crashes.plant(0), per_s / 10 - 1));
  EXPECT_FALSE(up_at(sc.sim.crashes.plant(0), per_s / 10));
  EXPECT_TRUE(joins_at(sc.sim.crashes.plant(0), per_s / 10 + per_s / 4));
  // --duration may not cut a crash off.
  EXPECT_THROW(override_duration(sc, 0.45), input_error);
  EXPECT_NO_THROW(override_duration(sc, 0.5));
}

TEST(Scenario, PiExpressions) {
  std::string text;
  {
    std::ifstream in(kSource / "tests/scenarios/good-minimal.yaml");
    text.assign((std::istreambuf_iterator<char>(in)), {});
  }
  text.replace(text.find("q: [0.3, 0.2]"), 13, "q: [-pi/4, 0.5*pi]");
  const scenario sc = parse_scenario(text, "pi.yaml");
  EXPECT_DOUBLE_EQ(sc.sim.followers[0].q0[0], -std::numbers::pi / 4);
  EXPECT_DOUBLE_EQ(sc.sim.followers[0].q0[1], std::numbers::pi / 2);
}

std::string minimal_text() {
  std::ifstream in(kSource / "tests/scenarios/good-minimal.yaml");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Scenario, FollowerDefaultsMergeUnderTheFollowersOwnKeys) {
  std::string text = minimal_text();
  // Follower 1 overrides one key of the defaults' controller and one of their initial map.
  text.replace(text.find("  - id: 1\n"), 10,
               "  - id: 1\n    controller: {variant: paper}\n    initial: {qd: [0.5, -0.5]}\n");
  const scenario sc = parse_scenario(text, "merge.yaml");
  const follower_setup& one = sc.sim.followers[0];
  const follower_setup& two = sc.sim.followers[1];
  EXPECT_EQ(one.controller.term, torque_term::paper);                   // own key wins
  EXPECT_DOUBLE_EQ(one.controller.adaptation_gain[0], 1.0 / 10);         // the rest from the defaults
  EXPECT_EQ(one.qd0, Eigen::Vector2d(0.5, -0.5));
  EXPECT_EQ(one.q0, Eigen::Vector2d(0.3, 0.2));                          // defaults' initial.q
  EXPECT_EQ(two.controller.term, torque_term::local);                   // untouched by follower 1's keys
  EXPECT_EQ(two.qd0, Eigen::Vector2d(0, 0));
}

TEST(Scenario, AliasesWithinTheBudgetAreAccepted) {
  std::string text = minimal_text();
  text.replace(text.find("      - {mass: 1.0, length: 1.5, inertia: uniform_rod}\n      - {mass: 0.8, length: 1.5, com: 0.7, inertia: 0.1}\n"),
               std::string("      - {mass: 1.0, length: 1.5, inertia: uniform_rod}\n      - {mass: 0.8, length: 1.5, com: 0.7, inertia: 0.1}\n").size(),
               "      - &rod {mass: 1.0, length: 1.5, inertia: uniform_rod}\n      - *rod\n");
  const scenario sc = parse_scenario(text, "alias.yaml");
  EXPECT_EQ(sc.sim.followers[0].arm.links[1].mass, 1.0);
  EXPECT_EQ(sc.sim.followers[0].arm.links[1].com, 0.75);
}

/// A chain of `n` followers (1 hears the leader, i hears i - 1) of `links`-link arms.
std::string chain(int n, int links) {
  std::ostringstream os;
  os << "name: chain\ntime: {step: 0.001, duration: 0.01}\nleader: {type: constant, position: [1.0, 2.5]}\ngraph:\n  adjacency: [";
  for (int i = 0; i < n; ++i) {
    os << (i ? ",\n    [" : "[");
    for (int j = 0; j < n; ++j) os << (j ? ", " : "") << (j == i - 1 ? 1 : 0);
    os << "]";
  }
  os << "]\n  leader_weights: [1";
  for (int i = 1; i < n; ++i) os << ", 0";
  os << "]\nfollower_defaults:\n  friction: [1";
  for (int k = 1; k < links; ++k) os << ", 1";
  os << "]\n  controller: {variant: local}\n  initial: {q: {uniform: [-1, 1]}, qd: {uniform: [-1, 1]}, theta_hat: true_parameters}\n"
     << "  links: [{mass: 1, length: 0.3, inertia: uniform_rod}";
  for (int k = 1; k < links; ++k) os << ", {mass: 1, length: 0.3, inertia: uniform_rod}";
  os << "]\nfollowers:\n";
  for (int i = 1; i <= n; ++i) os << "  - {id: " << i << "}\n";
  return os.str();
}

TEST(Scenario, TheLimitsThemselvesAreAccepted) {
  const scenario big = parse_scenario(chain(limits::max_followers, 2), "chain.yaml");
  EXPECT_EQ(big.sim.followers.size(), static_cast<std::size_t>(limits::max_followers));
  EXPECT_EQ(big.sim.followers.back().q0.size(), 2);
  const scenario arm = parse_scenario(chain(2, limits::max_joints), "arm.yaml");
  EXPECT_EQ(arm.sim.followers[1].arm.links.size(), static_cast<std::size_t>(limits::max_joints));
  EXPECT_THROW(parse_scenario(chain(limits::max_followers + 1, 2), "chain.yaml"), scenario_error);
  EXPECT_THROW(parse_scenario(chain(2, limits::max_joints + 1), "arm.yaml"), scenario_error);
}

TEST(Scenario, DurationsAreWholeNanoseconds) {
  std::string text = minimal_text();
  text.replace(text.find("substep: 0.0005"), 15, "substep: 0.0000005");  // 500 ns
  EXPECT_EQ(parse_scenario(text, "ns.yaml").sim.substep.ns(), 500);
  text.replace(text.find("substep: 0.0000005"), 18, "substep: 0.0000000005");  // 0.5 ns
  EXPECT_THROW(parse_scenario(text, "ns.yaml"), scenario_error);
}

TEST(Scenario, OverrideDurationNamesTheOption) {
  scenario sc = parse_scenario(minimal_text(), "d.yaml");
  override_duration(sc, 0.2);
  EXPECT_EQ(sc.sim.duration.ns(), 200'000'000);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), -1.0, 1e300, 0.0015 + 1e-10}) {
    try {
      override_duration(sc, bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const input_error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--duration", 0), 0u) << e.what();
    }
  }
}

// The parser knows no engine itself: it is given the engines' rules. Without MuJoCo's
// (the default, libs/core's builtin only) a MuJoCo scenario is refused by name, at the key.
TEST(Scenario, AnEngineTheProgramLacksIsRefusedByName) {
  const std::string path = (kSource / "deploy/scenarios/paper-example-4.1-mujoco.yaml").string();
  try {
    load_scenario(path);
    FAIL() << "a MuJoCo scenario was accepted without the MuJoCo engine";
  } catch (const scenario_error& e) {
    EXPECT_NE(std::string(e.what()).find("plant.engine: must be one of: builtin (got 'mujoco')"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(path + ":", 0), 0u) << e.what();
  }
  const scenario sc = load_scenario(path, std::nullopt, plant_engines());
  EXPECT_EQ(sc.sim.followers.front().plant.engine, plant_engine_kind::mujoco);
  // A registry's rules are data: an engine with Euler only refuses RK4... and says who has it.
  plant_registry r = builtin_plant_registry();
  r.add({plant_engine_kind::mujoco, "stub", {plant_integrator::rk4, plant_integrator::euler}, false, {}, {}});
  std::string text = minimal_text();
  const std::string key = "follower_defaults:\n";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), key + "  plant: {integrator: Euler}\n");
  try {
    parse_scenario(text, "euler.yaml", std::nullopt, r);
    FAIL() << "the builtin engine took Euler";
  } catch (const scenario_error& e) {
    EXPECT_NE(std::string(e.what()).find("the builtin engine integrates with RK4 only (Euler and implicit need engine: stub)"),
              std::string::npos)
        << e.what();
  }
}

TEST(Scenario, MissingFileIsNamed) {
  try {
    load_scenario("/nonexistent/dir/x.yaml");
    FAIL();
  } catch (const scenario_error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/dir/x.yaml: cannot open scenario file");
  }
}

std::vector<fs::path> bad_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kSource / "tests/scenarios/bad"))
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

class BadScenario : public ::testing::TestWithParam<fs::path> {};

TEST_P(BadScenario, FailsWithTheAnnouncedError) {
  const fs::path& p = GetParam();
  std::ifstream in(p);
  std::string first;
  std::getline(in, first);
  // "# expect: LINE:COL: fragment": the error is FILE:LINE:COL: at exactly the offending
  // node (a parser that names the enclosing mapping instead fails), then the fragment.
  std::smatch want;
  ASSERT_TRUE(std::regex_match(first, want, std::regex("^# expect: ([0-9]+):([0-9]+): (.+)$")))
      << p << " must start with '# expect: LINE:COL: message'";
  const std::string at = p.string() + ":" + want[1].str() + ":" + want[2].str() + ": ", expected = want[3].str();
  EXPECT_GE(std::stoi(want[1]), 2) << "line 1 is the '# expect:' comment, never the offending node";
  try {
    load_scenario(p.string(), std::nullopt, plant_engines());  // every engine's rules and checks
    FAIL() << p << " was accepted";
  } catch (const scenario_error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(at, 0), 0u) << "message: " << msg << "\nexpected it to start: " << at;
    EXPECT_NE(msg.find(expected, std::min(msg.size(), at.size())), std::string::npos)
        << "message: " << msg << "\nexpected fragment: " << expected;
  }
}

INSTANTIATE_TEST_SUITE_P(Files, BadScenario, ::testing::ValuesIn(bad_files()),
                         [](const ::testing::TestParamInfo<fs::path>& param_info) {
                           std::string n = param_info.param.stem().string();
                           for (char& c : n) if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

// Pinned on purpose: adding a malformed file raises the count, removing one lowers it; a
// file that no test would read (another extension, a subfolder, an unreferenced model)
// fails below.
constexpr std::size_t kMalformedScenarios = 140;  // *.yaml, each a Files/BadScenario test
constexpr std::size_t kMalformedModels = 11;      // *.xml, each the model of some *.yaml

TEST(Scenario, EveryMalformedFileIsExercised) {
  const fs::path dir = kSource / "tests/scenarios/bad";
  // The BadScenario instances gtest registered (whatever --gtest_filter selects).
  std::set<std::string> registered;
  const ::testing::UnitTest& unit = *::testing::UnitTest::GetInstance();
  for (int i = 0; i < unit.total_test_suite_count(); ++i) {
    const ::testing::TestSuite& suite = *unit.GetTestSuite(i);
    if (std::string(suite.name()) != "Files/BadScenario") continue;
    for (int j = 0; j < suite.total_test_count(); ++j) registered.insert(suite.GetTestInfo(j)->name());
  }
  std::set<std::string> models;  // model files the scenarios name
  const std::regex model_key(R"(\bmodel:\s*"?([^\s,}"]+\.xml))");
  for (const fs::path& p : bad_files()) {
    std::ifstream in(p);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::sregex_iterator m(text.begin(), text.end(), model_key), end; m != end; ++m) models.insert((*m)[1]);
  }
  std::size_t scenarios = 0, xml = 0, entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++entries;
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && e.path().extension() == ".yaml") {
      ++scenarios;
      std::ifstream in(e.path());
      std::string first;
      std::getline(in, first);
      EXPECT_TRUE(first.rfind("# expect: ", 0) == 0 && first.size() > 10) << name << ": no '# expect: ' line first";
      std::string test = e.path().stem().string();
      for (char& c : test) if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      EXPECT_EQ(registered.count("FailsWithTheAnnouncedError/" + test), 1u) << name << " is not a BadScenario test";
    } else if (e.is_regular_file() && e.path().extension() == ".xml") {
      ++xml;
      EXPECT_EQ(models.count(name), 1u) << name << ": no scenario in " << dir << " uses this model";
    } else {
      ADD_FAILURE() << name << ": neither a scenario (.yaml) nor a model (.xml): no test reads it";
    }
  }
  EXPECT_EQ(registered.size(), scenarios) << "BadScenario tests vs *.yaml files";
  EXPECT_EQ(scenarios + xml, entries);
  EXPECT_EQ(scenarios, kMalformedScenarios);
  EXPECT_EQ(xml, kMalformedModels);
}

}  // namespace
}  // namespace armada
