// Internal to armada_live: the foxglove.websocket.v1 wire details the sessions and the
// server share (op codes, little-endian fields, the JSON of advertise and status messages).
#pragma once

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/string.hpp>
#include <spdlog/spdlog.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "armada/live/server.hpp"

namespace armada::live::detail {

inline constexpr std::string_view subprotocol = "foxglove.websocket.v1";
inline constexpr std::byte op_message_data{0x01};
inline constexpr std::byte op_time{0x02};
inline constexpr std::size_t advertise_batch_bytes = 64 * 1024;

/// The "armada.live" logger (the default logger's sinks).
spdlog::logger& logger();

inline void put_u32(std::byte* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}
inline void put_u64(std::byte* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}

// Beast 1.74 takes boost::string_view.
inline boost::beast::string_view bsv(std::string_view s) noexcept { return {s.data(), s.size()}; }

inline std::span<const std::byte> bytes_of(std::string_view s) noexcept {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

/// "a.b.c.d:port" or "[v6]:port".
std::string endpoint_text(const boost::asio::ip::tcp::endpoint& e);
/// Whether a Sec-WebSocket-Protocol header offers foxglove.websocket.v1.
bool offers_subprotocol(std::string_view header);
/// One channel of an advertise message.
std::string channel_json_text(channel_id id, const channel_spec& s);
/// A status message.
std::string status_text(status_level level, std::string_view message);

// The foxglove.Log JSON Schema of the event log channel (timestamp, level 0..5, message,
// name, file, line).
inline constexpr std::string_view events_json_schema = R"schema({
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

}  // namespace armada::live::detail
