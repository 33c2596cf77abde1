#include "http_session.hpp"

#include <boost/beast/websocket.hpp>

#include "foxglove.hpp"

namespace armada::live {

namespace websocket = beast::websocket;
using namespace detail;

void http_session::close() {
  beast::error_code ignored;
  stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
  stream_.socket().close(ignored);
}

void http_session::read() {
  parser_.emplace();
  parser_->header_limit(16 * 1024);
  parser_->body_limit(64 * 1024);
  stream_.expires_after(std::chrono::seconds(30));
  http::async_read(stream_, buf_, *parser_,
                   [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
}

void http_session::on_read(beast::error_code ec) {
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

void http_session::respond(const http::request<http::string_body>& req, http::status status, std::string_view type,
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

}  // namespace armada::live
