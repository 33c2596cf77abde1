#include "isolation.hpp"
#include "samples.hpp"

#include <boost/asio/io_context.hpp>
#include <boost/asio/strand.hpp>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

namespace armada::dds {
namespace {

using namespace std::chrono_literals;
using clock_type = std::chrono::steady_clock;
using test::ms_between;
using test::run_until;

/// Collects events on the io_context thread and notes which thread ran them.
struct recorder {
  std::vector<status_event> events;
  std::vector<clock_type::time_point> handled_at;
  bool on_other_thread = false;
  std::thread::id io_thread = std::this_thread::get_id();

  status_listener::status_handler handler() {
    return [this](const status_event& e) {
      on_other_thread |= std::this_thread::get_id() != io_thread;
      events.push_back(e);
      handled_at.push_back(clock_type::now());
    };
  }
  std::optional<std::size_t> find(status_kind k, std::size_t from = 0) const {
    for (std::size_t i = from; i < events.size(); ++i)
      if (events[i].kind == k)
        return i;
    return std::nullopt;
  }
};

class events_test : public test::dds_test {
protected:
  boost::asio::io_context io_;
  publisher pub_{participant_, partition_};
  subscriber sub_{participant_, partition_};
  test::example<armada_LeaderState> ex_;
};

TEST_F(events_test, deadline_missed_is_posted_on_the_io_context) {
  topic<armada_LeaderState> tp(participant_);
  const auto q = qos{}.reliable().keep_last(1).deadline(50ms);
  writer<armada_LeaderState> wr(pub_, tp, q);
  reader<armada_LeaderState> rd(sub_, tp, q);
  recorder rr, wrr;
  status_listener rl(rd, io_.get_executor(), rr.handler());
  status_listener wl(wr, boost::asio::make_strand(io_), wrr.handler());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));

  for (std::uint64_t k = 0; k < 3; ++k)
    wr.write(ex_.make(0, k));
  const auto last_write = clock_type::now();

  ASSERT_TRUE(run_until(
      io_,
      [&] {
        return rr.find(status_kind::requested_deadline_missed) &&
               wrr.find(status_kind::offered_deadline_missed);
      },
      1s));
  const auto& req = rr.events[*rr.find(status_kind::requested_deadline_missed)];
  const auto& off = wrr.events[*wrr.find(status_kind::offered_deadline_missed)];
  const double req_ms = ms_between(last_write, req.raised_at);
  const double off_ms = ms_between(last_write, off.raised_at);
  const double handled_ms =
      ms_between(last_write, rr.handled_at[*rr.find(status_kind::requested_deadline_missed)]);
  std::printf("[ timing ] deadline 50 ms: requested missed after %.1f ms (handled %.1f ms), "
              "offered missed after %.1f ms\n",
              req_ms, handled_ms, off_ms);
  EXPECT_GE(req_ms, 45.0);
  EXPECT_LT(handled_ms, 200.0);
  EXPECT_GE(off_ms, 45.0);
  EXPECT_LT(off_ms, 200.0);
  EXPECT_EQ(req.entity, rd.get());
  EXPECT_EQ(off.entity, wr.get());
  EXPECT_GE(req.total_count, 1u);
  EXPECT_GE(req.total_count_change, 1);
  EXPECT_NE(req.last_handle, 0u);
  EXPECT_FALSE(rr.on_other_thread);
  EXPECT_FALSE(wrr.on_other_thread);
}

TEST_F(events_test, liveliness_lost_and_changed_follow_the_lease) {
  topic<armada_LeaderState> tp(participant_);
  const auto q = qos{}.reliable().keep_last(1).liveliness_manual_by_topic(100ms);
  writer<armada_LeaderState> wr(pub_, tp, q);
  reader<armada_LeaderState> rd(sub_, tp, q);
  recorder rr, wrr;
  status_listener rl(rd, io_.get_executor(), rr.handler());
  status_listener wl(wr, io_.get_executor(), wrr.handler());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  const auto liveliness_change = [&](std::size_t from, auto pred) -> std::optional<std::size_t> {
    for (auto i = rr.find(status_kind::liveliness_changed, from); i;
         i = rr.find(status_kind::liveliness_changed, *i + 1))
      if (pred(rr.events[*i]))
        return i;
    return std::nullopt;
  };
  const auto became_alive = [](const status_event& e) { return e.current_count_change > 0; };
  const auto became_not_alive = [](const status_event& e) { return e.not_alive_count_change > 0; };

  // The writer is alive from creation; the reader's listener reports that on attach.
  ASSERT_TRUE(run_until(io_, [&] { return liveliness_change(0, became_alive).has_value(); }, 1s));
  EXPECT_EQ(rr.events[*liveliness_change(0, became_alive)].current_count, 1u);

  wr.write(ex_.make(0, 1));
  std::this_thread::sleep_for(50ms);
  wr.assert_liveliness();  // renews the lease without writing
  const auto asserted = clock_type::now();
  std::size_t seen = rr.events.size();
  ASSERT_TRUE(run_until(
      io_,
      [&] {
        return liveliness_change(seen, became_not_alive) && wrr.find(status_kind::liveliness_lost);
      },
      1s));
  const auto& lost_r = rr.events[*liveliness_change(seen, became_not_alive)];
  EXPECT_EQ(lost_r.current_count, 0u);
  EXPECT_EQ(lost_r.not_alive_count, 1u);
  EXPECT_EQ(lost_r.last_handle, wr.instance_handle());
  const auto& lost_w = wrr.events[*wrr.find(status_kind::liveliness_lost)];
  EXPECT_EQ(lost_w.total_count, 1u);
  EXPECT_EQ(lost_w.entity, wr.get());
  const double r_ms = ms_between(asserted, lost_r.raised_at);
  const double w_ms = ms_between(asserted, lost_w.raised_at);
  std::printf("[ timing ] manual-by-topic lease 100 ms: not alive %.1f ms (reader) / lost %.1f ms "
              "(writer) after the last assert\n",
              r_ms, w_ms);
  EXPECT_GE(r_ms, 90.0);  // the assert, not the earlier write, started the lease
  EXPECT_LT(r_ms, 300.0);
  EXPECT_GE(w_ms, 90.0);
  EXPECT_LT(w_ms, 300.0);

  seen = rr.events.size();
  wr.write(ex_.make(0, 2));  // alive again
  ASSERT_TRUE(run_until(io_, [&] { return liveliness_change(seen, became_alive).has_value(); }, 1s));
  EXPECT_EQ(rr.events[*liveliness_change(seen, became_alive)].current_count, 1u);
  EXPECT_FALSE(rr.on_other_thread);
  EXPECT_FALSE(wrr.on_other_thread);
}

TEST_F(events_test, publication_and_subscription_matched) {
  topic<armada_LeaderState> tp(participant_);
  writer<armada_LeaderState> wr(pub_, tp);
  recorder wrr, rr;
  status_listener wl(wr, io_.get_executor(), wrr.handler());
  std::optional<reader<armada_LeaderState>> rd(std::in_place, sub_, tp);
  ASSERT_TRUE(run_until(io_, [&] { return wrr.find(status_kind::publication_matched).has_value(); }, 2s));
  const auto& m = wrr.events[*wrr.find(status_kind::publication_matched)];
  EXPECT_EQ(m.entity, wr.get());
  EXPECT_EQ(m.current_count, 1u);
  EXPECT_EQ(m.current_count_change, 1);
  EXPECT_EQ(m.total_count, 1u);
  EXPECT_EQ(m.last_handle, rd->instance_handle());

  // The reader matched while it was created, before its listener existed: the
  // listener reports that status when attached.
  status_listener rl(*rd, io_.get_executor(), rr.handler());
  ASSERT_TRUE(run_until(io_, [&] { return rr.find(status_kind::subscription_matched).has_value(); }, 2s));
  EXPECT_EQ(rr.events[*rr.find(status_kind::subscription_matched)].current_count, 1u);
  EXPECT_EQ(rr.events[*rr.find(status_kind::subscription_matched)].last_handle, wr.instance_handle());

  const std::size_t seen = wrr.events.size();
  rd.reset();  // deletes the reader first, then its listener detaches quietly
  ASSERT_TRUE(
      run_until(io_, [&] { return wrr.find(status_kind::publication_matched, seen).has_value(); }, 2s));
  const auto& u = wrr.events[*wrr.find(status_kind::publication_matched, seen)];
  EXPECT_EQ(u.current_count, 0u);
  EXPECT_EQ(u.current_count_change, -1);
}

TEST_F(events_test, sample_rejected_by_resource_limits) {
  topic<armada_LeaderState> tp(participant_);
  writer<armada_LeaderState> wr(pub_, tp, qos{}.best_effort());
  reader<armada_LeaderState> rd(sub_, tp, qos{}.best_effort().keep_all().resource_limits(1, -1, -1));
  recorder rr;
  status_listener rl(rd, io_.get_executor(), rr.handler());
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  wr.write(ex_.make(0, 1));
  wr.write(ex_.make(0, 2));
  ASSERT_TRUE(run_until(io_, [&] { return rr.find(status_kind::sample_rejected).has_value(); }, 2s));
  const auto& e = rr.events[*rr.find(status_kind::sample_rejected)];
  EXPECT_EQ(e.total_count, 1u);
  EXPECT_EQ(e.last_reason, DDS_REJECTED_BY_SAMPLES_LIMIT);
}

TEST_F(events_test, incompatible_qos_is_reported_on_both_sides) {
  topic<armada_LeaderState> tp(participant_);
  writer<armada_LeaderState> wr(pub_, tp, qos{}.best_effort());
  recorder wrr, rr;
  status_listener wl(wr, io_.get_executor(), wrr.handler());
  reader<armada_LeaderState> rd(sub_, tp, qos{}.reliable());  // asks for more than offered
  status_listener rl(rd, io_.get_executor(), rr.handler());
  ASSERT_TRUE(run_until(
      io_,
      [&] {
        return wrr.find(status_kind::offered_incompatible_qos) &&
               rr.find(status_kind::requested_incompatible_qos);
      },
      2s));
  EXPECT_EQ(wrr.events[*wrr.find(status_kind::offered_incompatible_qos)].last_policy_id,
            static_cast<std::uint32_t>(DDS_RELIABILITY_QOS_POLICY_ID));
  EXPECT_EQ(rr.events[*rr.find(status_kind::requested_incompatible_qos)].last_policy_id,
            static_cast<std::uint32_t>(DDS_RELIABILITY_QOS_POLICY_ID));
  EXPECT_EQ(wr.matched_count(), 0u);
}

TEST_F(events_test, data_available_is_posted_and_coalesced) {
  topic<armada_LeaderState> tp(participant_);
  const auto q = qos{}.reliable().keep_all();
  writer<armada_LeaderState> wr(pub_, tp, q);
  reader<armada_LeaderState> rd(sub_, tp, q);
  sample_buffer<armada_LeaderState> buf(16);
  std::vector<std::uint64_t> steps;
  int calls = 0;
  bool on_other_thread = false;
  const auto io_thread = std::this_thread::get_id();
  auto strand = boost::asio::make_strand(io_);
  status_listener rl(
      rd, strand, [](const status_event&) {},
      [&] {
        ++calls;
        on_other_thread |= std::this_thread::get_id() != io_thread;
        rd.take(buf);
        for (std::size_t i = 0; i < buf.size(); ++i)
          steps.push_back(buf[i].header.step);
      });
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  for (std::uint64_t k = 0; k < 10; ++k)
    wr.write(ex_.make(0, k));  // no handler runs yet: nobody runs io_
  ASSERT_TRUE(run_until(io_, [&] { return steps.size() == 10; }, 2s));
  EXPECT_EQ(calls, 1);  // ten arrivals, one pending post
  for (std::uint64_t k = 0; k < 10; ++k)
    EXPECT_EQ(steps[k], k);
  EXPECT_FALSE(on_other_thread);

  wr.write(ex_.make(0, 10));
  ASSERT_TRUE(run_until(io_, [&] { return steps.size() == 11; }, 2s));
  EXPECT_EQ(calls, 2);
}

TEST_F(events_test, inline_data_handler_runs_before_the_write_returns) {
  // In one process Cyclone delivers inside dds_write: an inline handler has taken the
  // sample when write returns, and nobody ran the io_context.
  topic<armada_LeaderState> tp(participant_);
  const auto q = qos{}.reliable().keep_all();
  writer<armada_LeaderState> wr(pub_, tp, q);
  reader<armada_LeaderState> rd(sub_, tp, q);
  sample_buffer<armada_LeaderState> buf(4);
  std::vector<std::uint64_t> steps;
  status_listener rl(
      rd, io_.get_executor(), [](const status_event&) {},
      [&] {
        rd.take(buf);
        for (std::size_t i = 0; i < buf.size(); ++i)
          steps.push_back(buf[i].header.step);
      },
      all_statuses, data_delivery::inline_on_cyclone_thread);
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  for (std::uint64_t k = 0; k < 5; ++k) {
    wr.write(ex_.make(0, k));
    ASSERT_EQ(steps.size(), k + 1) << "sample " << k << " was not handled inside write";
    EXPECT_EQ(steps.back(), k);
  }
  EXPECT_NO_THROW(rl.rethrow_data_error());
}

TEST_F(events_test, inline_handler_that_throws_is_stopped_and_its_error_kept) {
  topic<armada_LeaderState> tp(participant_);
  const auto q = qos{}.reliable().keep_all();
  writer<armada_LeaderState> wr(pub_, tp, q);
  reader<armada_LeaderState> rd(sub_, tp, q);
  int calls = 0;
  status_listener rl(
      rd, io_.get_executor(), [](const status_event&) {},
      [&] {
        ++calls;
        throw std::runtime_error("handler failed on sample");
      },
      all_statuses, data_delivery::inline_on_cyclone_thread);
  ASSERT_TRUE(wr.wait_for_matched(1, 5s));
  wr.write(ex_.make(0, 1));  // the exception stays inside the C callback
  wr.write(ex_.make(0, 2));
  EXPECT_EQ(calls, 1);       // no call after the failure
  try {
    rl.rethrow_data_error();
    ADD_FAILURE() << "no exception was kept";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "handler failed on sample");
  }
  sample_buffer<armada_LeaderState> buf(4);
  EXPECT_EQ(rd.take(buf), 2u);  // the samples themselves are untouched
}

TEST_F(events_test, handlers_queued_after_the_listener_is_gone_do_nothing) {
  topic<armada_LeaderState> tp(participant_);
  writer<armada_LeaderState> wr(pub_, tp);
  reader<armada_LeaderState> rd(sub_, tp);
  int calls = 0;
  {
    status_listener rl(
        rd, io_.get_executor(), [](const status_event&) {}, [&] { ++calls; });
    wr.write(ex_.make(0, 1));  // posts a data-available handler, not yet run
  }
  io_.run_for(50ms);
  EXPECT_EQ(calls, 0);
  sample_buffer<armada_LeaderState> buf(2);
  EXPECT_EQ(rd.take(buf), 1u);  // the sample itself is untouched
}

TEST_F(events_test, listener_is_movable_and_keeps_reporting) {
  topic<armada_LeaderState> tp(participant_);
  writer<armada_LeaderState> wr(pub_, tp);
  recorder wrr;
  status_listener first(wr, io_.get_executor(), wrr.handler());
  status_listener moved(std::move(first));
  reader<armada_LeaderState> rd(sub_, tp);
  ASSERT_TRUE(run_until(io_, [&] { return wrr.find(status_kind::publication_matched).has_value(); }, 2s));
}

TEST(status_kind_test, names_and_bits) {
  EXPECT_EQ(to_string(status_kind::liveliness_lost), "liveliness_lost");
  EXPECT_EQ(status_bit(status_kind::publication_matched), DDS_PUBLICATION_MATCHED_STATUS);
  std::uint32_t all = 0;
  for (int k = 0; k <= static_cast<int>(status_kind::subscription_matched); ++k)
    all |= status_bit(static_cast<status_kind>(k));
  EXPECT_EQ(all, all_statuses);
}

}  // namespace
}  // namespace armada::dds
