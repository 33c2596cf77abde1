// armada::live::server against a Beast WebSocket client speaking foxglove.websocket.v1.
// Every test binds port 0 (the OS's pick), so tests can run side by side.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <limits>
#include <random>
#include <thread>

#include "alloc_counter.hpp"
#include "armada/live/server.hpp"
#include "armada/live/snapshot.hpp"
#include "armada/live/stats_json.hpp"
#include "byte_ring.hpp"
#include "ws_client.hpp"

namespace armada::live {
namespace {

using test::ws_client;
using nlohmann::json;
using namespace std::chrono_literals;

constexpr std::uint64_t ms = 1'000'000;

server_config local(double rate_hz = 100) {
  server_config c;
  c.port = 0;
  c.rate_hz = rate_hz;
  return c;
}

std::span<const std::byte> bytes(const std::string& s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

// Connects and reads serverInfo and the advertise messages; returns topic -> channel id.
std::map<std::string, channel_id> greet(ws_client& c, std::size_t channels) {
  auto info = c.next_op("serverInfo");
  EXPECT_TRUE(info) << "no serverInfo";
  std::map<std::string, channel_id> ids;
  while (ids.size() < channels) {
    auto adv = c.next_op("advertise", 2s);
    if (!adv) break;
    for (const auto& ch : (*adv)["channels"]) ids[ch["topic"].get<std::string>()] = ch["id"].get<channel_id>();
  }
  EXPECT_EQ(ids.size(), channels);
  return ids;
}

// Waits (bounded) until the server has processed `n` subscriptions on `id`.
void wait_subscribers(const server& s, channel_id id, std::size_t n) {
  for (int i = 0; i < 500 && s.subscriber_count(id) != n; ++i) std::this_thread::sleep_for(2ms);
  ASSERT_EQ(s.subscriber_count(id), n);
}

std::vector<test::message_data> data_frames(const std::vector<test::frame>& frames) {
  std::vector<test::message_data> out;
  for (const auto& f : frames)
    if (auto d = ws_client::as_data(f)) out.push_back(*d);
  return out;
}

// "a12" (GCC 12 warns falsely about `"a" + std::string`).
std::string tagged(char tag, std::uint64_t k) {
  std::string s(1, tag);
  s += std::to_string(k);
  return s;
}

const client_stats& stats_of(const server_stats& s, std::uint32_t id) {
  for (const auto& c : s.clients)
    if (c.id == id) return c;
  throw std::runtime_error("no client " + std::to_string(id));
}

// A started server with one channel "T" and one client subscribed to it as subscription 1.
struct one_subscriber {
  explicit one_subscriber(double rate_hz) : s(local(rate_hz)), ch(s.add_channel("T", "armada::T", "idl")) {
    s.start();
    c.emplace(s.port());
    greet(*c, 2);
    c->subscribe(1, ch);
    wait_subscribers(s, ch, 1);
  }
  server s;
  channel_id ch;
  std::optional<ws_client> c;
};

// ---- configuration -------------------------------------------------------------------------

TEST(LiveConfig, EachBadFieldIsNamedWithItsValue) {
  auto expect_bad = [](auto change, const std::string& field, const std::string& value) {
    server_config c;
    change(c);
    try {
      validate(c);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("live." + field), std::string::npos) << what;
      EXPECT_NE(what.find(value), std::string::npos) << what;
    }
  };
  expect_bad([](server_config& c) { c.rate_hz = -1; }, "rate_hz", "-1");
  expect_bad([](server_config& c) { c.rate_hz = std::numeric_limits<double>::quiet_NaN(); }, "rate_hz", "nan");
  expect_bad([](server_config& c) { c.address = "localhost:80"; }, "address", "localhost:80");
  expect_bad([](server_config& c) { c.max_queue_bytes_per_client = 100; }, "max_queue_bytes_per_client", "100");
  expect_bad([](server_config& c) { c.max_incoming_message_bytes = 10; }, "max_incoming_message_bytes", "10");
  expect_bad([](server_config& c) { c.name.clear(); }, "name", "''");
  expect_bad([](server_config& c) { c.max_channels = 0; }, "max_channels", "0");
  EXPECT_NO_THROW(validate(server_config{}));
  EXPECT_THROW(server{[] { server_config c; c.rate_hz = -5; return c; }()}, std::invalid_argument);
}

TEST(LiveServer, StartNamesAddressAndOsErrorWhenThePortIsTaken) {
  server a(local());
  a.start();
  server_config c = local();
  c.port = a.port();
  server b(c);
  try {
    b.start();
    FAIL() << "a second server bound the same port";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("127.0.0.1:" + std::to_string(a.port())), std::string::npos) << what;
    EXPECT_NE(what.find("Address already in use"), std::string::npos) << what;
  }
  EXPECT_THROW(a.start(), std::logic_error);
}

TEST(LiveServer, PublishOnAnUnknownChannelThrows) {
  server s(local());
  EXPECT_THROW(s.publish(99, 0, {}), std::out_of_range);
  EXPECT_THROW(s.publish(0, 0, {}), std::out_of_range);
}

// ---- protocol --------------------------------------------------------------------------------

TEST(LiveServer, ServerInfoThenAdvertiseOfEveryChannel) {
  server_config cfg = local();
  cfg.name = "armada-test";
  cfg.metadata["run_id"] = "42";
  server s(cfg);
  const channel_id leader = s.add_channel("LeaderState", "armada::LeaderState", "module armada { };");
  const channel_id snap = s.add_json_channel(std::string(snapshot_topic), std::string(snapshot_schema_name),
                                             std::string(snapshot_json_schema()));
  s.start();
  ASSERT_NE(s.port(), 0);
  ws_client c(s.port());
  EXPECT_EQ(c.subprotocol(), "foxglove.websocket.v1");
  auto first = c.next();
  ASSERT_TRUE(first && first->text);
  const json info = json::parse(first->data);  // the very first message
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "armada-test");
  EXPECT_EQ(info["capabilities"], json::array({"time"}));
  EXPECT_TRUE(info["supportedEncodings"].is_array());
  EXPECT_EQ(info["metadata"]["run_id"], "42");
  EXPECT_EQ(info["metadata"]["rate_hz"], "100");
  EXPECT_TRUE(info["sessionId"].is_string());

  auto adv = c.next_op("advertise");
  ASSERT_TRUE(adv);
  std::map<channel_id, json> by_id;
  for (const auto& ch : (*adv)["channels"]) by_id[ch["id"].get<channel_id>()] = ch;
  ASSERT_EQ(by_id.size(), 3u);  // armada/events, LeaderState, armada/live
  EXPECT_EQ(by_id[leader]["topic"], "LeaderState");
  EXPECT_EQ(by_id[leader]["encoding"], "cdr");
  EXPECT_EQ(by_id[leader]["schemaName"], "armada::LeaderState");
  EXPECT_EQ(by_id[leader]["schema"], "module armada { };");
  EXPECT_EQ(by_id[leader]["schemaEncoding"], "omgidl");
  EXPECT_EQ(by_id[snap]["encoding"], "json");
  EXPECT_EQ(by_id[snap]["schemaEncoding"], "jsonschema");
  EXPECT_EQ(json::parse(by_id[snap]["schema"].get<std::string>())["title"], "armada.live.Snapshot");
  EXPECT_EQ(by_id[1]["topic"], "armada/events");
  EXPECT_EQ(by_id[1]["schemaName"], "foxglove.Log");
}

TEST(LiveServer, SubscribeGivesMessageDataFramesWithTheExactLayoutAndUnsubscribeStopsThem) {
  server s(local(0));
  const channel_id ch = s.add_channel("T", "armada::T", "idl");
  s.start();
  ws_client c(s.port());
  greet(c, 2);
  EXPECT_EQ(s.subscriber_count(ch), 0u);
  c.subscribe(0x01020304u, ch);
  wait_subscribers(s, ch, 1);

  const std::string payload = std::string("\x00\x07\x00\x00", 4) + "hello";
  const std::uint64_t t = 0x1122334455667788ull;
  s.publish(ch, t, bytes(payload));
  auto f = c.next();
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->text);
  const std::string expect = std::string("\x01", 1) + std::string("\x04\x03\x02\x01", 4) +
                             std::string("\x88\x77\x66\x55\x44\x33\x22\x11", 8) + payload;
  EXPECT_EQ(f->data, expect);

  c.unsubscribe(0x01020304u);
  wait_subscribers(s, ch, 0);
  for (int i = 0; i < 10; ++i) s.publish(ch, t + i, bytes(payload));
  EXPECT_TRUE(data_frames(c.drain()).empty());
  const auto st = stats_of(s.stats(), 1);
  EXPECT_EQ(st.data_sent, 1u);
  ASSERT_EQ(st.channels.size(), 1u);
  EXPECT_EQ(st.channels[0].topic, "T");
  EXPECT_EQ(st.channels[0].sent, 1u);
}

TEST(LiveServer, RateLimitDecimatesInLogTime) {
  one_subscriber f(100);
  server& s = f.s;
  const channel_id ch = f.ch;
  ws_client& c = *f.c;
  // 1000 messages over 1 s of log time (a 1 kHz run), published as fast as possible.
  for (std::uint64_t k = 0; k < 1000; ++k) {
    const std::string p = std::to_string(k);
    s.publish(ch, k * ms, bytes(p));
  }
  // A log time before the last forwarded one (a new run) is forwarded at once.
  s.publish(ch, 3 * ms, bytes(std::string("again")));
  const auto got = data_frames(c.drain());
  ASSERT_EQ(got.size(), 101u);
  for (std::size_t i = 0; i < 100; ++i) {
    EXPECT_EQ(got[i].log_time, i * 10 * ms);
    EXPECT_EQ(got[i].payload, std::to_string(i * 10));
    EXPECT_EQ(got[i].subscription, 1u);
  }
  EXPECT_EQ(got[100].payload, "again");
  const auto st = stats_of(s.stats(), 1);
  EXPECT_EQ(st.decimated, 900u);
  EXPECT_EQ(st.dropped_queue_full, 0u);
  ASSERT_EQ(st.channels.size(), 1u);
  EXPECT_EQ(st.channels[0].forwarded, 101u);
  EXPECT_EQ(st.channels[0].decimated, 900u);
}

TEST(LiveServer, TimeFramesCarrySimulatedTimeDecimated) {
  server s(local(100));
  s.start();
  ws_client c(s.port());
  greet(c, 1);
  for (int i = 0; i < 100 && s.client_count() == 0; ++i) std::this_thread::sleep_for(2ms);
  for (std::uint64_t t : {std::uint64_t{0}, 5 * ms, 10 * ms, 19 * ms, 25 * ms}) s.set_time(t);
  std::vector<std::uint64_t> times;
  for (const auto& f : c.drain())
    if (auto t = ws_client::as_time(f)) times.push_back(*t);
  EXPECT_EQ(times, (std::vector<std::uint64_t>{0, 10 * ms, 25 * ms}));
}

TEST(LiveServer, StatusIsBroadcastKeptForLateClientsAndLoggedOnTheEventsChannel) {
  server s(local());
  s.start();
  ws_client a(s.port()), b(s.port());
  const auto ids = greet(a, 1);
  greet(b, 1);
  const channel_id events = ids.at("armada/events");
  a.subscribe(5, events);
  wait_subscribers(s, events, 1);
  s.set_time(2'500'000'000ull);
  s.status(status_level::warning, "follower-2 missed its deadline");
  for (ws_client* c : {&a, &b}) {
    auto st = c->next_op("status");
    ASSERT_TRUE(st);
    EXPECT_EQ((*st)["level"], 1);
    EXPECT_EQ((*st)["message"], "follower-2 missed its deadline");
  }
  // The foxglove.Log message on armada/events, stamped with simulated time.
  std::optional<test::message_data> log;
  for (const auto& f : a.skipped())
    if (auto d = ws_client::as_data(f)) log = d;
  for (int i = 0; i < 5 && !log; ++i)
    if (auto f = a.next(1s))
      if (auto d = ws_client::as_data(*f)) log = d;
  ASSERT_TRUE(log);
  EXPECT_EQ(log->log_time, 2'500'000'000ull);
  const json l = json::parse(log->payload);
  EXPECT_EQ(l["level"], 3);  // WARNING
  EXPECT_EQ(l["message"], "follower-2 missed its deadline");
  EXPECT_EQ(l["timestamp"]["sec"], 2);
  EXPECT_EQ(l["timestamp"]["nsec"], 500'000'000);

  ws_client late(s.port());
  auto st = late.next_op("status");
  ASSERT_TRUE(st);
  EXPECT_EQ((*st)["message"], "follower-2 missed its deadline");
}

TEST(LiveServer, ChannelsAddedAndRemovedWhileConnectedAreAdvertisedAndUnadvertised) {
  server s(local(0));
  s.start();
  ws_client c(s.port());
  greet(c, 1);
  const channel_id late = s.add_channel("Late", "armada::Late", "idl");
  auto adv = c.next_op("advertise");
  ASSERT_TRUE(adv);
  ASSERT_EQ((*adv)["channels"].size(), 1u);
  EXPECT_EQ((*adv)["channels"][0]["id"], late);
  EXPECT_EQ((*adv)["channels"][0]["topic"], "Late");
  c.subscribe(3, late);
  wait_subscribers(s, late, 1);
  s.publish(late, 7, bytes(std::string("x")));
  auto f = c.next();
  ASSERT_TRUE(f);
  ASSERT_TRUE(ws_client::as_data(*f));
  EXPECT_EQ(ws_client::as_data(*f)->payload, "x");

  s.remove_channel(late);
  auto un = c.next_op("unadvertise");
  ASSERT_TRUE(un);
  EXPECT_EQ((*un)["channelIds"], json::array({late}));
  EXPECT_EQ(s.subscriber_count(late), 0u);
  s.publish(late, 8, bytes(std::string("y")));
  EXPECT_TRUE(data_frames(c.drain()).empty());
}

// ---- bad input -------------------------------------------------------------------------------

TEST(LiveServer, MalformedInputIsAnsweredOrDroppedWhileAnotherClientKeepsReceiving) {
  server_config cfg = local(0);
  cfg.max_incoming_message_bytes = 1 << 20;
  server s(cfg);
  const channel_id ch = s.add_channel("T", "armada::T", "idl");
  s.start();
  ws_client bad(s.port()), good(s.port());
  greet(bad, 2);
  greet(good, 2);
  good.subscribe(1, ch);
  bad.subscribe(9, ch);
  wait_subscribers(s, ch, 2);
  std::uint64_t t = 0;
  auto good_still_receives = [&](const std::string& after) {
    const std::string p = "after " + after;
    s.publish(ch, ++t, bytes(p));
    std::optional<test::message_data> d;
    for (int i = 0; i < 10 && !d; ++i) {
      auto f = good.next(2s);
      if (!f) break;
      d = ws_client::as_data(*f);
    }
    ASSERT_TRUE(d) << "the good client got nothing after " << after;
    EXPECT_EQ(d->payload, p);
  };
  auto expect_error = [&](const std::string& sent, const std::string& needle, bool binary = false) {
    if (binary)
      bad.send_binary(sent);
    else
      bad.send_text(sent);
    auto st = bad.next_op("status");
    ASSERT_TRUE(st) << "no status answer to " << sent.substr(0, 60);
    EXPECT_EQ((*st)["level"], 2) << st->dump();
    EXPECT_NE((*st)["message"].get<std::string>().find(needle), std::string::npos) << st->dump();
    good_still_receives(sent.substr(0, 30));
  };
  expect_error("{\"op\": \"subscribe\", ", "invalid JSON");
  expect_error("[1, 2, 3]", "JSON object with a string field \"op\"");
  expect_error(R"({"op": "frobnicate"})", "unknown op \"frobnicate\"");
  expect_error(R"({"op": "subscribe", "subscriptions": [{"id": 2, "channelId": 999}]})", "unknown channel 999");
  expect_error(R"({"op": "subscribe", "subscriptions": [{"id": 9, "channelId": 1}]})", "subscription id 9 is already in use");
  expect_error(R"({"op": "subscribe", "subscriptions": [{"id": 3, "channelId": )" + std::to_string(ch) + "}]}",
               "already subscribed");
  expect_error(R"({"op": "subscribe", "subscriptions": [{"id": -1, "channelId": 1}]})", "unsigned 32-bit");
  expect_error(R"({"op": "subscribe"})", "\"subscriptions\" must be an array");
  expect_error(R"({"op": "getParameters", "parameterNames": []})", "capability \"parameters\"");
  expect_error(R"({"op": "advertise", "channels": []})", "capability \"clientPublish\"");
  expect_error(std::string("\x01\x00\x00\x00\x00zz", 7), "binary client messages", true);
  EXPECT_EQ(stats_of(s.stats(), 1).protocol_errors, 11u);
  EXPECT_TRUE(stats_of(s.stats(), 1).connected);

  // A 10 MB frame: over max_incoming_message_bytes, the client is dropped (close code 1009).
  bad.send_binary(std::string(10u << 20, 'x'), 10s);
  while (bad.next(3s)) {
  }
  EXPECT_TRUE(bad.error()) << "the client that sent 10 MB is still connected";
  good_still_receives("the 10 MB frame");
  for (int i = 0; i < 200 && s.client_count() != 1; ++i) std::this_thread::sleep_for(5ms);
  EXPECT_EQ(s.client_count(), 1u);
  EXPECT_EQ(s.subscriber_count(ch), 1u);
  const auto st = stats_of(s.stats(), 1);
  EXPECT_FALSE(st.connected);
  EXPECT_NE(st.close_reason.find("max_incoming_message_bytes"), std::string::npos) << st.close_reason;
  // ... and the server takes new clients.
  ws_client again(s.port());
  EXPECT_TRUE(again.next_op("serverInfo"));
}

TEST(LiveServer, UpgradeWithoutTheSubprotocolIsRefused) {
  server s(local());
  s.start();
  EXPECT_THROW(ws_client(s.port(), ""), std::runtime_error);
  EXPECT_THROW(ws_client(s.port(), "chat.v2"), std::runtime_error);
  ws_client other_path(s.port(), "chat.v2, foxglove.websocket.v1", "/any/path");
  EXPECT_TRUE(other_path.next_op("serverInfo"));
}

// ---- slow and many clients -------------------------------------------------------------------

TEST(LiveServer, AClientThatNeverReadsNeitherBlocksPublishNorOtherClientsAndItsDropsAreCounted) {
  server_config cfg = local(0);
  cfg.max_queue_bytes_per_client = 256 * 1024;
  server s(cfg);
  const channel_id big = s.add_channel("Big", "armada::Big", "idl");
  const channel_id small = s.add_channel("Small", "armada::Small", "idl");
  s.start();
  ws_client stuck(s.port()), reader(s.port());
  greet(stuck, 3);
  greet(reader, 3);
  stuck.subscribe(1, big);
  reader.subscribe(1, small);
  wait_subscribers(s, big, 1);
  wait_subscribers(s, small, 1);
  // 64 MB for a client that never reads (its socket buffers fill after a few MB).
  const std::string payload(32 * 1024, 'p');
  for (std::uint64_t k = 0; k < 2000; ++k) {
    s.publish(big, k * ms, bytes(payload));
    if (k % 2 == 0) s.publish(small, k * ms, bytes(std::to_string(k)));
  }
  const auto got = data_frames(reader.drain(500ms));
  ASSERT_EQ(got.size(), 1000u);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].payload, std::to_string(2 * i));
  const auto st = s.stats();
  const client_stats& st_stuck = stats_of(st, 1);
  const client_stats& st_reader = stats_of(st, 2);
  EXPECT_GT(st_stuck.dropped_queue_full, 1000u);
  ASSERT_EQ(st_stuck.channels.size(), 1u);
  EXPECT_EQ(st_stuck.channels[0].forwarded + st_stuck.channels[0].dropped_queue_full, 2000u);
  EXPECT_LE(st_stuck.queued_bytes, cfg.max_queue_bytes_per_client);
  EXPECT_TRUE(st_stuck.connected);
  EXPECT_EQ(st_reader.dropped_queue_full, 0u);
  EXPECT_EQ(st_reader.data_sent, 1000u);
  const json j = to_json(st);
  EXPECT_EQ(j["clients"][0]["dropped"]["queue_full"], st_stuck.dropped_queue_full);
  EXPECT_EQ(j["clients"][0]["channels"][0]["topic"], "Big");
}

TEST(LiveServer, EightClientsAtOnceEachReceiveEverythingAtTheConfiguredRate) {
  server s(local(100));
  const channel_id a = s.add_channel("A", "armada::A", "idl");
  const channel_id b = s.add_channel("B", "armada::B", "idl");
  s.start();
  std::vector<std::unique_ptr<ws_client>> clients;
  for (int i = 0; i < 8; ++i) {
    clients.push_back(std::make_unique<ws_client>(s.port()));
    greet(*clients.back(), 3);
    clients.back()->subscribe(10, a);
    clients.back()->subscribe(20, b);
  }
  wait_subscribers(s, a, 8);
  wait_subscribers(s, b, 8);
  std::thread pub([&] {
    for (std::uint64_t k = 0; k < 1000; ++k) {
      s.publish(a, k * ms, bytes(tagged('a', k)));
      s.publish(b, k * ms, bytes(tagged('b', k)));
    }
  });
  pub.join();
  for (auto& c : clients) {
    std::vector<test::message_data> on_a, on_b;
    for (const auto& d : data_frames(c->drain()))
      (d.subscription == 10 ? on_a : on_b).push_back(d);
    ASSERT_EQ(on_a.size(), 100u);
    ASSERT_EQ(on_b.size(), 100u);
    for (std::size_t i = 0; i < 100; ++i) {
      EXPECT_EQ(on_a[i].log_time, i * 10 * ms);
      EXPECT_EQ(on_a[i].payload, tagged('a', i * 10));
      EXPECT_EQ(on_b[i].subscription, 20u);
      EXPECT_EQ(on_b[i].payload, tagged('b', i * 10));
    }
  }
  for (const auto& c : s.stats().clients) {
    EXPECT_EQ(c.data_sent, 200u);
    EXPECT_EQ(c.decimated, 1800u);
    EXPECT_EQ(c.dropped_queue_full, 0u);
  }
}

TEST(LiveServer, PublishWithoutSubscribersDoesNotAllocate) {
  server s(local());
  const channel_id ch = s.add_channel("T", "armada::T", "idl");
  s.start();
  ws_client c(s.port());  // connected, but not subscribed to T
  greet(c, 2);
  const std::string payload(256, 'x');
  s.publish(ch, 0, bytes(payload));
  std::uint64_t allocations;
  {
    armada::test::allocation_counter count;
    for (std::uint64_t k = 0; k < 10000; ++k) s.publish(ch, k * ms, bytes(payload));
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0u);
}

TEST(LiveServer, StopDrainsQueuesThenClosesWithGoingAway) {
  one_subscriber f(0);
  server& s = f.s;
  const channel_id ch = f.ch;
  ws_client& c = *f.c;
  for (std::uint64_t k = 0; k < 50; ++k) s.publish(ch, k, bytes(std::to_string(k)));
  s.stop();
  const auto got = data_frames(c.drain(1s));
  EXPECT_EQ(got.size(), 50u);
  EXPECT_TRUE(c.error());
  EXPECT_EQ(c.close_reason().code, test::websocket::close_code::going_away);
  const auto st = s.stats();
  ASSERT_EQ(st.clients.size(), 1u);
  EXPECT_FALSE(st.clients[0].connected);
  EXPECT_EQ(st.clients[0].data_sent, 50u);
  s.publish(ch, 99, bytes(std::string("after stop")));  // harmless
  s.stop();
}

// ---- HTTP ------------------------------------------------------------------------------------

TEST(LiveServer, GetSlashServesThePageAndAnythingElseIs404) {
  server s(local());
  s.start();
  auto page = test::http_request(s.port(), test::http::verb::get, "/");
  EXPECT_EQ(page.result_int(), 200);
  EXPECT_EQ(page[test::http::field::content_type], "text/html; charset=utf-8");
  EXPECT_EQ(page.body(), std::string(live_page_html()));
  EXPECT_NE(page.body().find("foxglove.websocket.v1"), std::string::npos);
  EXPECT_EQ(test::http_request(s.port(), test::http::verb::get, "/?x=1").result_int(), 200);
  EXPECT_EQ(test::http_request(s.port(), test::http::verb::get, "/x").result_int(), 404);
  EXPECT_EQ(test::http_request(s.port(), test::http::verb::get, "/favicon.ico").result_int(), 404);
  EXPECT_EQ(test::http_request(s.port(), test::http::verb::post, "/").result_int(), 405);
  auto head = test::http_request(s.port(), test::http::verb::head, "/");
  EXPECT_EQ(head.result_int(), 200);
  EXPECT_EQ(head[test::http::field::content_length], std::to_string(live_page_html().size()));
  EXPECT_EQ(s.stats().http_requests, 6u);
}

// ---- pieces ----------------------------------------------------------------------------------

TEST(LiveSnapshot, JsonFollowsTheSchemaAndDoesNotAllocateOnceGrown) {
  const double leader[] = {1.5, -0.25};
  const double x1[] = {1.4999999999999998, -0.2};
  const double x2[] = {std::numeric_limits<double>::quiet_NaN(), 0.1};
  const follower_snapshot f[] = {{1, x1, 0.05}, {2, x2, std::numeric_limits<double>::infinity()}};
  std::string out;
  write_json({1.25, leader, f}, out);
  const json j = json::parse(out);
  EXPECT_EQ(j["t"], 1.25);
  EXPECT_EQ(j["leader"], json::array({1.5, -0.25}));
  ASSERT_EQ(j["followers"].size(), 2u);
  EXPECT_EQ(j["followers"][0]["id"], 1);
  EXPECT_EQ(j["followers"][0]["x"][0].get<double>(), 1.4999999999999998);  // round-trips exactly
  EXPECT_EQ(j["followers"][0]["e_norm"], 0.05);
  EXPECT_TRUE(j["followers"][1]["x"][0].is_null());
  EXPECT_TRUE(j["followers"][1]["e_norm"].is_null());
  const json schema = json::parse(snapshot_json_schema());
  for (const auto& key : schema["required"]) EXPECT_TRUE(j.contains(key.get<std::string>())) << key;
  std::uint64_t allocations;
  {
    armada::test::allocation_counter count;
    for (int i = 0; i < 100; ++i) write_json({1.25 + i, leader, f}, out);
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0u);
}

TEST(LiveByteRing, RandomReservePopAgreesWithAQueueModel) {
  // The model: records contiguous in [0, cap), in order; a new one goes after the newest,
  // or, when it does not fit there and the data has not wrapped yet, at 0 if it fits before
  // the oldest. Every reserve must succeed exactly when the model says, at the model's
  // offset (relative to where a reserve on an empty ring lands), with the bytes it holds.
  std::mt19937 rng(12345);
  for (std::size_t cap : {64u, 100u, 1000u}) {
    detail::byte_ring r(cap);
    struct rec {
      std::size_t off;
      std::vector<std::byte> bytes;
    };
    std::deque<rec> model;
    std::byte* base = nullptr;  // the ring's offset 0 (where a reserve on an empty ring lands)
    std::uint8_t next = 0;
    int wraps = 0, refusals = 0;
    for (int step = 0; step < 20000; ++step) {
      if (rng() % 3 != 0) {
        const std::size_t n = 1 + rng() % (cap / 3);
        std::optional<std::size_t> at;  // where the model puts it (none: refused)
        if (model.empty()) {
          at = 0;
        } else {
          const std::size_t end = model.back().off + model.back().bytes.size(), first = model.front().off;
          const bool wrapped = model.back().off < first;
          if (!wrapped && cap - end >= n) at = end;
          else if (!wrapped && first >= n) at = 0, ++wraps;
          else if (wrapped && first - end >= n) at = end;
        }
        std::byte* p = r.reserve(n);
        ASSERT_EQ(p != nullptr, at.has_value()) << "step " << step << ": reserve(" << n << ") of " << cap << " bytes "
                                                << (at ? "refused where it fits" : "granted where it does not fit");
        if (!p) {
          ++refusals;
          continue;
        }
        if (model.empty()) base = p;
        ASSERT_EQ(p, base + *at) << "step " << step << ": reserve(" << n << ") at the wrong place";
        std::vector<std::byte> bytes(n);
        for (auto& b : bytes) b = std::byte{next++};
        std::memcpy(p, bytes.data(), n);
        model.push_back({*at, std::move(bytes)});
      } else if (!model.empty()) {
        const rec& front = model.front();
        ASSERT_EQ(r.front(), base + front.off) << "step " << step;
        EXPECT_EQ(std::memcmp(r.front(), front.bytes.data(), front.bytes.size()), 0) << "step " << step;
        r.pop(front.bytes.size());
        model.pop_front();
      }
      EXPECT_LE(r.used(), cap);
      EXPECT_EQ(r.empty(), model.empty());
    }
    EXPECT_GT(wraps, 100) << "the run must wrap the ring (capacity " << cap << ")";
    EXPECT_GT(refusals, 100) << "and fill it (capacity " << cap << ")";
  }
}

}  // namespace
}  // namespace armada::live
