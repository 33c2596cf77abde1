// Internal to armada_live: one Foxglove WebSocket client session.
#pragma once

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>

#include "byte_ring.hpp"
#include "server_impl.hpp"

namespace armada::live {

namespace websocket = beast::websocket;

// What a queued record is; decides the WebSocket frame type and which counter it feeds.
enum class record_kind : std::uint8_t { text, data, time };

// Header of each record in a client's queue (the frame's bytes follow it).
struct record_header {
  std::uint32_t size;        // frame bytes after this header
  record_kind kind;
  std::uint8_t pad[3];
  std::uint32_t channel;     // channel index + 1 for data, else 0
};

// One WebSocket client. Shared between the server's list, the channels it subscribes to and
// its own pending handlers (the usual Asio session lifetime). Its queue and flags are guarded
// by m_; everything else runs on the server thread only.
class client : public std::enable_shared_from_this<client> {
public:
  client(server::impl& srv, beast::tcp_stream stream, std::string remote);

  /// Accepts the WebSocket handshake of `req` (its upgrade request).
  void start(http::request<http::string_body> req);

  // ---- any thread -------------------------------------------------------------------------
  /// Queues a data frame (rate limit already passed); counts it.
  void offer_data(std::size_t channel_index, std::uint32_t subscription, std::uint64_t log_time,
                  std::span<const std::byte> payload);
  void count_decimated(std::size_t channel_index) noexcept;
  void offer_time(std::span<const std::byte, 9> frame);
  void offer_status(std::string_view text);
  client_stats snapshot() const;

  // ---- server thread ----------------------------------------------------------------------
  void set_id(std::uint32_t id) noexcept { id_ = id; }
  [[nodiscard]] std::uint32_t id() const noexcept { return id_; }
  [[nodiscard]] const std::string& remote() const noexcept { return remote_; }
  /// Sends advertise for channels [advertised_, n) that still exist.
  void advertise_upto(std::size_t n);
  void channel_removed(channel_id id);
  /// Ends the session: no more data is queued; with `drain`, what is queued is still sent
  /// before the close frame.
  void close(std::string reason, websocket::close_code code, bool drain);
  void force_close();

private:
  friend struct server::impl;
  bool enqueue(record_kind kind, std::uint32_t channel, std::span<const std::byte> a, std::span<const std::byte> b,
               bool must);
  void send_control(std::string_view text);
  void send_error(std::string_view message);
  void send_warning(std::string_view message);
  void on_kick();
  void do_write();
  void on_write(beast::error_code ec, std::size_t n, record_header h);
  void on_accept(beast::error_code ec);
  /// Called by the server right after registration (server info, advertise, history).
  void greet(const std::deque<std::string>& history);
  void do_read();
  void on_read(beast::error_code ec);
  void handle_text(std::string_view text);
  static std::optional<std::uint32_t> as_u32(const nlohmann::json& v);
  void on_subscribe(const nlohmann::json& j);
  void on_unsubscribe(const nlohmann::json& j);
  void remove_from_channel(std::size_t idx);
  void detach();
  void shutdown_socket();
  /// Once nothing of ours is pending any more, the server forgets the live object.
  void check_done();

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

}  // namespace armada::live
