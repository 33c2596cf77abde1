#include "armada/live/server.hpp"

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include "byte_ring.hpp"

namespace armada::live {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using json = nlohmann::json;

namespace {

constexpr std::string_view subprotocol = "foxglove.websocket.v1";
constexpr std::byte op_message_data{0x01};
constexpr std::byte op_time{0x02};
constexpr std::size_t advertise_batch_bytes = 64 * 1024;

spdlog::logger& logger() {
  static const std::shared_ptr<spdlog::logger> instance = [] {
    if (auto registered = spdlog::get("armada.live")) return registered;
    const auto& sinks = spdlog::default_logger()->sinks();
    return std::make_shared<spdlog::logger>("armada.live", sinks.begin(), sinks.end());
  }();
  return *instance;
}

void put_u32(std::byte* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}
void put_u64(std::byte* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}

// Beast 1.74 takes boost::string_view.
beast::string_view bsv(std::string_view s) noexcept { return {s.data(), s.size()}; }

std::span<const std::byte> bytes_of(std::string_view s) noexcept {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

// What a queued record is; decides the WebSocket frame type and which counter it feeds.
enum class record_kind : std::uint8_t { text, data, time };

// Header of each record in a client's queue (the frame's bytes follow it).
struct record_header {
  std::uint32_t size;        // frame bytes after this header
  record_kind kind;
  std::uint8_t pad[3];
  std::uint32_t channel;     // channel index + 1 for data, else 0
};

std::string endpoint_text(const tcp::endpoint& e) {
  const auto a = e.address();
  return a.is_v6() ? fmt::format("[{}]:{}", a.to_string(), e.port()) : fmt::format("{}:{}", a.to_string(), e.port());
}

bool offers_subprotocol(std::string_view header) {
  while (!header.empty()) {
    const auto comma = header.find(',');
    std::string_view token = header.substr(0, comma);
    while (!token.empty() && (token.front() == ' ' || token.front() == '\t')) token.remove_prefix(1);
    while (!token.empty() && (token.back() == ' ' || token.back() == '\t')) token.remove_suffix(1);
    if (token == subprotocol) return true;
    if (comma == std::string_view::npos) break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

std::string channel_json_text(channel_id id, const channel_spec& s) {
  return json{{"id", id},
              {"topic", s.topic},
              {"encoding", s.encoding},
              {"schemaName", s.schema_name},
              {"schema", s.schema},
              {"schemaEncoding", s.schema_encoding}}
      .dump();
}

std::string status_text(status_level level, std::string_view message) {
  return json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump();
}

// The foxglove.Log JSON Schema of the event log channel (timestamp, level 0..5, message,
// name, file, line).
constexpr std::string_view events_json_schema = R"schema({
  "title": "foxglove.Log",
  "description": "A log message (armada: a status message of the live server)",
  "type": "object",
  "properties": {
    "timestamp": {"type": "object", "title": "time", "description": "simulated time of the event",
                  "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}},
    "level": {"type": "integer", "description": "0 UNKNOWN, 1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL",
              "oneOf": [{"title": "UNKNOWN", "const": 0}, {"title": "DEBUG", "const": 1}, {"title": "INFO", "const": 2},
                        {"title": "WARNING", "const": 3}, {"title": "ERROR", "const": 4}, {"title": "FATAL", "const": 5}]},
    "message": {"type": "string"},
    "name": {"type": "string", "description": "who reported it"},
    "file": {"type": "string"},
    "line": {"type": "integer", "minimum": 0}
  }
})schema";

}  // namespace

class client;
class http_session;

// Per client and channel counters. Each has one writer at a time: forwarded, decimated and
// dropped are written by publish() under the channel's mutex, sent by the server thread. So
// an increment is a relaxed load and store (no locked instruction on the publishing path);
// stats() reads them from any thread.
struct channel_counters {
  std::atomic<std::uint64_t> forwarded{0}, sent{0}, decimated{0}, dropped{0};
  std::atomic<bool> used{false};
};

inline void bump(std::atomic<std::uint64_t>& c, std::uint64_t n = 1) noexcept {
  c.store(c.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
}

struct subscriber {
  std::shared_ptr<client> c;
  std::uint32_t subscription = 0;
  std::uint64_t last_ns = 0;  // log time of the last message forwarded on this subscription
  bool any = false;           // something was forwarded yet
};

struct channel_slot {
  channel_spec spec;
  std::atomic<bool> removed{false};
  std::atomic<std::uint32_t> subscribers{0};  // publish() reads only this when nobody listens
  std::mutex m;                               // guards subs
  std::vector<subscriber> subs;
};

struct server::impl {
  // Declared first, destroyed last: handlers still queued in it own client objects, whose
  // sockets must go before the context does.
  asio::io_context ioc{1};

  server_config cfg;
  std::uint64_t period_ns = 0;  // 0: no rate limit
  std::unique_ptr<channel_slot[]> channels;
  std::atomic<std::size_t> channel_count{0};
  std::mutex add_mutex;  // add_channel()/remove_channel() among themselves
  channel_id events_channel = 0;

  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work;
  tcp::acceptor acceptor{ioc};
  std::thread thread;
  std::atomic<std::uint16_t> bound_port{0};
  std::mutex lifecycle;
  bool started = false, stopped = false;
  std::atomic<bool> stopping{false};
  std::optional<asio::steady_timer> stop_timer;
  std::string session_id;

  // Clients: live ones (shared with their handlers) and the final counters of those gone.
  mutable std::mutex clients_mutex;
  std::vector<std::shared_ptr<client>> live;
  std::vector<client_stats> finished;
  std::uint32_t next_client_id = 1;
  std::atomic<std::size_t> connected{0};
  std::deque<std::string> status_history;  // under clients_mutex

  std::mutex time_mutex;
  bool time_sent = false;
  std::uint64_t time_last_sent = 0;
  std::atomic<std::uint64_t> time_now{0};

  std::atomic<std::uint64_t> http_requests{0};
  std::vector<std::weak_ptr<http_session>> http_sessions;  // server thread only

  explicit impl(server_config c) : cfg(std::move(c)) {
    validate(cfg);
    if (cfg.rate_hz > 0) period_ns = static_cast<std::uint64_t>(std::llround(1e9 / cfg.rate_hz));
    channels = std::make_unique<channel_slot[]>(cfg.max_channels);
    session_id = std::to_string(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count());
  }

  channel_id add(const channel_spec& spec);
  void do_accept();
  void accept_websocket(beast::tcp_stream stream, http::request<http::string_body> req);
  void register_client(const std::shared_ptr<client>& c);
  void retire(client& c);
  void begin_shutdown();
  void advertise_new_channels();
  void unadvertise(channel_id id);
  std::string server_info_text() const;
};

// One WebSocket client. Shared between the server's list, the channels it subscribes to and
// its own pending handlers (the usual Asio session lifetime). Its queue and flags are guarded
// by m_; everything else runs on the server thread only.
class client : public std::enable_shared_from_this<client> {
public:
  client(server::impl& srv, beast::tcp_stream stream, std::string remote)
      : srv_(srv),
        ws_(std::move(stream)),
        remote_(std::move(remote)),
        ring_(srv.cfg.max_queue_bytes_per_client),
        counters_(std::make_unique<channel_counters[]>(srv.cfg.max_channels)) {}

  void start(http::request<http::string_body> req) {
    ws_.set_option(websocket::stream_base::timeout{std::chrono::seconds(30), std::chrono::seconds(60), true});
    ws_.set_option(websocket::stream_base::decorator([name = srv_.cfg.name](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, bsv(subprotocol));
      res.set(http::field::server, name);
    }));
    ws_.read_message_max(srv_.cfg.max_incoming_message_bytes);
    ws_.auto_fragment(false);
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  // ---- any thread -------------------------------------------------------------------------
  // Queues a data frame (rate limit already passed); counts it.
  void offer_data(std::size_t channel_index, std::uint32_t subscription, std::uint64_t log_time,
                  std::span<const std::byte> payload) {
    std::byte head[13];
    head[0] = op_message_data;
    put_u32(head + 1, subscription);
    put_u64(head + 5, log_time);
    channel_counters& cc = counters_[channel_index];
    if (enqueue(record_kind::data, static_cast<std::uint32_t>(channel_index + 1), head, payload, false))
      bump(cc.forwarded);
    else
      bump(cc.dropped);
  }
  void count_decimated(std::size_t channel_index) noexcept { bump(counters_[channel_index].decimated); }
  void offer_time(std::span<const std::byte, 9> frame) {
    if (!enqueue(record_kind::time, 0, frame, {}, false)) dropped_time_.fetch_add(1, std::memory_order_relaxed);
  }
  void offer_status(std::string_view text) {
    if (!enqueue(record_kind::text, 0, bytes_of(text), {}, false)) dropped_status_.fetch_add(1, std::memory_order_relaxed);
  }

  client_stats snapshot() const {
    client_stats s;
    s.id = id_;
    s.remote = remote_;
    {
      std::lock_guard lk(m_);
      s.connected = !closing_;
      s.close_reason = close_reason_;
      s.queued_bytes = ring_.used();
    }
    s.messages_sent = messages_sent_.load();
    s.bytes_sent = bytes_sent_.load();
    s.data_sent = data_sent_.load();
    s.dropped_time = dropped_time_.load();
    s.dropped_status = dropped_status_.load();
    s.protocol_errors = protocol_errors_.load();
    const std::size_t n = srv_.channel_count.load(std::memory_order_acquire);
    for (std::size_t i = 0; i < n; ++i) {
      const channel_counters& c = counters_[i];
      if (!c.used.load()) continue;
      s.decimated += c.decimated.load();
      s.dropped_queue_full += c.dropped.load();
      s.channels.push_back({static_cast<channel_id>(i + 1), srv_.channels[i].spec.topic, c.forwarded.load(),
                            c.sent.load(), c.decimated.load(), c.dropped.load()});
    }
    return s;
  }

  // ---- server thread ----------------------------------------------------------------------
  void set_id(std::uint32_t id) noexcept { id_ = id; }
  [[nodiscard]] std::uint32_t id() const noexcept { return id_; }
  [[nodiscard]] const std::string& remote() const noexcept { return remote_; }

  // Sends advertise for channels [advertised_, n) that still exist.
  void advertise_upto(std::size_t n) {
    std::string batch;
    auto flush = [&] {
      if (batch.empty()) return;
      send_control(R"({"op":"advertise","channels":[)" + batch + "]}");
      batch.clear();
    };
    for (std::size_t i = advertised_; i < n; ++i) {
      if (srv_.channels[i].removed.load()) continue;
      std::string ch = channel_json_text(static_cast<channel_id>(i + 1), srv_.channels[i].spec);
      if (!batch.empty() && batch.size() + ch.size() > advertise_batch_bytes) flush();
      if (!batch.empty()) batch += ',';
      batch += ch;
    }
    flush();
    advertised_ = std::max(advertised_, n);
  }
  void channel_removed(channel_id id) {
    const std::size_t idx = id - 1;
    if (auto s = by_channel_.find(idx); s != by_channel_.end()) {
      subscriptions_.erase(s->second);
      by_channel_.erase(s);
    }
    if (idx < advertised_) send_control(json{{"op", "unadvertise"}, {"channelIds", {id}}}.dump());
  }

  // Ends the session: no more data is queued; with `drain`, what is queued is still sent
  // before the close frame.
  void close(std::string reason, websocket::close_code code, bool drain) {
    {
      std::lock_guard lk(m_);
      if (closing_) return;
      closing_ = true;
      drain_ = drain;
      close_code_ = code;
      close_reason_ = std::move(reason);
    }
    logger().info("live: client {} ({}) disconnects: {}", id_, remote_, close_reason_);
    detach();
    if (drain)
      do_write();
    else
      shutdown_socket();
  }
  void force_close() {
    close("server stopped", websocket::close_code::going_away, false);
    shutdown_socket();
  }

private:
  bool enqueue(record_kind kind, std::uint32_t channel, std::span<const std::byte> a, std::span<const std::byte> b,
               bool must) {
    bool post = false, fit = false;
    {
      std::lock_guard lk(m_);
      if (closing_) return false;
      const std::size_t n = sizeof(record_header) + a.size() + b.size();
      if (std::byte* dst = ring_.reserve(n)) {
        const record_header h{static_cast<std::uint32_t>(a.size() + b.size()), kind, {}, channel};
        std::memcpy(dst, &h, sizeof h);
        if (!a.empty()) std::memcpy(dst + sizeof h, a.data(), a.size());
        if (!b.empty()) std::memcpy(dst + sizeof h + a.size(), b.data(), b.size());
        fit = true;
      } else if (must) {
        overflow_ = true;
      }
      if ((fit || must) && !writing_ && !kick_pending_) {
        kick_pending_ = true;
        post = true;
      }
    }
    if (post) asio::post(srv_.ioc, [self = shared_from_this()] { self->on_kick(); });
    return fit;
  }

  void send_control(std::string_view text) { enqueue(record_kind::text, 0, bytes_of(text), {}, true); }
  void send_error(std::string_view message) {
    protocol_errors_.fetch_add(1, std::memory_order_relaxed);
    logger().debug("live: client {} ({}): {}", id_, remote_, message);
    send_control(status_text(status_level::error, message));
  }
  void send_warning(std::string_view message) { send_control(status_text(status_level::warning, message)); }

  void on_kick() {
    bool overflow;
    {
      std::lock_guard lk(m_);
      kick_pending_ = false;
      overflow = overflow_;
    }
    if (overflow)
      close(fmt::format("a control message did not fit in its queue (max_queue_bytes_per_client {})",
                        srv_.cfg.max_queue_bytes_per_client),
            websocket::close_code::try_again_later, false);
    else
      do_write();
  }

  void do_write() {
    const std::byte* rec = nullptr;
    record_header h{};
    bool start_close = false;
    {
      std::lock_guard lk(m_);
      if (writing_ || close_started_ || !accepted_) return;
      if (closing_ && !drain_) return;
      rec = ring_.front();
      if (rec == nullptr) {
        if (!closing_) return;
        close_started_ = start_close = true;
      } else {
        std::memcpy(&h, rec, sizeof h);
        writing_ = true;
      }
    }
    auto self = shared_from_this();
    if (start_close) {
      ws_.async_close(websocket::close_reason(close_code_), [self](beast::error_code) { self->shutdown_socket(); });
      return;
    }
    ws_.binary(h.kind != record_kind::text);
    ws_.async_write(asio::buffer(rec + sizeof h, h.size),
                    [self, h](beast::error_code ec, std::size_t n) { self->on_write(ec, n, h); });
  }

  void on_write(beast::error_code ec, std::size_t n, record_header h) {
    {
      std::lock_guard lk(m_);
      ring_.pop(sizeof h + h.size);
      writing_ = false;
    }
    if (ec) {
      close(fmt::format("write failed: {}", ec.message()), websocket::close_code::abnormal, false);
      check_done();
      return;
    }
    bump(messages_sent_);
    bump(bytes_sent_, n);
    if (h.kind == record_kind::data) {
      bump(data_sent_);
      bump(counters_[h.channel - 1].sent);
    }
    do_write();
    check_done();
  }

  void on_accept(beast::error_code ec) {
    if (ec) {
      logger().info("live: WebSocket handshake with {} failed: {}", remote_, ec.message());
      read_done_ = true;
      shutdown_socket();
      return;
    }
    if (srv_.stopping.load()) {
      shutdown_socket();
      return;
    }
    srv_.register_client(shared_from_this());
    do_read();
  }

  // Called by the server right after registration (server info, advertise, history).
  friend struct server::impl;
  void greet(const std::deque<std::string>& history) {
    {
      std::lock_guard lk(m_);
      accepted_ = true;
    }
    send_control(srv_.server_info_text());
    const std::size_t n = srv_.channel_count.load(std::memory_order_acquire);
    std::size_t live_channels = 0;
    for (std::size_t i = 0; i < n; ++i) live_channels += srv_.channels[i].removed.load() ? 0 : 1;
    if (live_channels == 0) {
      send_control(R"({"op":"advertise","channels":[]})");
      advertised_ = n;
    } else {
      advertise_upto(n);
    }
    for (const std::string& s : history) send_control(s);
  }

  void do_read() {
    ws_.async_read(read_buf_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) {
      read_done_ = true;
      std::string why;
      if (ec == websocket::error::closed)
        why = fmt::format("closed by the client (code {})", static_cast<int>(ws_.reason().code));
      else if (ec == websocket::error::message_too_big)
        why = fmt::format("message over max_incoming_message_bytes ({} bytes): closed with code 1009",
                          srv_.cfg.max_incoming_message_bytes);
      else if (ec == beast::error::timeout)
        why = "timed out (no data and no pong for 60 s)";
      else
        why = fmt::format("connection lost: {}", ec.message());
      if (ec == websocket::error::message_too_big) protocol_errors_.fetch_add(1, std::memory_order_relaxed);
      close(why, websocket::close_code::abnormal, false);
      check_done();
      return;
    }
    if (ws_.got_text()) {
      const auto d = read_buf_.cdata();
      handle_text(std::string_view(static_cast<const char*>(d.data()), d.size()));
    } else {
      send_error("binary client messages (client publishing, service calls) are not supported: "
                 "this server offers only the capability \"time\"");
    }
    read_buf_.consume(read_buf_.size());
    bool closing;
    {
      std::lock_guard lk(m_);
      closing = closing_;
    }
    if (!closing || drain_) do_read();
  }

  void handle_text(std::string_view text) {
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) {
      send_error(fmt::format("invalid JSON ({} bytes): {}", text.size(),
                             text.size() > 80 ? std::string(text.substr(0, 80)) + "..." : std::string(text)));
      return;
    }
    if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      send_error("a client message must be a JSON object with a string field \"op\"");
      return;
    }
    const std::string op = j["op"].get<std::string>();
    if (op == "subscribe") {
      on_subscribe(j);
    } else if (op == "unsubscribe") {
      on_unsubscribe(j);
    } else if (op == "advertise" || op == "unadvertise") {
      send_error(fmt::format("op \"{}\" needs the capability \"clientPublish\", which this server does not offer", op));
    } else if (op == "getParameters" || op == "setParameters" || op == "subscribeParameterUpdates" ||
               op == "unsubscribeParameterUpdates") {
      send_error(fmt::format("op \"{}\" needs the capability \"parameters\", which this server does not offer", op));
    } else if (op == "subscribeConnectionGraph" || op == "unsubscribeConnectionGraph") {
      send_error(fmt::format("op \"{}\" needs the capability \"connectionGraph\", which this server does not offer", op));
    } else if (op == "fetchAsset") {
      send_error("op \"fetchAsset\" needs the capability \"assets\", which this server does not offer");
    } else {
      send_error(fmt::format("unknown op \"{}\"", op.size() > 64 ? op.substr(0, 64) + "..." : op));
    }
  }

  static std::optional<std::uint32_t> as_u32(const json& v) {
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0)) return std::nullopt;
    const auto x = v.get<std::uint64_t>();
    if (x > 0xffffffffu) return std::nullopt;
    return static_cast<std::uint32_t>(x);
  }

  void on_subscribe(const json& j) {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
      send_error("subscribe: \"subscriptions\" must be an array of {\"id\", \"channelId\"}");
      return;
    }
    const std::size_t n = srv_.channel_count.load(std::memory_order_acquire);
    for (const json& s : j["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId")) {
        send_error(fmt::format("subscribe: each subscription needs \"id\" and \"channelId\" (got {})", s.dump()));
        continue;
      }
      const auto sub = as_u32(s["id"]);
      const auto ch = as_u32(s["channelId"]);
      if (!sub || !ch) {
        send_error(fmt::format("subscribe: \"id\" and \"channelId\" must be unsigned 32-bit integers (got {})", s.dump()));
        continue;
      }
      if (*ch == 0 || *ch > std::min(n, advertised_) || srv_.channels[*ch - 1].removed.load()) {
        send_error(fmt::format("subscribe: unknown channel {} (subscription {})", *ch, *sub));
        continue;
      }
      if (subscriptions_.count(*sub) != 0) {
        send_error(fmt::format("subscribe: subscription id {} is already in use (channel {})", *sub,
                               subscriptions_[*sub] + 1));
        continue;
      }
      const std::size_t idx = *ch - 1;
      if (auto existing = by_channel_.find(idx); existing != by_channel_.end()) {
        send_error(fmt::format("subscribe: channel {} is already subscribed (subscription {})", *ch, existing->second));
        continue;
      }
      channel_slot& slot = srv_.channels[idx];
      {
        std::lock_guard lk(slot.m);
        slot.subs.push_back({shared_from_this(), *sub, 0, false});
        slot.subscribers.fetch_add(1, std::memory_order_release);
      }
      counters_[idx].used.store(true);
      subscriptions_[*sub] = idx;
      by_channel_[idx] = *sub;
      logger().debug("live: client {} subscribes to {} ({}) as {}", id_, *ch, slot.spec.topic, *sub);
    }
  }

  void on_unsubscribe(const json& j) {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
      send_error("unsubscribe: \"subscriptionIds\" must be an array of numbers");
      return;
    }
    for (const json& v : j["subscriptionIds"]) {
      const auto sub = as_u32(v);
      if (!sub) {
        send_error(fmt::format("unsubscribe: subscription ids are unsigned 32-bit integers (got {})", v.dump()));
        continue;
      }
      auto it = subscriptions_.find(*sub);
      if (it == subscriptions_.end()) {
        send_warning(fmt::format("unsubscribe: no subscription {}", *sub));
        continue;
      }
      remove_from_channel(it->second);
      by_channel_.erase(it->second);
      subscriptions_.erase(it);
    }
  }

  void remove_from_channel(std::size_t idx) {
    channel_slot& slot = srv_.channels[idx];
    std::lock_guard lk(slot.m);
    const auto before = slot.subs.size();
    std::erase_if(slot.subs, [this](const subscriber& s) { return s.c.get() == this; });
    slot.subscribers.fetch_sub(static_cast<std::uint32_t>(before - slot.subs.size()), std::memory_order_release);
  }

  void detach() {
    for (const auto& [sub, idx] : subscriptions_) remove_from_channel(idx);
    subscriptions_.clear();
    by_channel_.clear();
  }

  void shutdown_socket() {
    beast::error_code ignored;
    auto& sock = beast::get_lowest_layer(ws_).socket();
    if (sock.is_open()) {
      sock.shutdown(tcp::socket::shutdown_both, ignored);
      sock.close(ignored);
    }
    check_done();
  }

  // Once nothing of ours is pending any more, the server forgets the live object.
  void check_done() {
    bool writing;
    {
      std::lock_guard lk(m_);
      writing = writing_;
    }
    if (retired_ || !read_done_ || writing) return;
    retired_ = true;
    if (registered_) srv_.retire(*this);
  }

  server::impl& srv_;
  websocket::stream<beast::tcp_stream> ws_;
  std::string remote_;
  std::uint32_t id_ = 0;
  beast::flat_buffer read_buf_;

  mutable std::mutex m_;  // guards the fields down to close_reason_
  detail::byte_ring ring_;
  bool writing_ = false, kick_pending_ = false, overflow_ = false, accepted_ = false;
  bool closing_ = false, drain_ = false, close_started_ = false;
  websocket::close_code close_code_ = websocket::close_code::normal;
  std::string close_reason_;

  // Server thread only.
  bool read_done_ = false, retired_ = false;

public:
  bool registered_ = false;

private:
  std::size_t advertised_ = 0;                                   // channels [0, advertised_) were advertised
  std::unordered_map<std::uint32_t, std::size_t> subscriptions_;  // subscription id -> channel index
  std::unordered_map<std::size_t, std::uint32_t> by_channel_;     // channel index -> subscription id

  std::unique_ptr<channel_counters[]> counters_;
  std::atomic<std::uint64_t> messages_sent_{0}, bytes_sent_{0}, data_sent_{0};  // server thread only writes
  std::atomic<std::uint64_t> dropped_time_{0}, dropped_status_{0}, protocol_errors_{0};
};

// One plain HTTP connection (the page, 404s) until it upgrades to a WebSocket.
class http_session : public std::enable_shared_from_this<http_session> {
public:
  http_session(server::impl& srv, tcp::socket socket) : srv_(srv), stream_(std::move(socket)) {}

  void run() { read(); }
  void close() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.socket().close(ignored);
  }

private:
  void read() {
    parser_.emplace();
    parser_->header_limit(16 * 1024);
    parser_->body_limit(64 * 1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buf_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) {
      if (ec != http::error::end_of_stream && ec != asio::error::operation_aborted && ec != beast::error::timeout)
        logger().debug("live: HTTP request failed: {}", ec.message());
      close();
      return;
    }
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      const auto offered = req[http::field::sec_websocket_protocol];
      if (!offers_subprotocol(std::string_view(offered.data(), offered.size()))) {
        respond(req, http::status::bad_request, "text/plain; charset=utf-8",
                "This server speaks the WebSocket subprotocol foxglove.websocket.v1 only: offer it in "
                "Sec-WebSocket-Protocol.\n",
                false);
        return;
      }
      stream_.expires_never();
      srv_.accept_websocket(std::move(stream_), std::move(req));
      return;
    }
    const std::string_view target(req.target().data(), req.target().size());
    const std::string_view path = target.substr(0, target.find('?'));
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      respond(req, http::status::method_not_allowed, "text/plain; charset=utf-8", "Only GET and HEAD are served.\n",
              req.keep_alive());
    } else if (path == "/" || path == "/index.html") {
      respond(req, http::status::ok, "text/html; charset=utf-8", std::string(live_page_html()), req.keep_alive());
    } else {
      respond(req, http::status::not_found, "text/plain; charset=utf-8",
              "Not found. The live page is at /; Foxglove connects with ws://HOST:PORT.\n", req.keep_alive());
    }
  }

  void respond(const http::request<http::string_body>& req, http::status status, std::string_view type,
               std::string body, bool keep_alive) {
    srv_.http_requests.fetch_add(1, std::memory_order_relaxed);
    res_.emplace(status, req.version());
    res_->set(http::field::server, srv_.cfg.name);
    res_->set(http::field::content_type, bsv(type));
    res_->set(http::field::cache_control, "no-store");
    res_->set("X-Content-Type-Options", "nosniff");
    if (status == http::status::ok)
      res_->set("Content-Security-Policy",
                "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:; "
                "connect-src 'self'");
    if (status == http::status::method_not_allowed) res_->set(http::field::allow, "GET, HEAD");
    res_->keep_alive(keep_alive);
    const std::size_t length = body.size();
    if (req.method() != http::verb::head) res_->body() = std::move(body);
    res_->content_length(length);
    http::async_write(stream_, *res_, [self = shared_from_this(), keep_alive](beast::error_code ec, std::size_t) {
      if (ec || !keep_alive) {
        self->close();
        return;
      }
      self->read();
    });
  }

  server::impl& srv_;
  beast::tcp_stream stream_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::optional<http::response<http::string_body>> res_;
};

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
