// Internal to armada_live: one plain HTTP connection (the live page, 404s) until it
// upgrades to a WebSocket (then the server makes a client of it).
#pragma once

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "server_impl.hpp"

namespace armada::live {

class http_session : public std::enable_shared_from_this<http_session> {
public:
  http_session(server::impl& srv, tcp::socket socket) : srv_(srv), stream_(std::move(socket)) {}

  void run() { read(); }
  void close();

private:
  void read();
  void on_read(beast::error_code ec);
  void respond(const http::request<http::string_body>& req, http::status status, std::string_view type,
               std::string body, bool keep_alive);

  server::impl& srv_;
  beast::tcp_stream stream_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::optional<http::response<http::string_body>> res_;
};

}  // namespace armada::live
