#include "armada/live/stats_json.hpp"

namespace armada::live {

nlohmann::json to_json(const server_stats& s) {
  nlohmann::json clients = nlohmann::json::array();
  for (const client_stats& c : s.clients) {
    nlohmann::json channels = nlohmann::json::array();
    for (const channel_client_stats& ch : c.channels)
      channels.push_back({{"id", ch.channel},
                          {"topic", ch.topic},
                          {"forwarded", ch.forwarded},
                          {"sent", ch.sent},
                          {"decimated", ch.decimated},
                          {"dropped_queue_full", ch.dropped_queue_full}});
    clients.push_back({{"id", c.id},
                       {"remote", c.remote},
                       {"connected", c.connected},
                       {"close_reason", c.close_reason},
                       {"messages_sent", c.messages_sent},
                       {"bytes_sent", c.bytes_sent},
                       {"data_sent", c.data_sent},
                       {"decimated", c.decimated},
                       {"dropped", {{"queue_full", c.dropped_queue_full}, {"time", c.dropped_time}, {"status", c.dropped_status}}},
                       {"protocol_errors", c.protocol_errors},
                       {"queued_bytes", c.queued_bytes},
                       {"channels", std::move(channels)}});
  }
  return {{"address", s.address},
          {"port", s.port},
          {"rate_hz", s.rate_hz},
          {"http_requests", s.http_requests},
          {"clients", std::move(clients)}};
}

}  // namespace armada::live
