#include "foxglove.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <memory>

namespace armada::live::detail {

using json = nlohmann::json;
using tcp = boost::asio::ip::tcp;

spdlog::logger& logger() {
  static const std::shared_ptr<spdlog::logger> instance = [] {
    if (auto registered = spdlog::get("armada.live")) return registered;
    const auto& sinks = spdlog::default_logger()->sinks();
    return std::make_shared<spdlog::logger>("armada.live", sinks.begin(), sinks.end());
  }();
  return *instance;
}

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

}  // namespace armada::live::detail
