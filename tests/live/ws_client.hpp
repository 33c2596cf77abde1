#pragma once
// A Foxglove WebSocket test client over Boost.Beast, single-threaded: every call runs its
// own io_context until the operation completes or a timeout passes, so no test can hang on
// a server that does not answer.
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace armada::live::test {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using namespace std::chrono_literals;

struct frame {
  bool text = false;
  std::string data;
};

/// A decoded Message Data frame (opcode 0x01).
struct message_data {
  std::uint32_t subscription = 0;
  std::uint64_t log_time = 0;
  std::string payload;
};

inline std::uint32_t get_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
inline std::uint64_t get_u64(const char* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

class ws_client {
public:
  explicit ws_client(std::uint16_t port, std::string subprotocol = "foxglove.websocket.v1", std::string target = "/")
      : ws_(ioc_) {
    tcp::resolver r(ioc_);
    beast::get_lowest_layer(ws_).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws_.set_option(websocket::stream_base::decorator([subprotocol](websocket::request_type& req) {
      if (!subprotocol.empty()) req.set(http::field::sec_websocket_protocol, subprotocol);
    }));
    ws_.read_message_max(64u << 20);
    websocket::response_type res;
    beast::error_code ec;
    bool done = false;
    ws_.async_handshake(res, "127.0.0.1", target, [&](beast::error_code e) {
      ec = e;
      done = true;
    });
    run_until(done, 5s);
    if (!done) throw std::runtime_error("ws_client: handshake timed out");
    if (ec) throw std::runtime_error("ws_client: handshake failed: " + ec.message());
    subprotocol_ = std::string(res[http::field::sec_websocket_protocol]);
  }

  [[nodiscard]] const std::string& subprotocol() const { return subprotocol_; }

  /// The next frame, or nullopt after `timeout` or when the connection ended (see error()).
  std::optional<frame> next(std::chrono::milliseconds timeout = 5s) {
    if (error_) return std::nullopt;
    if (!reading_) {
      reading_ = true;
      got_ = false;
      ws_.async_read(buf_, [this](beast::error_code ec, std::size_t) {
        reading_ = false;
        got_ = true;
        read_ec_ = ec;
      });
    }
    run_until(got_, timeout);
    if (!got_) return std::nullopt;
    got_ = false;
    if (read_ec_) {
      error_ = read_ec_;
      return std::nullopt;
    }
    frame f{ws_.got_text(), beast::buffers_to_string(buf_.data())};
    buf_.consume(buf_.size());
    return f;
  }

  /// The next JSON text frame with this op (binary frames and other ops are kept aside in
  /// skipped()).
  std::optional<nlohmann::json> next_op(const std::string& op, std::chrono::milliseconds timeout = 5s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto f = next(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
      if (!f) return std::nullopt;
      if (f->text) {
        auto j = nlohmann::json::parse(f->data);
        if (j.value("op", "") == op) return j;
      }
      skipped_.push_back(std::move(*f));
    }
    return std::nullopt;
  }

  /// Reads frames until `timeout` passes with nothing new; returns every one.
  std::vector<frame> drain(std::chrono::milliseconds quiet = 300ms) {
    std::vector<frame> out;
    while (auto f = next(quiet)) out.push_back(std::move(*f));
    return out;
  }

  void send_text(const std::string& s, std::chrono::milliseconds timeout = 5s) { write(s, true, timeout); }
  void send_binary(const std::string& s, std::chrono::milliseconds timeout = 5s) { write(s, false, timeout); }
  /// The result of the last send (a 10 MB frame to a server that closes may fail).
  [[nodiscard]] beast::error_code write_error() const { return write_ec_; }

  void subscribe(std::uint32_t sub, std::uint32_t channel) {
    send_text(nlohmann::json{{"op", "subscribe"}, {"subscriptions", {{{"id", sub}, {"channelId", channel}}}}}.dump());
  }
  void unsubscribe(std::uint32_t sub) {
    send_text(nlohmann::json{{"op", "unsubscribe"}, {"subscriptionIds", {sub}}}.dump());
  }

  [[nodiscard]] beast::error_code error() const { return error_; }
  [[nodiscard]] websocket::close_reason close_reason() const { return ws_.reason(); }
  std::vector<frame>& skipped() { return skipped_; }

  static std::optional<message_data> as_data(const frame& f) {
    if (f.text || f.data.size() < 13 || f.data[0] != 0x01) return std::nullopt;
    return message_data{get_u32(f.data.data() + 1), get_u64(f.data.data() + 5), f.data.substr(13)};
  }
  static std::optional<std::uint64_t> as_time(const frame& f) {
    if (f.text || f.data.size() != 9 || f.data[0] != 0x02) return std::nullopt;
    return get_u64(f.data.data() + 1);
  }

private:
  void write(const std::string& s, bool text, std::chrono::milliseconds timeout) {
    ws_.text(text);
    bool done = false;
    ws_.async_write(asio::buffer(s), [&](beast::error_code ec, std::size_t) {
      write_ec_ = ec;
      done = true;
    });
    run_until(done, timeout);
    if (!done) throw std::runtime_error("ws_client: write timed out");
  }

  void run_until(const bool& flag, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!flag && std::chrono::steady_clock::now() < deadline) {
      if (ioc_.stopped()) ioc_.restart();
      ioc_.run_one_until(deadline);
    }
  }

  asio::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buf_;
  bool reading_ = false, got_ = false;
  beast::error_code read_ec_, error_, write_ec_;
  std::string subprotocol_;
  std::vector<frame> skipped_;
};

/// One plain HTTP/1.1 request; returns the response.
inline http::response<http::string_body> http_request(std::uint16_t port, http::verb verb, const std::string& target,
                                                      const std::vector<std::pair<std::string, std::string>>& headers = {}) {
  asio::io_context ioc;
  beast::tcp_stream s(ioc);
  s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  s.expires_after(5s);
  http::request<http::empty_body> req(verb, target, 11);
  req.set(http::field::host, "127.0.0.1");
  for (const auto& [k, v] : headers) req.set(k, v);
  http::write(s, req);
  beast::flat_buffer buf;
  http::response_parser<http::string_body> p;
  if (verb == http::verb::head) p.skip(true);
  http::read(s, buf, p);
  return p.release();
}

}  // namespace armada::live::test
