#include <boost/asio/ip/address.hpp>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <stdexcept>

#include "armada/live/server.hpp"

namespace armada::live {

void validate(const server_config& c) {
  auto bad = [](std::string_view field, std::string_view rule, const auto& value) {
    throw std::invalid_argument(fmt::format("live.{}: {} (got {})", field, rule, value));
  };
  boost::system::error_code ec;
  boost::asio::ip::make_address(c.address, ec);
  if (ec) bad("address", "must be an IPv4 or IPv6 address such as 127.0.0.1 or ::1", fmt::format("'{}'", c.address));
  if (!std::isfinite(c.rate_hz) || c.rate_hz < 0) bad("rate_hz", "must be a finite number >= 0 (0: no limit)", c.rate_hz);
  if (c.rate_hz > 0 && c.rate_hz < 1e-3) bad("rate_hz", "must be at least 0.001 Hz (or 0: no limit)", c.rate_hz);
  constexpr std::size_t min_queue = 64 * 1024, max_queue = std::size_t{1} << 30;
  if (c.max_queue_bytes_per_client < min_queue || c.max_queue_bytes_per_client > max_queue)
    bad("max_queue_bytes_per_client", fmt::format("must be between {} and {} bytes", min_queue, max_queue),
        c.max_queue_bytes_per_client);
  constexpr std::size_t min_in = 1024, max_in = std::size_t{64} << 20;
  if (c.max_incoming_message_bytes < min_in || c.max_incoming_message_bytes > max_in)
    bad("max_incoming_message_bytes", fmt::format("must be between {} and {} bytes", min_in, max_in),
        c.max_incoming_message_bytes);
  if (c.name.empty()) bad("name", "must not be empty", "''");
  if (c.max_channels < 1 || c.max_channels > 65535) bad("max_channels", "must be between 1 and 65535", c.max_channels);
  if (c.status_history > 10000) bad("status_history", "must be at most 10000", c.status_history);
}

}  // namespace armada::live

namespace armada::live {

endpoint parse_endpoint(std::string_view text) {
  auto bad = [&](std::string_view why) {
    throw std::invalid_argument(fmt::format("'{}': {} (expected [ADDRESS:]PORT, e.g. 8765, 127.0.0.1:8765 or [::1]:8765)", text, why));
  };
  endpoint e;
  std::string_view port = text;
  if (!text.empty() && text.front() == '[') {  // [IPv6]:PORT
    const auto close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') bad("an IPv6 address needs [ADDRESS]:PORT");
    e.address = std::string(text.substr(1, close - 1));
    port = text.substr(close + 2);
  } else if (const auto colon = text.rfind(':'); colon != std::string_view::npos) {
    if (text.find(':') != colon) bad("write an IPv6 address in brackets");
    e.address = std::string(text.substr(0, colon));
    port = text.substr(colon + 1);
  }
  unsigned v = 0;
  const auto [p, ec] = std::from_chars(port.data(), port.data() + port.size(), v);
  if (port.empty() || ec != std::errc() || p != port.data() + port.size() || v > 65535) bad("the port must be a number 0..65535");
  e.port = static_cast<std::uint16_t>(v);
  boost::system::error_code aec;
  const auto a = boost::asio::ip::make_address(e.address, aec);
  if (aec) bad("not an IPv4 or IPv6 address");
  e.loopback = a.is_loopback();
  return e;
}

}  // namespace armada::live
