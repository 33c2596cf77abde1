#include "isolation.hpp"
#include "samples.hpp"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <thread>

namespace armada::dds {
namespace {

using namespace std::chrono_literals;
using test::ms_between;

class waitset_test : public test::dds_test {
protected:
  topic<armada_TorqueCommand> tp_{participant_};
  publisher pub_{participant_, partition_};
  subscriber sub_{participant_, partition_};
  writer<armada_TorqueCommand> wr_{pub_, tp_, qos{}.reliable().keep_all()};
  reader<armada_TorqueCommand> rd_{sub_, tp_, qos{}.reliable().keep_all()};
  test::example<armada_TorqueCommand> ex_;
  sample_buffer<armada_TorqueCommand> buf_{4};
};

TEST_F(waitset_test, wait_times_out_with_zero_then_reports_the_cookie) {
  waitset ws(participant_);
  read_condition cond(rd_);
  ws.attach(cond, 42);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(ws.wait(30ms), 0u);
  const double waited = ms_between(t0, std::chrono::steady_clock::now());
  EXPECT_GE(waited, 25.0);
  EXPECT_LT(waited, 500.0);

  wr_.write(ex_.make(1, 1));
  std::array<dds_attach_t, 2> cookies{};
  ASSERT_EQ(ws.wait(1s, cookies), 1u);
  EXPECT_EQ(cookies[0], 42);
  ws.detach(cond);
  EXPECT_THROW(ws.detach(cond), error);
}

TEST_F(waitset_test, take_for_returns_at_once_when_data_is_there) {
  wr_.write(ex_.make(1, 1));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(rd_.take_for(buf_, 5s), 1u);
  EXPECT_LT(ms_between(t0, std::chrono::steady_clock::now()), 100.0);
}

TEST_F(waitset_test, take_for_times_out_with_zero) {
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(rd_.take_for(buf_, 30ms), 0u);
  const double waited = ms_between(t0, std::chrono::steady_clock::now());
  EXPECT_GE(waited, 25.0);
  EXPECT_LT(waited, 500.0);
  EXPECT_TRUE(buf_.empty());
}

TEST_F(waitset_test, take_for_wakes_up_on_a_write_from_another_thread) {
  std::chrono::steady_clock::time_point written;
  std::jthread writer_thread([&] {
    std::this_thread::sleep_for(20ms);
    written = std::chrono::steady_clock::now();
    wr_.write(ex_.make(2, 3));
  });
  ASSERT_EQ(rd_.take_for(buf_, 5s), 1u);
  const auto woke = std::chrono::steady_clock::now();
  writer_thread.join();
  EXPECT_EQ(buf_[0].header.step, 3u);
  EXPECT_LT(ms_between(written, woke), 100.0);
}

TEST_F(waitset_test, read_for_waits_only_for_unread_samples) {
  wr_.write(ex_.make(1, 1));
  ASSERT_EQ(rd_.read_for(buf_, 1s), 1u);
  EXPECT_EQ(rd_.read_for(buf_, 20ms), 0u);  // the sample is read now
  EXPECT_EQ(rd_.read(buf_), 1u);            // but still there
  wr_.write(ex_.make(1, 2));
  ASSERT_EQ(rd_.read_for(buf_, 1s), 1u);    // only the new one
  EXPECT_EQ(buf_[0].header.step, 2u);
}

}  // namespace
}  // namespace armada::dds
