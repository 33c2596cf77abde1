// The service catalog: who writes and reads each topic, computed from the scenario.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <set>

#include "armada/plants.hpp"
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

// The catalog is built from the service kinds' declared ports (ports.hpp): each service's
// catalog entry is exactly what its kind declares for the run, port by port, so that the
// runtime (which makes readers and writers only from the declarations and refuses any the
// catalog does not list) and the catalog cannot drift apart. Checked here without DDS for
// every preset, both modes, and the superset the security grants come from.
struct run_case {
  std::string file;
  time_mode mode;
};

/// The topics service `s` (of kind k, robot i) may touch by its declarations in `c`'s run:
/// every declared port, expanded over the robots it covers, whose topic the run has.
std::set<std::pair<std::string, bool>> declared(const catalog& c, const service_id& id, int followers) {
  std::set<std::pair<std::string, bool>> out;
  for (const port_decl& p : ports_of(id.kind)) {
    std::vector<int> robots_of;
    if (!p.topic->per_robot) robots_of = {0};
    else if (p.of == robots::own) robots_of = {id.index};
    else
      for (int j = 1; j <= followers; ++j)
        if (p.of == robots::every || j != id.index) robots_of.push_back(j);
    for (int j : robots_of)
      if (c.find_topic(p.topic->name(j))) out.insert({p.topic->name(j), p.output});
  }
  return out;
}

TEST(Ports, EveryServicesCatalogEntryIsWhatItsKindDeclares) {
  std::vector<run_case> cases;
  for (const auto& e : std::filesystem::directory_iterator(source / "deploy/scenarios"))
    if (e.path().extension() == ".yaml")
      for (time_mode m : {time_mode::lockstep, time_mode::realtime}) cases.push_back({e.path().string(), m});
  ASSERT_GE(cases.size(), 16u);
  for (const run_case& rc : cases) {
    scenario sc = load_scenario(rc.file, std::nullopt, plant_engines());
    sc.mode = rc.mode;
    const catalog c(sc);
    const int N = static_cast<int>(sc.sim.followers.size());
    for (const service_id& id : services_of_run(N)) {
      const service_entry& e = c.service(to_string(id));
      std::set<std::pair<std::string, bool>> listed;
      for (const input_port& in : e.inputs) listed.insert({in.topic, false});
      for (const std::string& t : e.outputs) listed.insert({t, true});
      // Listed implies declared (a conditional port may be absent: a neighbour not heard).
      const auto decl = declared(c, id, N);
      for (const auto& l : listed)
        EXPECT_TRUE(decl.count(l)) << rc.file << ": " << e.name << (l.second ? " writes " : " reads ") << l.first << " undeclared";
      // Every unconditional port of its own robot (or of the run) is listed.
      for (const port_decl& p : ports_of(id.kind)) {
        if (p.cond != when::always || (p.topic->per_robot && p.of != robots::own)) continue;
        const std::string t = p.topic->name(id.index);
        EXPECT_TRUE(listed.count({t, p.output})) << rc.file << ": " << e.name << " port " << p.port << " (" << t << ") not listed";
        if (p.output) continue;
        for (const input_port& in : e.inputs)  // a lockstep step waits for exactly the inputs declared so
          if (in.topic == t) {
            EXPECT_EQ(in.waits, p.waits) << e.name << " " << t;
          }
      }
    }
    // Every topic of the run has a writer and a reader; its kind and type are its declaration's.
    for (const topic_entry& t : c.topics()) {
      EXPECT_FALSE(t.writers.empty()) << t.name;
      EXPECT_FALSE(t.readers.empty()) << rc.file << ": nobody reads " << t.name;
      const named_topic n = parse_topic_name(t.name);
      ASSERT_NE(n.topic, nullptr) << t.name;
      EXPECT_EQ(t.type, "armada::" + std::string(n.topic->type));
      EXPECT_EQ(t.kind, n.topic->kind());
      EXPECT_EQ(t.qos, n.topic->qos);
    }
  }
}

// What the declarations found: the topology reads the logger's progress in lockstep (the
// host paces every service but the logger by it) and the events in realtime (the leader's
// announced start, which its crash schedule runs on); neither was listed before.
TEST(Ports, TheTopologysReadersAreListed) {
  scenario sc = load_scenario((source / "deploy/scenarios/paper-example-4.1.yaml").string());
  EXPECT_TRUE(catalog(sc).reads("topology", "RunProgress"));
  EXPECT_FALSE(catalog(sc).reads("topology", "ServiceEvent"));
  sc.mode = time_mode::realtime;
  const catalog rt(sc);
  EXPECT_TRUE(rt.reads("topology", "ServiceEvent"));
  EXPECT_FALSE(rt.reads("topology", "RunProgress"));
  EXPECT_FALSE(rt.reads("plant-1", "RunProgress")) << "realtime: nobody paces by progress";
  EXPECT_TRUE(rt.reads("orchestrator", "RunProgress"));
  EXPECT_NE(rt.find_topic("LoopTiming"), nullptr);
}

TEST(Ports, TopicNamesParseBackAndOthersDoNot) {
  for (const topic_info* t : all_topics) {
    const int robot = t->per_robot ? 7 : 0;
    const named_topic n = parse_topic_name(t->name(robot));
    EXPECT_EQ(n.topic, t) << t->name(robot);
    EXPECT_EQ(n.robot, robot);
  }
  for (const char* bad : {"JointState", "JointState_", "JointState_0", "JointState_x", "JointState_3x", "LeaderState_1", "Joint", ""})
    EXPECT_EQ(parse_topic_name(bad).topic, nullptr) << bad;
  EXPECT_EQ(catalog::lag("TorqueCommand_2", "plant-2"), 1);
  EXPECT_EQ(catalog::lag("TorqueCommand_2", "logger"), 0);
  EXPECT_EQ(catalog::written_ahead("LeaderEstimate_3"), 1);
  EXPECT_EQ(catalog::written_ahead("LeaderState"), 0);
}

}  // namespace
