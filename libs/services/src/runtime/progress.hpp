#pragma once
/// Where the run is: the logger's newest progress (RunProgress, durable). Lockstep services
/// stay within protocol::progress_window steps of it; restarted services join there.
#include <chrono>
#include <cstdint>

#include "armada/services/wire.hpp"

namespace armada::svc {

class run_progress {
public:
  using clock = std::chrono::steady_clock;
  explicit run_progress(run_context& ctx) : in_(ctx, topics::progress, 0, "progress", 8, false) {
    in_.watch("the logger's progress", service_name(service_kind::logger), false);
  }
  /// The steps the logger has recorded (-1: no news yet).
  std::int64_t recorded() {
    in_.drain([this](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id != logger_sender) return reject::unknown_sender;
      recorded_ = std::max(recorded_, static_cast<std::int64_t>(e.header.step));
      last_news_ = clock::now();
      return std::nullopt;
    });
    return recorded_;
  }
  /// The newest progress taken so far, without taking more.
  std::int64_t last() const { return recorded_; }
  clock::duration since_news() const { return clock::now() - last_news_; }

private:
  inbox<armada_ServiceEvent> in_;
  std::int64_t recorded_ = -1;
  clock::time_point last_news_ = clock::now();
};

}  // namespace armada::svc
