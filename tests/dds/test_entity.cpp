#include "isolation.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <type_traits>
#include <utility>

namespace armada::dds {
namespace {

using test::dds_test;

static_assert(!std::is_copy_constructible_v<entity> && std::is_nothrow_move_constructible_v<entity>);
static_assert(!std::is_copy_assignable_v<participant> && std::is_nothrow_move_assignable_v<participant>);
static_assert(!std::is_copy_constructible_v<writer<armada_JointState>>);
static_assert(std::is_nothrow_move_constructible_v<reader<armada_JointState>>);
static_assert(!std::is_copy_constructible_v<sample_buffer<armada_JointState>>);

bool alive(dds_entity_t e) { return dds_get_parent(e) >= 0; }

class entity_test : public dds_test {};

TEST_F(entity_test, adopting_an_error_code_throws) {
  EXPECT_THROW(entity(DDS_RETCODE_BAD_PARAMETER, "dds_create_thing"), error);
  try {
    entity e(DDS_RETCODE_OUT_OF_RESOURCES, "dds_create_thing");
    FAIL();
  } catch (const error& e) {
    EXPECT_EQ(e.retcode(), DDS_RETCODE_OUT_OF_RESOURCES);
  }
}

TEST_F(entity_test, move_construction_transfers_ownership) {
  participant a(domain_);
  const dds_entity_t h = a.get();
  participant b(std::move(a));
  EXPECT_EQ(a.get(), 0);  // NOLINT(bugprone-use-after-move): the moved-from state is specified
  EXPECT_FALSE(a);
  EXPECT_EQ(b.get(), h);
  EXPECT_TRUE(alive(h));
  EXPECT_EQ(b.domain_id(), domain_.id());
}

TEST_F(entity_test, move_assignment_deletes_the_previous_entity) {
  participant a(domain_);
  participant b(domain_);
  const dds_entity_t ha = a.get();
  const dds_entity_t hb = b.get();
  b = std::move(a);
  EXPECT_FALSE(alive(hb));
  EXPECT_TRUE(alive(ha));
  EXPECT_EQ(b.get(), ha);
}

TEST_F(entity_test, reset_twice_and_release_are_safe) {
  publisher pub(participant_, partition_);
  const dds_entity_t h = pub.get();
  pub.reset();
  EXPECT_FALSE(alive(h));
  EXPECT_EQ(pub.get(), 0);
  pub.reset();  // no-op on an empty handle

  subscriber sub(participant_, partition_);
  const dds_entity_t hs = sub.release();
  EXPECT_EQ(sub.get(), 0);
  EXPECT_TRUE(alive(hs));  // released, not deleted
  EXPECT_EQ(dds_delete(hs), DDS_RETCODE_OK);
}

TEST_F(entity_test, children_outliving_their_parent_are_destroyed_quietly) {
  topic<armada_JointState> tp(participant_);
  publisher pub(participant_, partition_);
  writer<armada_JointState> wr(pub, tp);
  const dds_entity_t hw = wr.get();
  participant_.reset();  // deletes topic, publisher and writer in Cyclone
  EXPECT_FALSE(alive(hw));
  EXPECT_TRUE(wr);  // the handle object still holds the stale id; its destructor must cope
  wr.reset();
  EXPECT_FALSE(wr);
}

TEST_F(entity_test, creating_on_a_deleted_parent_throws) {
  topic<armada_JointState> tp(participant_);
  publisher pub(participant_, partition_);
  pub.reset();
  EXPECT_THROW(writer<armada_JointState>(pub, tp), error);
}

TEST_F(entity_test, instance_handles_are_distinct_and_nonzero) {
  participant other(domain_);
  EXPECT_NE(participant_.instance_handle(), 0u);
  EXPECT_NE(participant_.instance_handle(), other.instance_handle());
}

TEST_F(entity_test, participant_refuses_a_domain_without_configuration) {
  const char* saved = std::getenv("CYCLONEDDS_URI");
  const std::string restore = saved != nullptr ? saved : "";
  ::unsetenv("CYCLONEDDS_URI");
  constexpr dds_domainid_t unconfigured = 99;  // test_domain_id() is in 100..199
  try {
    participant p(unconfigured);
    FAIL() << "created a participant on Cyclone's default configuration";
  } catch (const error& e) {
    EXPECT_EQ(e.retcode(), DDS_RETCODE_PRECONDITION_NOT_MET);
  }
  if (saved != nullptr)
    ::setenv("CYCLONEDDS_URI", restore.c_str(), 1);
}

}  // namespace
}  // namespace armada::dds
