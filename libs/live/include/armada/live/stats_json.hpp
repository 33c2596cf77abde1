#pragma once
/// server_stats as JSON, for a run's summary.json:
///
///     {"address": "127.0.0.1", "port": 8765, "rate_hz": 100, "http_requests": 2,
///      "clients": [{"id": 1, "remote": "127.0.0.1:40312", "connected": false,
///                   "close_reason": "closed by the client", "messages_sent": 2034,
///                   "bytes_sent": 301234, "data_sent": 2000, "decimated": 18000,
///                   "dropped": {"queue_full": 0, "time": 0, "status": 0},
///                   "protocol_errors": 0, "queued_bytes": 0,
///                   "channels": [{"id": 2, "topic": "LeaderState", "forwarded": 200,
///                                 "sent": 200, "decimated": 1800, "dropped_queue_full": 0}]}]}
#include <nlohmann/json.hpp>

#include "armada/live/server.hpp"

namespace armada::live {

[[nodiscard]] nlohmann::json to_json(const server_stats& s);

}  // namespace armada::live
