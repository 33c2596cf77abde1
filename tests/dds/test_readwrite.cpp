#include "alloc_counter.hpp"
#include "isolation.hpp"
#include "samples.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <map>
#include <vector>

namespace armada::dds {
namespace {

using namespace std::chrono_literals;
using test::dds_test;
using test::example;

const qos& reliable_keep_all() {
  static const qos q = [] {
    qos r;
    r.reliable(1s).keep_all();
    return r;
  }();
  return q;
}

template <class T>
class roundtrip_test : public dds_test {};

using wire_types = ::testing::Types<armada_LeaderState, armada_EndEffectorState, armada_JointState,
                                    armada_TorqueCommand, armada_NeighbourList,
                                    armada_ControllerDiagnostics, armada_ServiceEvent>;
TYPED_TEST_SUITE(roundtrip_test, wire_types);

TYPED_TEST(roundtrip_test, write_then_take_gives_back_every_field) {
  topic<TypeParam> tp(this->participant_);
  publisher pub(this->participant_, this->partition_);
  subscriber sub(this->participant_, this->partition_);
  writer<TypeParam> wr(pub, tp, reliable_keep_all());
  reader<TypeParam> rd(sub, tp, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));

  example<TypeParam> ex;
  const TypeParam first = ex.make(3, 41);
  const TypeParam second = ex.make(4, 42);
  wr.write(first);
  wr.write(second);

  sample_buffer<TypeParam> buf(8);
  std::vector<std::uint64_t> steps;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (steps.size() < 2 && std::chrono::steady_clock::now() < deadline) {
    rd.take_for(buf, 1s);
    for (std::size_t i = 0; i < buf.size(); ++i) {
      ASSERT_TRUE(buf.valid(i));
      EXPECT_EQ(buf.info(i).publication_handle, wr.instance_handle());
      EXPECT_NE(buf.info(i).instance_handle, 0u);
      example<TypeParam>::expect_same(buf[i], buf[i].header.step == 41 ? first : second);
      steps.push_back(buf[i].header.step);
    }
  }
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[0], 41u);
  EXPECT_EQ(steps[1], 42u);
  EXPECT_EQ(rd.take(buf), 0u);
}

TYPED_TEST(roundtrip_test, take_serialized_gives_the_sample_and_its_wire_bytes) {
  topic<TypeParam> tp(this->participant_);
  publisher pub(this->participant_, this->partition_);
  subscriber sub(this->participant_, this->partition_);
  writer<TypeParam> wr(pub, tp, reliable_keep_all());
  reader<TypeParam> rd(sub, tp, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<TypeParam> ex;
  const TypeParam a = ex.make(3, 41);
  wr.write(a);
  wr.write(a);  // the same sample twice: the same bytes twice
  sample_buffer<TypeParam> buf(8);
  ASSERT_EQ(rd.take_serialized(buf), 2u);  // same-process delivery is synchronous
  std::vector<std::vector<std::byte>> bytes;
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_TRUE(buf.valid(i));
    example<TypeParam>::expect_same(buf[i], a);
    const auto cdr = buf.serialized(i);
    ASSERT_GT(cdr.size(), 4u);
    // Encapsulation header: the types are @appendable, so XCDR2 delimited, little-endian
    // (D_CDR2_LE = 0x0009), options 0.
    EXPECT_EQ(std::to_integer<int>(cdr[0]), 0x00);
    EXPECT_EQ(std::to_integer<int>(cdr[1]), 0x09);
    // After the header, the DHEADER: the byte length of the rest.
    std::uint32_t dheader = 0;
    for (int b = 3; b >= 0; --b) dheader = (dheader << 8) | std::to_integer<std::uint32_t>(cdr[4 + static_cast<std::size_t>(b)]);
    EXPECT_LE(dheader + 8, cdr.size());
    EXPECT_GE(dheader + 8 + 3, cdr.size());  // at most 3 bytes of padding at the end
    bytes.emplace_back(cdr.begin(), cdr.end());
  }
  EXPECT_EQ(bytes[0], bytes[1]);
  EXPECT_EQ(rd.take(buf), 0u);
}

TYPED_TEST(roundtrip_test, cdr_decoder_reads_back_what_travelled_and_refuses_damage) {
  topic<TypeParam> tp(this->participant_);
  publisher pub(this->participant_, this->partition_);
  subscriber sub(this->participant_, this->partition_);
  writer<TypeParam> wr(pub, tp, reliable_keep_all());
  reader<TypeParam> rd(sub, tp, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<TypeParam> ex;
  const TypeParam a = ex.make(5, 77);
  wr.write(a);
  sample_buffer<TypeParam> buf(2);
  ASSERT_EQ(rd.take_serialized(buf), 1u);
  const std::vector<std::byte> bytes(buf.serialized(0).begin(), buf.serialized(0).end());

  cdr_decoder<TypeParam> dec;
  TypeParam out{};
  ASSERT_TRUE(dec.decode(bytes, out)) << dec.error();
  example<TypeParam>::expect_same(out, a);
  ASSERT_TRUE(dec.decode(bytes, out)) << "decoding again into the same storage";
  example<TypeParam>::expect_same(out, a);

  EXPECT_FALSE(dec.decode(std::span<const std::byte>(bytes).first(3), out));
  EXPECT_NE(dec.error().find("header"), std::string::npos) << dec.error();
  // Cut anywhere inside the payload (short of the up to 3 bytes of final padding):
  // refused, never read past the end.
  for (std::size_t cut = 5; cut + 3 < bytes.size(); cut += 3)
    EXPECT_FALSE(dec.decode(std::span<const std::byte>(bytes).first(cut), out)) << "cut at " << cut;
  std::vector<std::byte> bad = bytes;
  bad[1] = std::byte{0x42};
  EXPECT_FALSE(dec.decode(bad, out));
  EXPECT_NE(dec.error().find("0x0042"), std::string::npos) << dec.error();
  dds_sample_free(&out, topic_traits<TypeParam>::descriptor, DDS_FREE_CONTENTS);
}

class readwrite_test : public dds_test {
protected:
  topic<armada_JointState> tp_{participant_};
  publisher pub_{participant_, partition_};
  subscriber sub_{participant_, partition_};
};

TEST_F(readwrite_test, a_sequence_beyond_its_bound_is_refused) {
  writer<armada_JointState> wr(pub_, tp_);
  const std::vector<double> too_long(armada_MAX_VECTOR + 1, 1.0);
  armada_JointState s{};
  borrow(s.q, std::span<const double>(too_long));
  try {
    wr.write(s);
    FAIL() << "wrote a sequence beyond its IDL bound";
  } catch (const error& e) {
    EXPECT_EQ(e.retcode(), DDS_RETCODE_BAD_PARAMETER);
  }
  EXPECT_EQ(wr.try_write(s), DDS_RETCODE_BAD_PARAMETER);
}

TEST_F(readwrite_test, steady_state_take_reuses_storage_and_does_not_allocate) {
  writer<armada_JointState> wr(pub_, tp_, reliable_keep_all());
  reader<armada_JointState> rd(sub_, tp_, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<armada_JointState> ex;
  constexpr std::size_t per_round = 4;
  sample_buffer<armada_JointState> buf(per_round);
  std::vector<const double*> buffers;
  for (int round = 0; round < 200; ++round) {
    for (std::size_t k = 0; k < per_round; ++k)
      wr.write(ex.make(static_cast<std::uint32_t>(k + 1), static_cast<std::uint64_t>(round)));
    std::size_t n = 0;
    std::uint64_t allocations = 0;
    {
      armada::test::allocation_counter counter;
      n = rd.take(buf);  // same-process delivery is synchronous: all samples are there
      allocations = counter.count();
    }
    ASSERT_EQ(n, per_round) << "round " << round;
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_TRUE(buf.valid(i));
      ASSERT_EQ(buf[i].header.step, static_cast<std::uint64_t>(round));
      ASSERT_EQ(view(buf[i].q).size(), 6u);
    }
    if (round == 0) {
      for (std::size_t i = 0; i < per_round; ++i) {
        buffers.push_back(buf[i].q._buffer);
        buffers.push_back(buf[i].q_dot._buffer);
      }
      continue;  // the first take sizes the sequence buffers
    }
    ASSERT_EQ(allocations, 0u) << "round " << round;
    for (std::size_t i = 0; i < per_round; ++i) {
      ASSERT_EQ(buf[i].q._buffer, buffers[2 * i]) << "round " << round;
      ASSERT_EQ(buf[i].q_dot._buffer, buffers[2 * i + 1]) << "round " << round;
    }
  }
}

TEST_F(readwrite_test, steady_state_take_serialized_does_not_allocate) {
  writer<armada_JointState> wr(pub_, tp_, reliable_keep_all());
  reader<armada_JointState> rd(sub_, tp_, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<armada_JointState> ex;
  constexpr std::size_t per_round = 4;
  sample_buffer<armada_JointState> buf(per_round);
  for (int round = 0; round < 100; ++round) {
    for (std::size_t k = 0; k < per_round; ++k)
      wr.write(ex.make(static_cast<std::uint32_t>(k + 1), static_cast<std::uint64_t>(round)));
    std::size_t n = 0;
    std::uint64_t allocations = 0;
    {
      armada::test::allocation_counter counter;
      n = rd.take_serialized(buf);
      allocations = counter.count();
    }
    ASSERT_EQ(n, per_round) << "round " << round;
    for (std::size_t i = 0; i < n; ++i) ASSERT_GT(buf.serialized(i).size(), 4u);
    if (round > 0) {
      ASSERT_EQ(allocations, 0u) << "round " << round;  // round 0 sizes the buffers
    }
  }
}

TEST_F(readwrite_test, reserved_slots_make_even_the_first_take_allocation_free) {
  writer<armada_JointState> wr(pub_, tp_, reliable_keep_all());
  reader<armada_JointState> rd(sub_, tp_, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  sample_buffer<armada_JointState> buf(2);
  for (std::size_t i = 0; i < buf.capacity(); ++i) {
    reserve(buf.slot(i).q, armada_MAX_VECTOR);
    reserve(buf.slot(i).q_dot, armada_MAX_VECTOR);
  }
  const double* q0 = buf.slot(0).q._buffer;
  example<armada_JointState> ex;
  wr.write(ex.make(1, 7));
  wr.write(ex.make(2, 7));
  armada::test::allocation_counter counter;
  ASSERT_EQ(rd.take(buf), 2u);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(buf[0].q._buffer, q0);
}

TEST_F(readwrite_test, a_moved_sample_buffer_keeps_its_storage) {
  writer<armada_JointState> wr(pub_, tp_, reliable_keep_all());
  reader<armada_JointState> rd(sub_, tp_, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<armada_JointState> ex;
  sample_buffer<armada_JointState> buf(2);
  wr.write(ex.make(1, 1));
  ASSERT_EQ(rd.take(buf), 1u);
  const double* q = buf[0].q._buffer;
  sample_buffer<armada_JointState> moved(std::move(buf));
  EXPECT_EQ(buf.size(), 0u);  // NOLINT(bugprone-use-after-move): the moved-from state is specified
  EXPECT_EQ(buf.capacity(), 0u);
  ASSERT_EQ(moved.size(), 1u);
  EXPECT_EQ(moved[0].q._buffer, q);
  wr.write(ex.make(1, 2));
  ASSERT_EQ(rd.take(moved), 1u);
  EXPECT_EQ(moved[0].header.step, 2u);
  EXPECT_EQ(moved[0].q._buffer, q);
}

TEST(sample_buffer_test, capacity_must_be_positive) {
  EXPECT_THROW(sample_buffer<armada_JointState>(0), error);
  EXPECT_EQ(sample_buffer<armada_JointState>(3).capacity(), 3u);
}

TEST_F(readwrite_test, read_keeps_samples_and_take_removes_them) {
  writer<armada_JointState> wr(pub_, tp_, reliable_keep_all());
  reader<armada_JointState> rd(sub_, tp_, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<armada_JointState> ex;
  wr.write(ex.make(1, 1));
  sample_buffer<armada_JointState> buf(4);
  ASSERT_EQ(rd.read(buf), 1u);
  EXPECT_EQ(buf.info(0).sample_state, DDS_SST_NOT_READ);
  ASSERT_EQ(rd.read(buf), 1u);
  EXPECT_EQ(buf.info(0).sample_state, DDS_SST_READ);
  EXPECT_EQ(rd.read(buf, not_read_state), 0u);
  ASSERT_EQ(rd.take(buf), 1u);
  EXPECT_EQ(rd.take(buf), 0u);
  EXPECT_TRUE(buf.empty());
}

TEST_F(readwrite_test, dispose_arrives_as_an_invalid_sample) {
  writer<armada_JointState> wr(pub_, tp_, reliable_keep_all());
  reader<armada_JointState> rd(sub_, tp_, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  example<armada_JointState> ex;
  const auto s = ex.make(9, 1);
  wr.write(s);
  sample_buffer<armada_JointState> buf(4);
  ASSERT_EQ(rd.take(buf), 1u);
  EXPECT_TRUE(buf.valid(0));
  // With no sample left to carry the new instance state, Cyclone delivers it as
  // an invalid sample that has only the key.
  wr.dispose(s);
  ASSERT_EQ(rd.take(buf), 1u);
  EXPECT_FALSE(buf.valid(0));
  EXPECT_EQ(buf.info(0).instance_state, DDS_IST_NOT_ALIVE_DISPOSED);
  EXPECT_EQ(buf[0].id, 9u);
}

TEST_F(readwrite_test, transient_local_late_joiner_gets_the_last_sample_of_each_instance) {
  const auto q = qos{}.reliable().keep_last(1).transient_local();
  writer<armada_JointState> wr(pub_, tp_, q);
  example<armada_JointState> ex;
  for (std::uint64_t step = 1; step <= 3; ++step)
    wr.write(ex.make(7, step));
  wr.write(ex.make(8, 10));

  // A second participant reaches the writer through the loopback network path.
  participant late(domain_);
  topic<armada_JointState> late_tp(late);
  subscriber late_sub(late, partition_);
  reader<armada_JointState> rd(late_sub, late_tp, q);

  std::map<std::uint32_t, std::uint64_t> last_step;
  sample_buffer<armada_JointState> buf(8);
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (last_step.size() < 2 && std::chrono::steady_clock::now() < deadline) {
    rd.take_for(buf, 500ms);
    for (std::size_t i = 0; i < buf.size(); ++i)
      if (buf.valid(i))
        last_step[buf[i].id] = buf[i].header.step;
  }
  ASSERT_EQ(last_step.size(), 2u);
  EXPECT_EQ(last_step[7], 3u);
  EXPECT_EQ(last_step[8], 10u);
  EXPECT_EQ(rd.take(buf), 0u);  // only the last sample per instance was kept
}

TEST_F(readwrite_test, volatile_late_joiner_gets_nothing_old) {
  writer<armada_JointState> wr(pub_, tp_, qos{}.reliable().keep_last(1));
  example<armada_JointState> ex;
  wr.write(ex.make(7, 1));
  reader<armada_JointState> rd(sub_, tp_, qos{}.reliable().keep_last(1));
  ASSERT_TRUE(rd.wait_for_matched(1, 5s));
  sample_buffer<armada_JointState> buf(4);
  EXPECT_EQ(rd.take(buf), 0u);
  wr.write(ex.make(7, 2));
  ASSERT_EQ(rd.take_for(buf, 2s), 1u);
  EXPECT_EQ(buf[0].header.step, 2u);
}

TEST_F(readwrite_test, different_partitions_do_not_see_each_other) {
  writer<armada_JointState> wr(pub_, tp_, reliable_keep_all());
  reader<armada_JointState> same(sub_, tp_, reliable_keep_all());
  subscriber other_sub(participant_, partition_ + ".other");
  reader<armada_JointState> other(other_sub, tp_, reliable_keep_all());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));

  example<armada_JointState> ex;
  wr.write(ex.make(1, 5));
  sample_buffer<armada_JointState> buf(4);
  ASSERT_EQ(same.take_for(buf, 2s), 1u);
  // Delivery within a process is synchronous, so "other" would have it by now.
  EXPECT_EQ(other.take(buf), 0u);
  EXPECT_EQ(wr.matched_count(), 1u);
  EXPECT_EQ(other.matched_count(), 0u);
  EXPECT_EQ(same.matched_count(), 1u);
}

}  // namespace
}  // namespace armada::dds
