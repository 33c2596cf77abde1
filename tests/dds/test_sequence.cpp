#include "armada/dds/sequence.hpp"
#include "armada/dds/types.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace armada::dds {
namespace {

static_assert(dds_sequence<armada_Vector>);
static_assert(dds_sequence<dds_sequence_unsigned_long>);
static_assert(!dds_sequence<armada_SampleHeader>);

TEST(sequence_test, borrow_points_at_caller_storage_without_owning) {
  const std::array<double, 3> data{1.0, 2.0, 3.0};
  armada_Vector v{};
  borrow(v, std::span(data));
  EXPECT_EQ(v._buffer, data.data());
  EXPECT_EQ(v._length, 3u);
  EXPECT_FALSE(v._release);
  const auto s = view(v);
  EXPECT_EQ(s.data(), data.data());
  EXPECT_EQ(s.size(), 3u);
}

TEST(sequence_test, reserve_keeps_contents_and_grows_only_when_needed) {
  armada_Vector v{};
  const std::array<double, 2> data{4.0, 5.0};
  assign(v, std::span(data));
  ASSERT_TRUE(v._release);
  reserve(v, 8);
  EXPECT_EQ(v._maximum, 8u);
  ASSERT_EQ(v._length, 2u);
  EXPECT_EQ(v._buffer[0], 4.0);
  EXPECT_EQ(v._buffer[1], 5.0);
  const double* buf = v._buffer;
  reserve(v, 4);  // already large enough
  EXPECT_EQ(v._buffer, buf);
  EXPECT_EQ(v._maximum, 8u);
  dds_free(v._buffer);
}

TEST(sequence_test, assign_reuses_an_owned_buffer) {
  armada_Vector v{};
  reserve(v, 6);
  const double* buf = v._buffer;
  const std::vector<double> a{1, 2, 3, 4, 5, 6};
  assign(v, std::span(a));
  EXPECT_EQ(v._buffer, buf);
  const std::vector<double> b{7, 8};
  assign(v, std::span(b));
  EXPECT_EQ(v._buffer, buf);
  ASSERT_EQ(view(v).size(), 2u);
  EXPECT_EQ(view(v)[1], 8.0);
  dds_free(v._buffer);
}

TEST(sequence_test, assign_over_a_borrowed_buffer_copies_into_owned_storage) {
  std::array<double, 2> caller{1.0, 2.0};
  armada_Vector v{};
  borrow(v, std::span<const double>(caller));
  const std::array<double, 2> fresh{9.0, 10.0};
  assign(v, std::span(fresh));
  EXPECT_NE(v._buffer, caller.data());
  EXPECT_TRUE(v._release);
  EXPECT_EQ(caller[0], 1.0);  // caller storage untouched
  EXPECT_EQ(v._buffer[0], 9.0);
  dds_free(v._buffer);
}

TEST(sequence_test, integer_sequences_work_too) {
  const std::array<std::uint32_t, 2> ids{2, 3};
  armada_NeighbourList msg{};
  assign(msg.neighbour_ids, std::span(ids));
  ASSERT_EQ(view(msg.neighbour_ids).size(), 2u);
  EXPECT_EQ(view(msg.neighbour_ids)[1], 3u);
  dds_sample_free(&msg, topic_traits<armada_NeighbourList>::descriptor, DDS_FREE_CONTENTS);
}

}  // namespace
}  // namespace armada::dds
