// The service runtime without processes: the inputs a lockstep step gives up on and gets
// back, and a whole run in one component host equal to the in-process simulator. Each test
// has its own DDS domain and partition.
#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "armada/recorder.hpp"
#include "armada/services/host.hpp"
#include "armada/services/wire.hpp"
#include "runtime/step_input.hpp"

namespace {

using namespace armada;
using namespace armada::svc;
using namespace std::chrono_literals;
const std::filesystem::path source = ARMADA_SOURCE_DIR;

/// Options of a run on a domain (200..229) and partition of this test alone.
service_options isolated(const std::string& scenario) {
  const auto* t = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string name = std::string(t->test_suite_name()) + "." + t->name();
  service_options o;
  o.scenario_path = (source / scenario).string();
  o.domain = 200 + static_cast<int>(std::hash<std::string>{}(name) % 30);
  o.partition = "armada-test-" + name + "-" + std::to_string(getpid());
  o.run_id = 42;
  return o;
}

struct inputs_fixture : ::testing::Test {
  inputs_fixture() : env(isolated("tests/scenarios/good-minimal.yaml")), ctx(env, "follower-2", spdlog::default_logger(), io.get_executor(), {}) {}
  boost::asio::io_context io;
  run_env env;
  run_context ctx;
  input_set set{ctx};
};

TEST_F(inputs_fixture, AStreamThatNeverSentIsWaitedForWhateverTheWait) {
  set.set_policy({1s, true, true});
  step_input<int> in(set, "the end effector of plant 1", "plant-1");
  EXPECT_FALSE(in.settled(0));
  EXPECT_FALSE(set.give_up(0, 1h)) << "a late service is not a dead one";
  EXPECT_FALSE(in.lost(0));
}

TEST_F(inputs_fixture, GivenUpAfterTheTimeoutAndBackWithANewerSample) {
  set.set_policy({1s, true, true});
  step_input<int> in(set, "the end effector of plant 1", "plant-1");
  in.queue().push(0, 10);
  set.seen(0);
  ASSERT_TRUE(in.settled(0));
  EXPECT_EQ(*in.get(0), 10);
  set.seen(1);
  EXPECT_FALSE(in.settled(1));
  EXPECT_FALSE(set.give_up(1, 999ms)) << "not yet";
  EXPECT_TRUE(set.give_up(1, 1s));
  EXPECT_TRUE(in.lost(1) && in.settled(1) && !in.get(1));
  EXPECT_EQ(set.lost_count(), 1u);
  set.seen(2);
  EXPECT_TRUE(in.lost(2)) << "sticky: lost until it sends again";
  in.queue().push(5, 50);  // its step 5 while the service is at step 7: too old to be back
  set.seen(7);
  EXPECT_TRUE(in.lost(7));
  in.queue().push(6, 60);
  set.seen(7);
  EXPECT_FALSE(in.lost(7)) << "a sample of step k - 1 or later: back";
  EXPECT_EQ(set.resumed_count(), 1u);
}

TEST_F(inputs_fixture, RealtimePolicyGivesUpForOneStepOnly) {
  set.set_policy({200ms, false, false});
  step_input<int> in(set, "the joint state of plant 2", "plant-2");
  in.queue().push(0, 1);
  set.seen(1);
  EXPECT_EQ(*in.get(1), 1) << "realtime: the newest sample up to the step";
  EXPECT_TRUE(in.settled(1));
  EXPECT_TRUE(set.give_up(1, 250ms)) << "late for step 1 (it has no sample of step 1)";
  EXPECT_TRUE(in.lost(1));
  set.seen(2);
  EXPECT_FALSE(in.lost(2)) << "the next step waits again";
  EXPECT_EQ(set.lost_count(), 0u) << "late, not lost";
}

TEST_F(inputs_fixture, ALaggedInputIsTheSampleOfTheStepBefore) {
  set.set_policy({1s, true, true});
  step_input<int> in(set, "the torque of follower 2", "follower-2", {}, {}, 1);
  in.queue().push(3, 30);
  EXPECT_FALSE(in.missing(0)) << "step 0 needs no torque";
  EXPECT_TRUE(in.has(4));
  EXPECT_FALSE(in.has(3));
  EXPECT_EQ(*in.get(4), 30);
  EXPECT_TRUE(in.fresh(4));
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A service makes readers and writers only as the catalog lists them: another is refused,
// naming the service and the topic; the listed ones it has not made are reported (what the
// drivers check once a service is prepared).
TEST(Ports, AServiceMakesOnlyThePortsTheCatalogLists) {
  boost::asio::io_context io;
  run_env env(isolated("tests/scenarios/good-minimal.yaml"));
  run_context ctx(env, "plant-2", spdlog::default_logger(), io.get_executor(), {});
  try {
    out_port<armada_TorqueCommand> w(ctx, topics::torque, 2);
    FAIL() << "plant-2 made a writer of TorqueCommand_2";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("plant-2 makes a writer of TorqueCommand_2, which the catalog does not list"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(inbox<armada_JointState>(ctx, topics::joint_state, 1, "joint"), std::logic_error) << "plant-2 reads no joint state";
  auto unmade = ctx.unmade_ports();
  EXPECT_NE(std::find(unmade.begin(), unmade.end(), "reads TorqueCommand_2"), unmade.end());
  EXPECT_NE(std::find(unmade.begin(), unmade.end(), "writes JointState_2"), unmade.end());
  EXPECT_EQ(std::find(unmade.begin(), unmade.end(), "writes ServiceEvent"), unmade.end()) << "the context makes its events writer";
  out_port<armada_JointState> joint(ctx, topics::joint_state, 2);
  out_port<armada_EndEffectorState> ee(ctx, topics::end_effector, 2);
  inbox<armada_TorqueCommand> torque(ctx, topics::torque, 2, "torque");
  inbox<armada_ServiceEvent> progress(ctx, topics::progress, 0, "progress", 8, false);
  EXPECT_EQ(joint.topic(), "JointState_2");
  EXPECT_EQ(torque.topic(), "TorqueCommand_2");
  EXPECT_TRUE(ctx.unmade_ports().empty()) << ctx.unmade_ports().front();
}

// The protocol version travels in every reader's USER_DATA tag (docs/protocol.md).
TEST(Protocol, ReaderTagsCarryTheProtocolVersion) {
  EXPECT_EQ(reader_tag_of("plant-2", 1, 42), "armada:plant-2#1;protocol=" + std::to_string(protocol_version()) + ";run=42");
  const auto t = parse_reader_tag(reader_tag_of("follower-3", 0, 18446744073709551615u));
  ASSERT_TRUE(t);
  EXPECT_EQ(t->service, "follower-3");
  EXPECT_EQ(t->incarnation, 0);
  EXPECT_EQ(t->protocol, protocol_version());
  EXPECT_EQ(t->run, 18446744073709551615u);
  EXPECT_EQ(parse_reader_tag("armada:plant-2#0;x=1;protocol=1")->protocol, 1) << "unknown fields are skipped";
  EXPECT_FALSE(parse_reader_tag("armada:plant-2#0;protocol=1")->run) << "no run field: not checked";
  const auto old = parse_reader_tag("armada:plant-2#0");
  ASSERT_TRUE(old) << "a tag without the field is armada's, of no version";
  EXPECT_FALSE(old->protocol);
  EXPECT_EQ(parse_reader_tag("armada:plant-2#0;protocol=7")->protocol, 7);
  EXPECT_FALSE(parse_reader_tag("armada:plant-2#0;protocol=x")->protocol);
  for (const char* bad : {"", "ros2:plant-2#0", "armada:#0", "armada:plant-2", "armada:plant-2#x", "armada:plant-2#0x;protocol=1"})
    EXPECT_FALSE(parse_reader_tag(bad)) << bad;
}

// A writer does not count a reader of another protocol version as matched, and says so
// once, naming the service; a reader of this version is counted.
TEST(Protocol, AReaderOfAnotherProtocolVersionIsRefusedWithAnEvent) {
  boost::asio::io_context io;
  run_env env(isolated("tests/scenarios/good-minimal.yaml"));
  run_context plant(env, "plant-2", spdlog::default_logger(), io.get_executor(), {});
  run_context logger(env, "logger", spdlog::default_logger(), io.get_executor(), {});
  run_context follower(env, "follower-2", spdlog::default_logger(), io.get_executor(), {});
  inbox<armada_ServiceEvent> events(logger, topics::events, 0, "events", 64, false);
  inbox<armada_JointState> recorded(logger, topics::joint_state, 2, "joint");
  const dds::qos q = env.qos(qos_profile::state);
  dds::reader<armada_JointState> other(follower.sub(), follower.topic(topics::joint_state, 2),
                                       dds::qos(q).user_data("armada:follower-2#0;protocol=2"));
  out_port<armada_JointState> joint(plant, topics::joint_state, 2);
  const auto until = std::chrono::steady_clock::now() + 20s;  // discovery on loopback: well within
  while (joint.writer().matched_readers_user_data().size() < 2 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(joint.writer().matched_readers_user_data().size(), 2u);
  EXPECT_FALSE(plant.readers_matched(joint.writer(), joint.topic(), 0));
  EXPECT_FALSE(plant.readers_matched(joint.writer(), joint.topic(), 0));  // (told once)
  std::vector<std::string> errors;
  while (errors.empty() && std::chrono::steady_clock::now() < until) {
    events.drain([&](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.kind == armada_EVENT_ERROR) errors.emplace_back(std::string(e.service) + ": " + e.text + " [" + e.peer + "]");
      return std::nullopt;
    });
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("plant-2: follower-2 speaks armada protocol 2, this run speaks 1: refused"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("[follower-2]"), std::string::npos) << errors[0];
  // A reader of another run (its tag's run id) is refused the same way.
  dds::reader<armada_JointState> stray(follower.sub(), follower.topic(topics::joint_state, 2),
                                       dds::qos(q).user_data("armada:follower-2#0;protocol=1;run=43"));
  while (joint.writer().matched_readers_user_data().size() < 3 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
  EXPECT_FALSE(plant.readers_matched(joint.writer(), joint.topic(), 0));
  errors.clear();
  while (errors.empty() && std::chrono::steady_clock::now() < until) {
    events.drain([&](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.kind == armada_EVENT_ERROR) errors.emplace_back(e.text);
      return std::nullopt;
    });
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("follower-2's reader of JointState_2 is of run 43, this run is 42: refused"), std::string::npos) << errors[0];
  dds::reader<armada_JointState> good(follower.sub(), follower.topic(topics::joint_state, 2), follower.tagged(q));
  while (joint.writer().matched_readers_user_data().size() < 4 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
  EXPECT_TRUE(plant.readers_matched(joint.writer(), joint.topic(), 0));
}

TEST(Host, AllServicesInOneProcessEqualTheSimulator) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("armada-host-test-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  service_options o = isolated("tests/scenarios/good-minimal.yaml");
  o.out_dir = (dir / "run").string();
  o.record = false;
  {
    component_host host(o, {{"all"}, (dir / "run" / "logs").string(), false});
    EXPECT_EQ(host.run(), 0);
    EXPECT_TRUE(host.finished("leader") && host.finished("follower-2"));
  }
  const scenario sc = load_scenario(o.scenario_path);
  {
    run_recorder rec(sc, (dir / "sim.csv").string());
    simulator sim(sc.sim);
    sim.run(&rec);
    rec.finish();
  }
  EXPECT_EQ(read(dir / "run" / "trajectory.csv"), read(dir / "sim.csv"));
  std::ifstream summary(dir / "run" / "summary.json");
  const std::string text((std::istreambuf_iterator<char>(summary)), {});
  EXPECT_NE(text.find("\"exact\": true"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// The exit status table (armada/exit_status.hpp) as component_host::run() returns it: a run
// stopped before its end says so, 128 + N after signal N, and 4 (incomplete) without one.
// The stop is requested before run(): it is the first thing run() does, whatever the speed
// (a stop before the logger began used to crash it).
TEST(Host, AStoppedRunReturnsTheSignalOrIncomplete) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("armada-host-stop-" + std::to_string(getpid()));
  for (const int sig : {SIGTERM, SIGINT, 0}) {
    std::filesystem::remove_all(dir);
    service_options o = isolated("tests/scenarios/good-minimal.yaml");
    o.out_dir = (dir / "run").string();
    o.record = false;
    component_host host(o, {{"all"}, (dir / "run" / "logs").string(), false});
    host.request_stop(sig);
    EXPECT_EQ(host.run(), sig != 0 ? signalled(sig) : code(exit_status::incomplete)) << "signal " << sig;
    EXPECT_FALSE(host.finished("logger"));
    // Stopped before it began (the stop is the first handler run() runs), the logger has
    // nothing to write and claims nothing.
    EXPECT_FALSE(std::filesystem::exists(dir / "run" / "summary.json"));
  }
  std::filesystem::remove_all(dir);
  EXPECT_EQ(signalled(SIGINT), 130);
  EXPECT_EQ(signalled(SIGTERM), 143);
}

TEST(Host, RefusesUnknownAndRepeatedServices) {
  const service_options o = isolated("tests/scenarios/good-minimal.yaml");
  EXPECT_THROW(component_host(o, {{"plant-3"}, "", false}), input_error);
  EXPECT_THROW(component_host(o, {{"leader", "leader"}, "", false}), input_error);
}

}  // namespace
