// What the logger concludes from a run's typed events and reports: incidents, crashes,
// exactness. Pure functions, so every case is a literal list of events.
#include <gtest/gtest.h>

#include "logger/analysis.hpp"

namespace {

using namespace armada;
using namespace armada::svc;

logged_event ev(armada_ServiceEventKind kind, std::string service, std::string peer, double wall, double value = 0,
                std::string text = "", std::uint64_t step = 0) {
  return {kind, std::move(service), std::move(peer), std::move(text), wall, value, step};
}

TEST(RunAnalysis, IncidentsPerServiceAndPeer) {
  const std::vector<logged_event> events = {
      ev(armada_EVENT_LIVELINESS_CHANGED, "follower-2", "plant-2", 1.0),
      ev(armada_EVENT_INPUT_LOST, "follower-2", "plant-2", 1.1),
      ev(armada_EVENT_INPUT_RESUMED, "follower-2", "plant-2", 3.0),
      ev(armada_EVENT_DEADLINE_MISSED, "logger", "plant-2", 1.5, 3),
      ev(armada_EVENT_DEADLINE_MISSED, "logger", "plant-2", 1.6, 2),
      ev(armada_EVENT_CRASH_INJECTED, "orchestrator", "plant-2", 0.9),  // not an incident
      ev(armada_EVENT_INFO, "leader", "", 0.5),                         // no peer
  };
  const auto inc = incidents_of(events);
  ASSERT_EQ(inc.size(), 2u);
  EXPECT_EQ(inc[0].service, "follower-2");
  EXPECT_EQ(inc[0].liveliness_lost, 1u);
  EXPECT_EQ(inc[0].inputs_lost, 1u);
  EXPECT_EQ(inc[0].inputs_resumed, 1u);
  EXPECT_EQ(inc[1].service, "logger");
  EXPECT_EQ(inc[1].deadline_missed, 5u);
}

TEST(RunAnalysis, CrashDetectionsDuringTheOutageAndNotes) {
  // plant-3 dies before step 2000 (t = 2 s, steps of 1 ms) and rejoins at step 3500.
  const std::vector<logged_event> events = {
      ev(armada_EVENT_INPUT_LOST, "follower-3", "plant-3", 0.5, 0, "", 500),  // before the kill: not a detection
      // The schedule tells the logger before the death is announced: a detection by step, after 0 s.
      ev(armada_EVENT_INPUT_LOST, "logger", "plant-3", 9.95, 0, "", 2000),
      ev(armada_EVENT_CRASH_INJECTED, "plant-3", "plant-3", 10.0, 2.0, "", 2000),       // its own, as it dies
      ev(armada_EVENT_CRASH_INJECTED, "orchestrator", "plant-3", 10.05, 2.0, "", 2000),  // the same crash
      ev(armada_EVENT_LIVELINESS_CHANGED, "follower-3", "plant-3", 10.8),
      ev(armada_EVENT_LIVELINESS_CHANGED, "follower-3", "plant-3", 10.9),  // the same detection again
      ev(armada_EVENT_RESTARTED, "orchestrator", "plant-3", 10.06, 1.5, "", 3500),
      ev(armada_EVENT_RESET, "plant-3", "", 11.7, 0, "plant 3 restarted: reset", 3500),
      ev(armada_EVENT_LIVELINESS_CHANGED, "logger", "plant-3", 12.0),  // after its rejoin: not a detection
      ev(armada_EVENT_INPUT_LOST, "follower-2", "plant-3", 12.0, 0, "", 3600),  // a loss after the rejoin: not this crash's
      ev(armada_EVENT_INPUT_RESUMED, "follower-3", "plant-3", 12.1, 0, "back", 3500),
      ev(armada_EVENT_INFO, "plant-3", "", 12.2, 0, "restarted, says the text"),  // text is never matched
  };
  const auto crashes = crashes_of(events, 2.0, 0.001);
  ASSERT_EQ(crashes.size(), 1u);
  const crash_report& c = crashes[0];
  EXPECT_EQ(c.service, "plant-3");
  EXPECT_DOUBLE_EQ(c.at_s, 2.0);
  EXPECT_EQ(c.killed_at_step, 2000);
  ASSERT_TRUE(c.rejoined_at_step);
  EXPECT_EQ(*c.rejoined_at_step, 3500);
  ASSERT_TRUE(c.down_s);
  EXPECT_DOUBLE_EQ(*c.down_s, 1.5);  // simulated seconds, from the steps
  ASSERT_EQ(c.detections.size(), 2u);
  EXPECT_EQ(c.detections[0].by, "logger");
  EXPECT_EQ(c.detections[0].how, "input_lost");
  EXPECT_DOUBLE_EQ(c.detections[0].after_s, 0.0);
  EXPECT_EQ(c.detections[1].by, "follower-3");
  EXPECT_EQ(c.detections[1].how, "liveliness");
  EXPECT_NEAR(c.detections[1].after_s, 0.8, 1e-9);  // from its own event, the moment it died
  ASSERT_EQ(c.notes.size(), 2u);
  EXPECT_NE(c.notes[0].find("reset"), std::string::npos);
  EXPECT_NE(c.notes[1].find("back"), std::string::npos);
}

TEST(RunAnalysis, ACrashWithoutRestart) {
  const std::vector<logged_event> events = {
      ev(armada_EVENT_CRASH_INJECTED, "orchestrator", "follower-2", 5.0, 1.0, "", 1000),
      ev(armada_EVENT_INPUT_LOST, "plant-2", "follower-2", 5.1, 0, "", 1001),
      ev(armada_EVENT_STARTED, "follower-2", "", 1.0),  // its first start, long before
  };
  const auto crashes = crashes_of(events, 2.0, 0.001);
  ASSERT_EQ(crashes.size(), 1u);
  EXPECT_FALSE(crashes[0].rejoined_at_step);
  EXPECT_FALSE(crashes[0].down_s);
  ASSERT_EQ(crashes[0].detections.size(), 1u);
  EXPECT_EQ(crashes[0].detections[0].by, "plant-2");
  EXPECT_TRUE(crashes[0].notes.empty());
}

exactness_facts clean_run() {
  exactness_facts f;
  for (const char* s : {"leader", "plant-1", "follower-1"}) {
    f.expected.push_back(s);
    f.reports.push_back({s});
  }
  f.first_step = 0;
  f.last_step = 100;
  f.steps_recorded = 101;
  return f;
}

TEST(RunAnalysis, ACleanLockstepRunIsExact) {
  const exactness x = exactness_of(clean_run());
  EXPECT_TRUE(x.exact);
  EXPECT_TRUE(x.reasons.empty());
}

TEST(RunAnalysis, EveryReasonMakesItInexact) {
  auto inexact = [](exactness_facts f, const char* why) {
    const exactness x = exactness_of(f);
    EXPECT_FALSE(x.exact) << why;
    EXPECT_EQ(x.reasons.size(), 1u) << why;
    return x;
  };
  exactness_facts f = clean_run();
  f.reports[2].inputs_lost = 3;
  EXPECT_EQ(inexact(f, "lost inputs").inputs_lost, 3u);
  f = clean_run();
  f.steps_held = 7;
  EXPECT_EQ(inexact(f, "held steps").steps_held, 7u);
  f = clean_run();
  f.steps_recorded = 60;
  EXPECT_EQ(inexact(f, "stopped early").steps_missing, 41u);
  f = clean_run();
  f.reports[1].rejected[5] = 2;  // duplicate_step
  EXPECT_EQ(inexact(f, "second writer").duplicate_samples, 2u);
  f = clean_run();
  f.reports.pop_back();
  EXPECT_EQ(inexact(f, "no report").services_unreported, 1u);
  // Malformed samples are refused before use: the run stays exact.
  f = clean_run();
  f.reports[0].rejected[2] = 9;  // wrong_dimension
  f.recording_gaps = 100;        // counted for the record, not a reason
  EXPECT_TRUE(exactness_of(f).exact);
}

}  // namespace
