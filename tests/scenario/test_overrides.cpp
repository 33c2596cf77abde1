// --set PATH=VALUE (load_scenario's overrides): put into the document before it is read,
// validated like the file, refusals naming the override; the scenario's text is then the
// document with them, which reads back to the same scenario.
#include <gtest/gtest.h>

#include <filesystem>

#include "armada/error.hpp"
#include "armada/plants.hpp"
#include "armada/scenario.hpp"

namespace armada {
namespace {

const std::string kPaper = std::string(ARMADA_SOURCE_DIR) + "/deploy/scenarios/paper-example-4.1.yaml";

std::string refusal(const std::vector<std::string>& sets) {
  try {
    static_cast<void>(load_scenario(kPaper, std::nullopt, plant_engines(), sets));
  } catch (const scenario_error& e) {
    return e.what();
  }
  return "";
}

TEST(Overrides, AKeyAListEntryAndAMapAreSetAsTheFileWouldSetThem) {
  const scenario base = load_scenario(kPaper, std::nullopt, plant_engines());
  const scenario sc = load_scenario(kPaper, std::nullopt, plant_engines(),
                                    {"time.duration=2.5", "followers[2].controller.law=composite", "followers[3].controller={law: pd, pd: {kp: 30}}",
                                     "follower_defaults.controller.gamma=4"});
  EXPECT_EQ(sc.sim.duration.seconds(), 2.5);
  EXPECT_EQ(sc.sim.followers[0].law, law_kind::paper);
  EXPECT_EQ(sc.sim.followers[2].law, law_kind::composite);
  EXPECT_EQ(sc.sim.followers[3].law, law_kind::pd);
  EXPECT_EQ(sc.sim.followers[3].pd.kp, 30);
  EXPECT_NE(sc.sim.followers[0].controller.adaptation_gain, base.sim.followers[0].controller.adaptation_gain);
  EXPECT_EQ(sc.overrides.size(), 4u);
  // What the run was, readable again: the text with the overrides gives the same scenario.
  EXPECT_NE(sc.text.find("--set time.duration=2.5"), std::string::npos);
  const scenario again = parse_scenario(sc.text, kPaper, std::nullopt, plant_engines());
  EXPECT_EQ(again.sim.duration, sc.sim.duration);
  EXPECT_EQ(again.sim.followers[3].law, law_kind::pd);
  EXPECT_EQ(again.sim.followers[2].theta_hat0, sc.sim.followers[2].theta_hat0);
  EXPECT_EQ(again.sim.followers[0].controller.adaptation_gain, sc.sim.followers[0].controller.adaptation_gain);
  // Without overrides the text is the file's, verbatim.
  EXPECT_EQ(base.text.rfind("# Example 4.1 of the paper", 0), 0u);
}

TEST(Overrides, EveryBadOverrideIsRefusedNamingIt) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"time.duration", "--set time.duration: expected PATH=VALUE"},
      {"=3", "--set =3: expected PATH=VALUE"},
      {"time..duration=1", "--set time..duration=1: an empty key"},
      {"time.=1", "--set time.=1: the path ends with '.'"},
      {"[0]=1", "--set [0]=1: '[' without a key before it"},
      {"followers[x]=1", "--set followers[x]=1: '[x]' is not a list index"},
      {"followers[4].controller.law=pd", "--set followers[4].controller.law=pd: followers has 4 entries (indices from 0)"},
      {"time[0]=1", "--set time[0]=1: time is not a list"},
      {"time.duration.x=1", "--set time.duration.x=1: time.duration is not a mapping"},
      {"time.duration=[1, 2", "--set time.duration=[1, 2: the value is not YAML"},
      // Validated like the file, the message at the override:
      {"time.duration=-1", "--set time.duration=-1: time.duration: must be > 0 (got '-1')"},
      {"follower_defaults.controller.law=bogus", "--set follower_defaults.controller.law=bogus: followers[0].controller.law: must be one of"},
      {"time.surprise=1", "--set time.surprise=1: time.surprise: unknown key"},
      {"followers[1].controller.law=plugin", "--set followers[1].controller.law=plugin: followers[1].controller: missing required key 'library'"},
  };
  for (const auto& [set, expect] : cases) {
    const std::string msg = refusal({set});
    EXPECT_EQ(msg.rfind(expect, 0), 0u) << "--set " << set << "\n  got: " << msg << "\n  want: " << expect;
  }
  // A refusal of the file's own value still names the file: the defaults' paper keys with
  // law pd put into the defaults; a follower given its own law keeps them for the others.
  EXPECT_NE(refusal({"follower_defaults.controller.law=pd"}).find("paper-example-4.1.yaml:29:14: followers[0].controller.variant: is a key of law: paper"),
            std::string::npos);
  EXPECT_EQ(refusal({"followers[0].controller.law=pd"}), "");
}

}  // namespace
}  // namespace armada
