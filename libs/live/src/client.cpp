#include "client.hpp"

#include <boost/asio/post.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "foxglove.hpp"

namespace armada::live {

using json = nlohmann::json;
using namespace detail;

client::client(server::impl& srv, beast::tcp_stream stream, std::string remote)
    : srv_(srv),
      ws_(std::move(stream)),
      remote_(std::move(remote)),
      ring_(srv.cfg.max_queue_bytes_per_client),
      counters_(std::make_unique<channel_counters[]>(srv.cfg.max_channels)) {}

void client::start(http::request<http::string_body> req) {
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
void client::offer_data(std::size_t channel_index, std::uint32_t subscription, std::uint64_t log_time,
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
void client::count_decimated(std::size_t channel_index) noexcept { bump(counters_[channel_index].decimated); }
void client::offer_time(std::span<const std::byte, 9> frame) {
  if (!enqueue(record_kind::time, 0, frame, {}, false)) dropped_time_.fetch_add(1, std::memory_order_relaxed);
}
void client::offer_status(std::string_view text) {
  if (!enqueue(record_kind::text, 0, bytes_of(text), {}, false)) dropped_status_.fetch_add(1, std::memory_order_relaxed);
}

client_stats client::snapshot() const {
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

// Sends advertise for channels [advertised_, n) that still exist.
void client::advertise_upto(std::size_t n) {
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
void client::channel_removed(channel_id id) {
  const std::size_t idx = id - 1;
  if (auto s = by_channel_.find(idx); s != by_channel_.end()) {
    subscriptions_.erase(s->second);
    by_channel_.erase(s);
  }
  if (idx < advertised_) send_control(json{{"op", "unadvertise"}, {"channelIds", {id}}}.dump());
}

// Ends the session: no more data is queued; with `drain`, what is queued is still sent
// before the close frame.
void client::close(std::string reason, websocket::close_code code, bool drain) {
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
void client::force_close() {
  close("server stopped", websocket::close_code::going_away, false);
  shutdown_socket();
}

bool client::enqueue(record_kind kind, std::uint32_t channel, std::span<const std::byte> a, std::span<const std::byte> b,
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

void client::send_control(std::string_view text) { enqueue(record_kind::text, 0, bytes_of(text), {}, true); }
void client::send_error(std::string_view message) {
  protocol_errors_.fetch_add(1, std::memory_order_relaxed);
  logger().debug("live: client {} ({}): {}", id_, remote_, message);
  send_control(status_text(status_level::error, message));
}
void client::send_warning(std::string_view message) { send_control(status_text(status_level::warning, message)); }

void client::on_kick() {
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

void client::do_write() {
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

void client::on_write(beast::error_code ec, std::size_t n, record_header h) {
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

void client::on_accept(beast::error_code ec) {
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
void client::greet(const std::deque<std::string>& history) {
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

void client::do_read() {
  ws_.async_read(read_buf_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
}

void client::on_read(beast::error_code ec) {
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

void client::handle_text(std::string_view text) {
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

std::optional<std::uint32_t> client::as_u32(const json& v) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0)) return std::nullopt;
  const auto x = v.get<std::uint64_t>();
  if (x > 0xffffffffu) return std::nullopt;
  return static_cast<std::uint32_t>(x);
}

void client::on_subscribe(const json& j) {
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

void client::on_unsubscribe(const json& j) {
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

void client::remove_from_channel(std::size_t idx) {
  channel_slot& slot = srv_.channels[idx];
  std::lock_guard lk(slot.m);
  const auto before = slot.subs.size();
  std::erase_if(slot.subs, [this](const subscriber& s) { return s.c.get() == this; });
  slot.subscribers.fetch_sub(static_cast<std::uint32_t>(before - slot.subs.size()), std::memory_order_release);
}

void client::detach() {
  for (const auto& [sub, idx] : subscriptions_) remove_from_channel(idx);
  subscriptions_.clear();
  by_channel_.clear();
}

void client::shutdown_socket() {
  beast::error_code ignored;
  auto& sock = beast::get_lowest_layer(ws_).socket();
  if (sock.is_open()) {
    sock.shutdown(tcp::socket::shutdown_both, ignored);
    sock.close(ignored);
  }
  check_done();
}

// Once nothing of ours is pending any more, the server forgets the live object.
void client::check_done() {
  bool writing;
  {
    std::lock_guard lk(m_);
    writing = writing_;
  }
  if (retired_ || !read_done_ || writing) return;
  retired_ = true;
  if (registered_) srv_.retire(*this);
}

}  // namespace armada::live
