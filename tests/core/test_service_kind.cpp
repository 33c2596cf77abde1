// The service-kind table (armada/service_kind.hpp): names written and parsed in one place.
#include <gtest/gtest.h>

#include <set>

#include "armada/service_kind.hpp"

namespace armada {
namespace {

TEST(ServiceKind, EveryNameOfARunParsesBackToItsService) {
  for (const int n : {1, 4, 64}) {
    const std::vector<service_id> all = services_of_run(n);
    ASSERT_EQ(all.size(), static_cast<std::size_t>(3 + 2 * n));
    std::set<std::string> names;
    for (const service_id& s : all) {
      const std::string name = to_string(s);
      EXPECT_TRUE(names.insert(name).second) << name << " twice";
      const auto back = parse_service_id(name);
      ASSERT_TRUE(back.has_value()) << name;
      EXPECT_EQ(*back, s) << name;
    }
    EXPECT_EQ(service_names(n).size(), all.size());
  }
}

TEST(ServiceKind, StartOrderIsTopologyLoggerRobotsLeader) {
  const std::vector<std::string> want = {"topology", "logger", "plant-1", "follower-1", "plant-2", "follower-2", "leader"};
  EXPECT_EQ(service_names(2), want);
}

TEST(ServiceKind, RefusesWhatIsNotAService) {
  for (const char* bad : {"", "plant", "plant-", "plant-0", "plant-01", "plant--1", "plant-1x", "follower-+2", "logger-1",
                          "leader-0", "Leader", "orchestrator", "plant-99999999999999"})
    EXPECT_FALSE(parse_service_id(bad).has_value()) << "'" << bad << "'";
  EXPECT_EQ(parse_service_id("follower-12"), (service_id{service_kind::follower, 12}));
}

TEST(ServiceKind, SenderIdsAreTheWiresAndDistinct) {
  EXPECT_EQ((service_id{service_kind::leader, 0}).sender(), 0u);
  EXPECT_EQ((service_id{service_kind::plant, 3}).sender(), 3u);
  EXPECT_EQ((service_id{service_kind::follower, 3}).sender(), 3u);  // plant-i and follower-i share i (the topic tells them apart)
  EXPECT_EQ((service_id{service_kind::topology, 0}).sender(), 1000u);
  EXPECT_EQ((service_id{service_kind::logger, 0}).sender(), 1001u);
  EXPECT_EQ(sender_name(0), "leader");
  EXPECT_EQ(sender_name(7), "robot 7");
  EXPECT_EQ(sender_name(1001), "logger");
  EXPECT_EQ(sender_name(orchestrator_sender), "orchestrator");
  EXPECT_EQ(sender_name(4242), "service 4242");
}

TEST(ServiceKind, OneKindEndsTheRunAndIsNotPacedByItsOwnProgress) {
  int ends = 0;
  for (const service_kind_row& r : service_kinds) {
    EXPECT_EQ(&row(r.kind), &r) << r.name;  // rows in enum order
    if (r.ends_run) {
      ++ends;
      EXPECT_FALSE(r.paced_by_progress) << r.name;
    }
    EXPECT_EQ(r.moves_arm, r.indexed) << r.name;
  }
  EXPECT_EQ(ends, 1);
  EXPECT_EQ(service_list_text(4), "leader, topology, logger, plant-1..plant-4, follower-1..follower-4");
  EXPECT_EQ(service_forms_text(), "leader, topology, logger, plant-<i> or follower-<i>");
}

}  // namespace
}  // namespace armada
