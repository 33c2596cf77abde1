// The service catalog: who writes and reads each topic, computed from the scenario.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <set>

#include "armada/services/catalog.hpp"

namespace {

using namespace armada;
using namespace armada::svc;
const std::filesystem::path source = ARMADA_SOURCE_DIR;

bool has(const std::vector<std::string>& v, const std::string& x) { return std::find(v.begin(), v.end(), x) != v.end(); }

TEST(Catalog, PaperExampleWritersAndReaders) {
  const catalog c(load_scenario((source / "deploy/scenarios/paper-example-4.1.yaml").string()));
  const topic_entry& leader = c.topic("LeaderState");
  EXPECT_EQ(leader.writers, std::vector<std::string>{"leader"});
  EXPECT_EQ(leader.readers.size(), 5u);  // the logger and every follower
  // Each plant's end effector goes to the logger and to the followers that hear it.
  for (int j = 1; j <= 4; ++j) {
    const topic_entry& ee = c.topic("EndEffectorState_" + std::to_string(j));
    EXPECT_EQ(ee.writers, std::vector<std::string>{"plant-" + std::to_string(j)});
    EXPECT_TRUE(has(ee.readers, "logger"));
    EXPECT_FALSE(has(ee.readers, "follower-" + std::to_string(j))) << "a follower does not read its own end effector";
    EXPECT_EQ(c.reader_count("TorqueCommand_" + std::to_string(j)), 2u);  // its plant and the logger
  }
  EXPECT_EQ(c.find_topic("LeaderEstimate_1"), nullptr) << "no observer in this scenario";
  EXPECT_EQ(c.find_topic("LoopTiming"), nullptr) << "lockstep: no loop timing";
  EXPECT_EQ(c.find_topic("LinkStats"), nullptr) << "no faults";
  // Every output of a service is a topic it writes, and every topic's writers list it.
  for (const service_entry& s : c.services())
    for (const std::string& t : s.outputs) EXPECT_TRUE(has(c.topic(t).writers, s.name)) << s.name << " " << t;
  for (const topic_entry& t : c.topics())
    for (const std::string& w : t.writers) EXPECT_TRUE(has(c.service(w).outputs, t.name)) << w << " " << t.name;
}

TEST(Catalog, ObserverFollowersWithoutLeaderWeightNeverReadTheLeader) {
  const catalog c(load_scenario((source / "deploy/scenarios/paper-example-4.1-observer.yaml").string()));
  const auto& readers = c.topic("LeaderState").readers;
  EXPECT_TRUE(has(readers, "follower-1"));
  EXPECT_TRUE(has(readers, "follower-2"));
  EXPECT_FALSE(has(readers, "follower-3"));
  EXPECT_FALSE(has(readers, "follower-4"));
  ASSERT_NE(c.find_topic("LeaderEstimate_3"), nullptr);
  EXPECT_TRUE(has(c.service("follower-3").outputs, "LeaderEstimate_3"));
  EXPECT_TRUE(c.reads("follower-4", "LeaderEstimate_3"));  // 4 hears 3
}

TEST(Catalog, LockstepWaitsForPerStepInputsOnly) {
  const catalog c(load_scenario((source / "deploy/scenarios/paper-example-4.1-lossy.yaml").string()));
  ASSERT_NE(c.find_topic("LinkFaultLog"), nullptr);
  for (const input_port& in : c.service("logger").inputs) {
    const bool per_step = in.topic.rfind("JointState_", 0) == 0 || in.topic.rfind("EndEffectorState_", 0) == 0 ||
                          in.topic.rfind("TorqueCommand_", 0) == 0 || in.topic == "LeaderState";
    EXPECT_EQ(in.waits, per_step) << in.topic;
  }
  for (const input_port& in : c.service("plant-2").inputs) {
    if (in.topic == "TorqueCommand_2") {
      EXPECT_TRUE(in.waits && in.peer == "follower-2");
    }
  }
}

TEST(Catalog, SupersetGrantsEverythingAnyRunMayWrite) {
  const catalog all = catalog::superset(4);
  for (const char* scen : {"paper-example-4.1.yaml", "paper-example-4.1-observer.yaml", "paper-example-4.1-lossy.yaml"}) {
    scenario sc = load_scenario((source / "deploy/scenarios" / scen).string());
    sc.mode = time_mode::realtime;
    const catalog c(sc);
    for (const service_entry& s : c.services())
      for (const std::string& t : s.outputs) EXPECT_TRUE(has(all.service(s.name).outputs, t)) << scen << ": " << s.name << " " << t;
  }
}

TEST(Catalog, JsonListsServicesAndTopics) {
  const catalog c(load_scenario((source / "deploy/scenarios/paper-example-4.1.yaml").string()));
  const auto j = nlohmann::json::parse(c.json());
  EXPECT_EQ(j.at("services").size(), c.services().size());
  EXPECT_EQ(j.at("topics").size(), c.topics().size());
  std::set<std::string> names;
  for (const auto& s : j.at("services")) names.insert(s.at("name").get<std::string>());
  EXPECT_TRUE(names.count("orchestrator") && names.count("logger") && names.count("follower-4"));
  EXPECT_NE(c.markdown().find("| JointState_3 | armada::JointState | plant-3 | logger, follower-3 |"), std::string::npos);
}

}  // namespace
