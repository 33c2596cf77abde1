// Appended fields keep old data readable: a ControllerDiagnostics sample in the layout before
// issue #22 (tests/dds/v0_diagnostics.idl, without `law` and `parameter_names`), as a
// recording of then holds it, decodes as today's type with every old field and the new ones
// empty.
#include "isolation.hpp"
#include "v0_diagnostics.h"

#include <gtest/gtest.h>

#include <chrono>
#include <vector>

#include "armada/dds/cdr.hpp"
#include "armada/dds/reader.hpp"
#include "armada/dds/types.hpp"
#include "armada/dds/writer.hpp"

namespace armada::dds {
template <>
struct topic_traits<armada_v0_ControllerDiagnostics> {
  static constexpr const dds_topic_descriptor_t* descriptor = &armada_v0_ControllerDiagnostics_desc;
  static constexpr std::string_view name = "ControllerDiagnosticsV0";
};

namespace {

using namespace std::chrono_literals;

class old_recordings : public test::dds_test {};

TEST_F(old_recordings, ADiagnosticsSampleOfBeforeTheLawsNameDecodesWithTheNewFieldsEmpty) {
  topic<armada_v0_ControllerDiagnostics> tp(participant_);
  publisher pub(participant_, partition_);
  subscriber sub(participant_, partition_);
  qos q;
  q.reliable(1s).keep_all();
  writer<armada_v0_ControllerDiagnostics> wr(pub, tp, q);
  reader<armada_v0_ControllerDiagnostics> rd(sub, tp, q);
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  std::vector<double> theta{1.5, -2.25, 3.0}, e{0.01, -0.02};
  armada_v0_ControllerDiagnostics old{};
  old.header = {7, 3, 1234, 1'234'000'000};
  old.id = 3;
  old.theta_hat = {static_cast<std::uint32_t>(theta.size()), static_cast<std::uint32_t>(theta.size()), theta.data(), false};
  old.s_norm = 0.75;
  old.e = {2, 2, e.data(), false};
  old.sigma_min_J = 0.03;
  old.subtask_error_norm = 1.25;
  old.singular = true;
  wr.write(old);
  sample_buffer<armada_v0_ControllerDiagnostics> buf(2);
  ASSERT_EQ(rd.take_serialized(buf), 1u);
  const std::vector<std::byte> bytes(buf.serialized(0).begin(), buf.serialized(0).end());

  cdr_decoder<armada_ControllerDiagnostics> dec;
  armada_ControllerDiagnostics now{};
  ASSERT_TRUE(dec.decode(bytes, now)) << dec.error();
  EXPECT_EQ(now.header.run_id, 7u);
  EXPECT_EQ(now.header.step, 1234u);
  EXPECT_EQ(now.id, 3u);
  ASSERT_EQ(now.theta_hat._length, 3u);
  EXPECT_EQ(now.theta_hat._buffer[1], -2.25);
  EXPECT_EQ(now.s_norm, 0.75);
  ASSERT_EQ(now.e._length, 2u);
  EXPECT_EQ(now.sigma_min_J, 0.03);
  EXPECT_EQ(now.subtask_error_norm, 1.25);
  EXPECT_TRUE(now.singular);
  EXPECT_STREQ(now.law, "");
  EXPECT_TRUE(now.parameter_names == nullptr || now.parameter_names[0] == '\0');
  dds_sample_free(&now, topic_traits<armada_ControllerDiagnostics>::descriptor, DDS_FREE_CONTENTS);
}

}  // namespace
}  // namespace armada::dds
