// Internal to armada_live: the server's state, shared by the server, its WebSocket client
// sessions (client.hpp) and its HTTP sessions (http_session.hpp).
#pragma once

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "armada/live/server.hpp"

namespace armada::live {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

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

}  // namespace armada::live
