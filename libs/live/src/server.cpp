#include "armada/live/server.hpp"

#include <boost/asio/post.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <stdexcept>

#include "client.hpp"
#include "foxglove.hpp"
#include "http_session.hpp"
#include "server_impl.hpp"

// The server: its channels, its clients and its thread. The wire details are in
// foxglove.cpp, one WebSocket client's session in client.cpp, the page's HTTP in
// http_session.cpp.

namespace armada::live {

using json = nlohmann::json;
using namespace detail;

// ---- server::impl ----------------------------------------------------------------------------

channel_id server::impl::add(const channel_spec& spec) {
  if (spec.topic.empty()) throw std::invalid_argument("live: add_channel: the topic is empty");
  if (spec.encoding != "cdr" && spec.encoding != "json")
    throw std::invalid_argument(fmt::format("live: add_channel({}): encoding must be \"cdr\" or \"json\" (got '{}')",
                                            spec.topic, spec.encoding));
  channel_id id;
  {
    std::lock_guard lk(add_mutex);
    const std::size_t n = channel_count.load();
    if (n >= cfg.max_channels)
      throw std::length_error(fmt::format("live: add_channel({}): live.max_channels ({}) reached", spec.topic,
                                          cfg.max_channels));
    channels[n].spec = spec;
    channel_count.store(n + 1, std::memory_order_release);
    id = static_cast<channel_id>(n + 1);
  }
  asio::post(ioc, [this] { advertise_new_channels(); });
  return id;
}

void server::impl::advertise_new_channels() {
  const std::size_t n = channel_count.load(std::memory_order_acquire);
  std::lock_guard lk(clients_mutex);
  for (const auto& c : live) c->advertise_upto(n);
}

void server::impl::unadvertise(channel_id id) {
  channel_slot& slot = channels[id - 1];
  std::vector<subscriber> gone;
  {
    std::lock_guard lk(slot.m);
    gone.swap(slot.subs);
    slot.subscribers.store(0, std::memory_order_release);
  }
  std::lock_guard lk(clients_mutex);
  for (const auto& c : live) c->channel_removed(id);
}

std::string server::impl::server_info_text() const {
  json meta = json::object();
  for (const auto& [k, v] : cfg.metadata) meta[k] = v;
  meta["rate_hz"] = fmt::format("{}", cfg.rate_hz);
  return json{{"op", "serverInfo"},
              {"name", cfg.name},
              {"capabilities", {"time"}},
              {"supportedEncodings", json::array()},
              {"metadata", meta},
              {"sessionId", session_id}}
      .dump();
}

void server::impl::do_accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (ec != asio::error::operation_aborted) {
        logger().warn("live: accept failed: {}", ec.message());
        if (!stopping.load()) do_accept();
      }
      return;
    }
    if (stopping.load()) return;
    auto s = std::make_shared<http_session>(*this, std::move(socket));
    std::erase_if(http_sessions, [](const std::weak_ptr<http_session>& w) { return w.expired(); });
    http_sessions.push_back(s);
    s->run();
    do_accept();
  });
}

void server::impl::accept_websocket(beast::tcp_stream stream, http::request<http::string_body> req) {
  beast::error_code ec;
  const auto ep = stream.socket().remote_endpoint(ec);
  std::string remote = ec ? std::string("?") : endpoint_text(ep);
  if (stopping.load()) return;
  auto c = std::make_shared<client>(*this, std::move(stream), std::move(remote));
  c->start(std::move(req));
}

void server::impl::register_client(const std::shared_ptr<client>& c) {
  std::lock_guard lk(clients_mutex);
  c->set_id(next_client_id++);
  c->registered_ = true;
  live.push_back(c);
  connected.fetch_add(1);
  logger().info("live: client {} connected from {}", c->id(), c->remote());
  c->greet(status_history);
}

void server::impl::retire(client& c) {
  std::lock_guard lk(clients_mutex);
  auto it = std::find_if(live.begin(), live.end(), [&](const auto& p) { return p.get() == &c; });
  if (it == live.end()) return;
  finished.push_back(c.snapshot());
  connected.fetch_sub(1);
  live.erase(it);
  if (stopping.load() && live.empty() && stop_timer) stop_timer->cancel();
}

void server::impl::begin_shutdown() {
  beast::error_code ignored;
  acceptor.close(ignored);
  for (const auto& w : http_sessions)
    if (auto s = w.lock()) s->close();
  http_sessions.clear();
  std::vector<std::shared_ptr<client>> clients;
  {
    std::lock_guard lk(clients_mutex);
    clients = live;
  }
  for (const auto& c : clients) c->close("server stopped", websocket::close_code::going_away, true);
  work.reset();
  bool empty;
  {
    std::lock_guard lk(clients_mutex);
    empty = live.empty();
  }
  if (empty) return;
  stop_timer.emplace(ioc, std::chrono::seconds(1));
  stop_timer->async_wait([this](beast::error_code ec) {
    if (ec) return;  // cancelled: every client closed in time
    std::vector<std::shared_ptr<client>> rest;
    {
      std::lock_guard lk(clients_mutex);
      rest = live;
    }
    for (const auto& c : rest) c->force_close();
    ioc.stop();
  });
}

// ---- server ----------------------------------------------------------------------------------

server::server(server_config c) : p_(std::make_unique<impl>(std::move(c))) {
  if (p_->cfg.event_log_channel) {
    channel_spec events;
    events.topic = events_topic;
    events.schema_name = events_schema_name;
    events.schema = events_json_schema;
    events.encoding = "json";
    events.schema_encoding = "jsonschema";
    events.rate_limited = false;  // rare, and each one matters
    p_->events_channel = p_->add(events);
  }
}

server::~server() { stop(); }

void server::start() {
  impl& p = *p_;
  std::lock_guard lk(p.lifecycle);
  if (p.started) throw std::logic_error("live: server::start() called twice");
  beast::error_code ec;
  const auto addr = asio::ip::make_address(p.cfg.address, ec);
  if (ec) throw std::runtime_error(fmt::format("live: bad address '{}': {}", p.cfg.address, ec.message()));
  const tcp::endpoint ep(addr, p.cfg.port);
  const std::string where = addr.is_v6() ? fmt::format("[{}]:{}", p.cfg.address, p.cfg.port)
                                          : fmt::format("{}:{}", p.cfg.address, p.cfg.port);
  auto fail = [&](const char* what) {
    beast::error_code ignored;
    p.acceptor.close(ignored);
    throw std::runtime_error(fmt::format("live: cannot listen on {}: {} ({})", where, ec.message(), what));
  };
  p.acceptor.open(ep.protocol(), ec);
  if (ec) fail("socket");
  p.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (ec) fail("setsockopt");
  p.acceptor.bind(ep, ec);
  if (ec) fail("bind");
  p.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) fail("listen");
  p.bound_port.store(p.acceptor.local_endpoint().port());
  p.started = true;
  p.work.emplace(p.ioc.get_executor());
  p.do_accept();
  p.thread = std::thread([&p] {
    for (;;) {
      try {
        p.ioc.run();
        return;
      } catch (const std::exception& e) {
        logger().error("live: server thread: {}", e.what());
      }
    }
  });
  logger().info("live: Foxglove WebSocket and the live page on {}",
                endpoint_text(tcp::endpoint(addr, p.bound_port.load())));
}

std::uint16_t server::port() const noexcept { return p_->bound_port.load(); }

void server::stop() noexcept {
  impl& p = *p_;
  std::lock_guard lk(p.lifecycle);
  if (!p.started || p.stopped) {
    p.stopped = true;
    return;
  }
  p.stopped = true;
  p.stopping.store(true);
  try {
    asio::post(p.ioc, [&p] { p.begin_shutdown(); });
    p.thread.join();
    // Clients the deadline cut short keep their final counters.
    std::lock_guard ck(p.clients_mutex);
    for (const auto& c : p.live) p.finished.push_back(c->snapshot());
    p.live.clear();
    p.connected.store(0);
    for (auto& c : p.finished) c.connected = false;
  } catch (const std::exception& e) {
    logger().error("live: stop: {}", e.what());
  }
}

channel_id server::add_channel(const channel_spec& spec) { return p_->add(spec); }

channel_id server::add_channel(std::string topic, std::string schema_name, std::string schema_text,
                               std::string encoding, std::string schema_encoding) {
  channel_spec s;
  s.topic = std::move(topic);
  s.schema_name = std::move(schema_name);
  s.schema = std::move(schema_text);
  s.encoding = std::move(encoding);
  s.schema_encoding = std::move(schema_encoding);
  return p_->add(s);
}

channel_id server::add_json_channel(std::string topic, std::string schema_name, std::string json_schema) {
  return add_channel(std::move(topic), std::move(schema_name), std::move(json_schema), "json", "jsonschema");
}

void server::remove_channel(channel_id id) {
  impl& p = *p_;
  if (id == 0 || id > p.channel_count.load(std::memory_order_acquire)) return;
  if (p.channels[id - 1].removed.exchange(true)) return;
  asio::post(p.ioc, [&p, id] { p.unadvertise(id); });
}

void server::publish(channel_id id, std::uint64_t log_time_ns, std::span<const std::byte> payload) {
  impl& p = *p_;
  const std::size_t n = p.channel_count.load(std::memory_order_acquire);
  if (id == 0 || id > n)
    throw std::out_of_range(fmt::format("live: publish on unknown channel {} (channels 1..{})", id, n));
  channel_slot& ch = p.channels[id - 1];
  if (ch.subscribers.load(std::memory_order_acquire) == 0) return;
  const bool limited = ch.spec.rate_limited && p.period_ns != 0;
  std::lock_guard lk(ch.m);
  for (subscriber& s : ch.subs) {
    const bool due = !limited || !s.any || log_time_ns < s.last_ns || log_time_ns - s.last_ns >= p.period_ns;
    if (!due) {
      s.c->count_decimated(id - 1);
      continue;
    }
    s.any = true;
    s.last_ns = log_time_ns;
    s.c->offer_data(id - 1, s.subscription, log_time_ns, payload);
  }
}

void server::set_time(std::uint64_t time_ns) {
  impl& p = *p_;
  p.time_now.store(time_ns, std::memory_order_relaxed);
  if (p.connected.load(std::memory_order_relaxed) == 0) return;
  {
    std::lock_guard lk(p.time_mutex);
    if (p.period_ns != 0 && p.time_sent && time_ns >= p.time_last_sent && time_ns - p.time_last_sent < p.period_ns)
      return;
    p.time_sent = true;
    p.time_last_sent = time_ns;
  }
  std::array<std::byte, 9> frame{};
  frame[0] = op_time;
  put_u64(frame.data() + 1, time_ns);
  std::lock_guard lk(p.clients_mutex);
  for (const auto& c : p.live) c->offer_time(frame);
}

void server::status(status_level level, std::string_view message) {
  impl& p = *p_;
  // The event log message first, so that a client that stops at a status has both.
  if (p.events_channel != 0 && subscriber_count(p.events_channel) != 0) {
    const std::uint64_t t = p.time_now.load(std::memory_order_relaxed);
    const int log_level = level == status_level::info ? 2 : level == status_level::warning ? 3 : 4;
    const std::string log = json{{"timestamp", {{"sec", t / 1'000'000'000u}, {"nsec", t % 1'000'000'000u}}},
                                 {"level", log_level},
                                 {"message", message},
                                 {"name", p.cfg.name},
                                 {"file", ""},
                                 {"line", 0}}
                                .dump();
    publish(p.events_channel, t, bytes_of(log));
  }
  const std::string text = status_text(level, message);
  std::lock_guard lk(p.clients_mutex);
  if (p.cfg.status_history > 0) {
    p.status_history.push_back(text);
    while (p.status_history.size() > p.cfg.status_history) p.status_history.pop_front();
  }
  for (const auto& c : p.live) c->offer_status(text);
}

std::size_t server::subscriber_count(channel_id id) const noexcept {
  const impl& p = *p_;
  if (id == 0 || id > p.channel_count.load(std::memory_order_acquire)) return 0;
  return p.channels[id - 1].subscribers.load(std::memory_order_acquire);
}

std::size_t server::client_count() const noexcept { return p_->connected.load(); }

std::vector<std::pair<channel_id, channel_spec>> server::channels() const {
  const impl& p = *p_;
  std::vector<std::pair<channel_id, channel_spec>> out;
  const std::size_t n = p.channel_count.load(std::memory_order_acquire);
  for (std::size_t i = 0; i < n; ++i) out.emplace_back(static_cast<channel_id>(i + 1), p.channels[i].spec);
  return out;
}

server_stats server::stats() const {
  const impl& p = *p_;
  server_stats s;
  s.address = p.cfg.address;
  s.port = p.bound_port.load();
  s.rate_hz = p.cfg.rate_hz;
  s.http_requests = p.http_requests.load();
  std::lock_guard lk(p.clients_mutex);
  s.clients = p.finished;
  for (const auto& c : p.live) s.clients.push_back(c->snapshot());
  std::sort(s.clients.begin(), s.clients.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  return s;
}

const server_config& server::config() const noexcept { return p_->cfg; }

}  // namespace armada::live
