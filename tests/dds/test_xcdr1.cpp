// data_representation::xcdr1 (scenario key dds.representation: xcdr1): the XCDR1 descriptors
// of armada's types (idl/CMakeLists.txt: armada.idl with @appendable turned @final) carry the
// same C structs on the wire in XCDR1, read back through a reader and through the recording
// decoder (cdr_decoder), and never match a participant of the other representation silently.
#include "isolation.hpp"
#include "samples.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <string>
#include <thread>
#include <vector>

namespace armada::dds {
namespace {

using namespace std::chrono_literals;
using test::example;

/// A loopback domain whose participants speak XCDR1, one participant on it, the test's partition.
class xcdr1_test : public ::testing::Test {
protected:
  domain domain_{test::test_domain_id(), loopback_config_xml(), data_representation::xcdr1};
  participant participant_{domain_};
  std::string partition_ = test::unique_partition();
};

qos reliable_keep_all() { return qos().reliable(1s).keep_all(); }

template <class T>
class xcdr1_roundtrip : public xcdr1_test {};

using wire_types = ::testing::Types<armada_LeaderState, armada_EndEffectorState, armada_JointState, armada_TorqueCommand,
                                    armada_NeighbourList, armada_ControllerDiagnostics, armada_ServiceEvent>;
TYPED_TEST_SUITE(xcdr1_roundtrip, wire_types);

TYPED_TEST(xcdr1_roundtrip, the_variant_describes_the_same_struct_under_the_same_name) {
  const dds_topic_descriptor_t* own = topic_traits<TypeParam>::descriptor;
  const dds_topic_descriptor_t* x1 = xcdr1_descriptor_of<TypeParam>();
  ASSERT_NE(x1, nullptr);
  EXPECT_NE(x1, own);
  EXPECT_STREQ(x1->m_typename, own->m_typename);
  EXPECT_EQ(x1->m_size, own->m_size);
  EXPECT_EQ(x1->m_align, own->m_align);
  EXPECT_EQ(x1->m_nkeys, own->m_nkeys);
  EXPECT_EQ(descriptor_of<TypeParam>(data_representation::xcdr1), x1);
  EXPECT_EQ(descriptor_of<TypeParam>(data_representation::xcdr2), own);
}

TYPED_TEST(xcdr1_roundtrip, a_sample_travels_in_xcdr1_and_decodes_from_its_bytes) {
  ASSERT_EQ(this->participant_.representation(), data_representation::xcdr1);
  topic<TypeParam> tp(this->participant_);
  publisher pub(this->participant_, this->partition_);
  subscriber sub(this->participant_, this->partition_);
  writer<TypeParam> wr(pub, tp, reliable_keep_all());
  reader<TypeParam> rd(sub, tp, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<TypeParam> ex;
  const TypeParam a = ex.make(3, 41);
  wr.write(a);
  sample_buffer<TypeParam> buf(4);
  ASSERT_EQ(rd.take_serialized(buf), 1u);  // same-process delivery is synchronous
  ASSERT_TRUE(buf.valid(0));
  example<TypeParam>::expect_same(buf[0], a);
  const std::vector<std::byte> bytes(buf.serialized(0).begin(), buf.serialized(0).end());
  ASSERT_GT(bytes.size(), 4u);
  // Encapsulation CDR_LE (0x0001): plain XCDR1, what Fast DDS 2.x reads and writes.
  EXPECT_EQ(std::to_integer<int>(bytes[0]), 0x00);
  EXPECT_EQ(std::to_integer<int>(bytes[1]), 0x01);

  // A recording of such a run (run.mcap holds these bytes) decodes in replay, export, report.
  cdr_decoder<TypeParam> dec;
  TypeParam out{};
  ASSERT_TRUE(dec.decode(bytes, out)) << dec.error();
  example<TypeParam>::expect_same(out, a);
  for (std::size_t cut = 5; cut + 3 < bytes.size(); cut += 5)
    EXPECT_FALSE(dec.decode(std::span<const std::byte>(bytes).first(cut), out)) << "cut at " << cut;
  dds_sample_free(&out, topic_traits<TypeParam>::descriptor, DDS_FREE_CONTENTS);
}

TEST_F(xcdr1_test, the_appendable_ops_alone_refuse_xcdr1_bytes_which_is_why_the_decoder_takes_the_variants) {
  topic<armada_LeaderState> tp(participant_);
  publisher pub(participant_, partition_);
  subscriber sub(participant_, partition_);
  writer<armada_LeaderState> wr(pub, tp, reliable_keep_all());
  reader<armada_LeaderState> rd(sub, tp, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<armada_LeaderState> ex;
  wr.write(ex.make(0, 7));
  sample_buffer<armada_LeaderState> buf(2);
  ASSERT_EQ(rd.take_serialized(buf), 1u);
  const std::vector<std::byte> bytes(buf.serialized(0).begin(), buf.serialized(0).end());
  std::vector<unsigned char> scratch;
  std::string why;
  armada_LeaderState out{};
  EXPECT_FALSE(detail::decode_cdr(bytes, &out, &armada_LeaderState_desc, nullptr, scratch, why));
  EXPECT_NE(why.find("XCDR1"), std::string::npos) << why;
  EXPECT_TRUE(detail::decode_cdr(bytes, &out, &armada_LeaderState_desc, &armada_LeaderState_xcdr1_desc, scratch, why)) << why;
  EXPECT_EQ(out.header.step, 7u);
  dds_sample_free(&out, &armada_LeaderState_desc, DDS_FREE_CONTENTS);
}

TEST_F(xcdr1_test, participants_take_the_domains_representation_unless_given_one) {
  EXPECT_EQ(domain_.representation(), data_representation::xcdr1);
  EXPECT_EQ(domain::representation_of(domain_.id()), data_representation::xcdr1);
  EXPECT_EQ(participant(domain_.id()).representation(), data_representation::xcdr1);
  EXPECT_EQ(participant(domain_.id(), data_representation::xcdr2).representation(), data_representation::xcdr2);
  EXPECT_STREQ(to_string(data_representation::xcdr1), "xcdr1");
  EXPECT_STREQ(to_string(data_representation::xcdr2), "xcdr2");
}

TEST_F(xcdr1_test, one_participant_cannot_hold_a_topic_in_both_representations) {
  topic<armada_LeaderState> tp(participant_);
  const dds_entity_t other = dds_create_topic(participant_.get(), &armada_LeaderState_desc, "LeaderState", nullptr, nullptr);
  EXPECT_EQ(other, DDS_RETCODE_INCONSISTENT_POLICY);
  if (other > 0) dds_delete(other);
}

// Type information stays on in the variant: a reader of the other representation refuses
// the writer with an incompatible-QoS status (what run_context::watch turns into a warning)
// instead of matching it and dropping every sample.
TEST_F(xcdr1_test, the_other_representation_is_refused_with_an_incompatible_qos_status_never_matched) {
  participant appendable(domain_.id(), data_representation::xcdr2);
  topic<armada_LeaderState> t1(participant_), t2(appendable);
  publisher pub1(participant_, partition_), pub2(appendable, partition_);
  subscriber sub1(participant_, partition_), sub2(appendable, partition_);
  writer<armada_LeaderState> w1(pub1, t1, reliable_keep_all());  // XCDR1
  writer<armada_LeaderState> w2(pub2, t2, reliable_keep_all());  // XCDR2
  reader<armada_LeaderState> r1(sub1, t1, reliable_keep_all());
  reader<armada_LeaderState> r2(sub2, t2, reliable_keep_all());
  auto refused = [](const reader_base& r) {
    dds_requested_incompatible_qos_status_t st{};
    check(dds_get_requested_incompatible_qos_status(r.get(), &st), "dds_get_requested_incompatible_qos_status");
    return st;
  };
  ASSERT_TRUE(r1.wait_for_matched(1, 5s));
  ASSERT_TRUE(r2.wait_for_matched(1, 5s));
  const auto until = std::chrono::steady_clock::now() + 5s;
  while ((refused(r1).total_count == 0 || refused(r2).total_count == 0) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(10ms);
  const auto s1 = refused(r1), s2 = refused(r2);
  EXPECT_EQ(s1.total_count, 1u);
  EXPECT_EQ(s2.total_count, 1u);
  EXPECT_EQ(s1.last_policy_id, DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID) << qos_policy_name(s1.last_policy_id);
  EXPECT_EQ(s2.last_policy_id, DDS_DATA_REPRESENTATION_QOS_POLICY_ID) << qos_policy_name(s2.last_policy_id);
  EXPECT_EQ(qos_policy_name(DDS_DATA_REPRESENTATION_QOS_POLICY_ID), "data representation");
  EXPECT_EQ(qos_policy_name(DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID), "type consistency");
  EXPECT_EQ(qos_policy_name(DDS_DEADLINE_QOS_POLICY_ID), "deadline");
  EXPECT_EQ(r1.matched_count(), 1u);  // its own writer only
  EXPECT_EQ(r2.matched_count(), 1u);
}

struct no_variant {};

}  // namespace

template <>
struct topic_traits<no_variant> {
  static constexpr const dds_topic_descriptor_t* descriptor = &armada_LeaderState_desc;
  static constexpr std::string_view name = "NoVariant";
};

namespace {

TEST(xcdr1_descriptor, a_type_without_an_xcdr1_descriptor_is_refused_in_xcdr1_only) {
  static_assert(xcdr1_descriptor_of<no_variant>() == nullptr);
  EXPECT_EQ(descriptor_of<no_variant>(data_representation::xcdr2), &armada_LeaderState_desc);
  try {
    (void)descriptor_of<no_variant>(data_representation::xcdr1);
    FAIL() << "no error";
  } catch (const error& e) {
    EXPECT_EQ(e.retcode(), DDS_RETCODE_BAD_PARAMETER);
    EXPECT_NE(std::string(e.what()).find("no XCDR1 descriptor"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace armada::dds
