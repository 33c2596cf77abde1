#include "isolation.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace armada::dds {
namespace {

using namespace std::chrono_literals;

void expect_full_policy_set(const dds_qos_t* q) {
  dds_reliability_kind_t rel{};
  dds_duration_t blocking = 0;
  ASSERT_TRUE(dds_qget_reliability(q, &rel, &blocking));
  EXPECT_EQ(rel, DDS_RELIABILITY_RELIABLE);
  EXPECT_EQ(blocking, DDS_MSECS(250));

  dds_history_kind_t hist{};
  std::int32_t depth = 0;
  ASSERT_TRUE(dds_qget_history(q, &hist, &depth));
  EXPECT_EQ(hist, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, 3);

  dds_durability_kind_t dur{};
  ASSERT_TRUE(dds_qget_durability(q, &dur));
  EXPECT_EQ(dur, DDS_DURABILITY_TRANSIENT_LOCAL);

  dds_duration_t period = 0;
  ASSERT_TRUE(dds_qget_deadline(q, &period));
  EXPECT_EQ(period, DDS_MSECS(50));

  dds_liveliness_kind_t live{};
  dds_duration_t lease = 0;
  ASSERT_TRUE(dds_qget_liveliness(q, &live, &lease));
  EXPECT_EQ(live, DDS_LIVELINESS_MANUAL_BY_TOPIC);
  EXPECT_EQ(lease, DDS_MSECS(200));

  dds_duration_t life = 0;
  ASSERT_TRUE(dds_qget_lifespan(q, &life));
  EXPECT_EQ(life, DDS_SECS(2));

  std::int32_t ms = 0, mi = 0, mspi = 0;
  ASSERT_TRUE(dds_qget_resource_limits(q, &ms, &mi, &mspi));
  EXPECT_EQ(ms, 100);
  EXPECT_EQ(mi, 10);
  EXPECT_EQ(mspi, 10);
}

qos full_policy_set() {
  qos q;
  q.reliable(250ms)
      .keep_last(3)
      .transient_local()
      .deadline(50ms)
      .liveliness_manual_by_topic(200ms)
      .lifespan(2s)
      .resource_limits(100, 10, 10);
  return q;
}

TEST(qos_test, setters_are_read_back_by_dds_qget) { expect_full_policy_set(full_policy_set().get()); }

TEST(qos_test, alternatives_and_infinity) {
  qos q;
  q.best_effort().keep_all().volatile_durability().liveliness_automatic();
  dds_reliability_kind_t rel{};
  dds_duration_t blocking = 0;
  ASSERT_TRUE(dds_qget_reliability(q.get(), &rel, &blocking));
  EXPECT_EQ(rel, DDS_RELIABILITY_BEST_EFFORT);
  dds_history_kind_t hist{};
  std::int32_t depth = 0;
  ASSERT_TRUE(dds_qget_history(q.get(), &hist, &depth));
  EXPECT_EQ(hist, DDS_HISTORY_KEEP_ALL);
  dds_durability_kind_t dur{};
  ASSERT_TRUE(dds_qget_durability(q.get(), &dur));
  EXPECT_EQ(dur, DDS_DURABILITY_VOLATILE);
  dds_liveliness_kind_t live{};
  dds_duration_t lease = 0;
  ASSERT_TRUE(dds_qget_liveliness(q.get(), &live, &lease));
  EXPECT_EQ(live, DDS_LIVELINESS_AUTOMATIC);
  EXPECT_EQ(lease, DDS_INFINITY);
  EXPECT_EQ(to_dds_duration(infinite), DDS_INFINITY);
  EXPECT_EQ(to_dds_duration(1500us), DDS_USECS(1500));
}

TEST(qos_test, unset_policies_are_absent) {
  qos q;
  q.reliable();
  dds_duration_t period = 0;
  EXPECT_FALSE(dds_qget_deadline(q.get(), &period));
}

TEST(qos_test, partitions_are_read_back) {
  const std::vector<std::string> names{"alpha", "beta"};
  qos q;
  q.partitions(names);
  std::uint32_t n = 0;
  char** ps = nullptr;
  ASSERT_TRUE(dds_qget_partition(q.get(), &n, &ps));
  ASSERT_EQ(n, 2u);
  EXPECT_STREQ(ps[0], "alpha");
  EXPECT_STREQ(ps[1], "beta");
  for (std::uint32_t i = 0; i < n; ++i)
    dds_free(ps[i]);
  dds_free(ps);

  q.partition("gamma");
  ASSERT_TRUE(dds_qget_partition(q.get(), &n, &ps));
  ASSERT_EQ(n, 1u);
  EXPECT_STREQ(ps[0], "gamma");
  dds_free(ps[0]);
  dds_free(ps);
}

TEST(qos_test, copy_and_move_keep_the_policies) {
  const qos original = full_policy_set();
  qos copy(original);
  expect_full_policy_set(copy.get());
  EXPECT_NE(copy.get(), original.get());
  qos assigned;
  assigned = copy;
  expect_full_policy_set(assigned.get());
  qos moved(std::move(copy));
  expect_full_policy_set(moved.get());
  expect_full_policy_set(original.get());
}

class qos_entity_test : public test::dds_test {};

TEST_F(qos_entity_test, writer_and_reader_get_the_policies) {
  topic<armada_TorqueCommand> tp(participant_);
  publisher pub(participant_, partition_);
  subscriber sub(participant_, partition_);
  const auto q = qos{}.reliable().keep_last(2).deadline(75ms);
  writer<armada_TorqueCommand> wr(pub, tp, q);
  reader<armada_TorqueCommand> rd(sub, tp, q);
  for (const dds_entity_t e : {wr.get(), rd.get()}) {
    qos got;
    ASSERT_EQ(dds_get_qos(e, got.get()), DDS_RETCODE_OK);
    dds_duration_t period = 0;
    ASSERT_TRUE(dds_qget_deadline(got.get(), &period));
    EXPECT_EQ(period, DDS_MSECS(75));
    dds_history_kind_t hist{};
    std::int32_t depth = 0;
    ASSERT_TRUE(dds_qget_history(got.get(), &hist, &depth));
    EXPECT_EQ(depth, 2);
  }
  // The publisher carries the test's partition.
  qos pq;
  ASSERT_EQ(dds_get_qos(pub.get(), pq.get()), DDS_RETCODE_OK);
  std::uint32_t n = 0;
  char** ps = nullptr;
  ASSERT_TRUE(dds_qget_partition(pq.get(), &n, &ps));
  ASSERT_EQ(n, 1u);
  EXPECT_EQ(std::string(ps[0]), partition_);
  dds_free(ps[0]);
  dds_free(ps);
}

TEST_F(qos_entity_test, inconsistent_qos_is_refused_at_creation) {
  topic<armada_TorqueCommand> tp(participant_);
  publisher pub(participant_, partition_);
  // KEEP_LAST depth larger than max_samples_per_instance is inconsistent.
  const auto bad = qos{}.keep_last(10).resource_limits(5, 1, 5);
  EXPECT_THROW(writer<armada_TorqueCommand>(pub, tp, bad), error);
}

}  // namespace
}  // namespace armada::dds

namespace armada::dds {
namespace {

TEST(Qos, DurableDepthSetsTheDurabilityServiceHistory) {
  qos q;
  q.transient_local().durable_depth(16);
  dds_duration_t cleanup = -1;
  dds_history_kind_t kind{};
  std::int32_t depth = 0, ms = 0, mi = 0, mspi = 0;
  ASSERT_TRUE(dds_qget_durability_service(q.get(), &cleanup, &kind, &depth, &ms, &mi, &mspi));
  EXPECT_EQ(kind, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, 16);
  EXPECT_EQ(cleanup, 0);
}

}  // namespace
}  // namespace armada::dds
