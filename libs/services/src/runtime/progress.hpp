#pragma once
/// Where the run is: the logger's newest progress (RunProgress, durable), which lockstep
/// services stay within protocol::progress_window steps of and restarted services join at;
/// and, in realtime, the run's start as the leader announces it. Each as an interface the
/// drivers use (progress_feed, start_feed) and its DDS side (run_progress,
/// start_announcements); the driver tests feed them by hand.
#include <chrono>
#include <cstdint>
#include <optional>

#include "armada/services/wire.hpp"

namespace armada::svc {

class progress_feed {
public:
  using clock = std::chrono::steady_clock;
  virtual ~progress_feed() = default;
  /// Takes the news: the steps the logger has recorded (-1: no news yet).
  virtual std::int64_t recorded() = 0;
  /// The newest progress taken so far, without taking more.
  virtual std::int64_t last() const = 0;
  /// How long since news last came (or since it began to listen).
  virtual clock::duration since_news() const = 0;
};

class start_feed {
public:
  virtual ~start_feed() = default;
  /// Takes what came: the start [s since the Unix epoch] the leader announced, if it came now.
  virtual std::optional<double> announced_start() = 0;
};

class run_progress final : public progress_feed {
public:
  explicit run_progress(run_context& ctx) : in_(ctx, topics::progress, 0, "progress", 8, false) {
    in_.watch("the logger's progress", service_name(service_kind::logger), false);
  }
  std::int64_t recorded() override {
    in_.drain([this](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id != logger_sender) return reject::unknown_sender;
      recorded_ = std::max(recorded_, static_cast<std::int64_t>(e.header.step));
      last_news_ = clock::now();
      return std::nullopt;
    });
    return recorded_;
  }
  std::int64_t last() const override { return recorded_; }
  clock::duration since_news() const override { return clock::now() - last_news_; }

private:
  inbox<armada_ServiceEvent> in_;
  std::int64_t recorded_ = -1;
  clock::time_point last_news_ = clock::now();
};

/// The leader's EVENT_STARTED on the events topic (its value: the start) in a host
/// without the leader.
class start_announcements final : public start_feed {
public:
  explicit start_announcements(run_context& ctx) : in_(ctx, topics::events, 0, "events", 64, false) {}
  std::optional<double> announced_start() override {
    std::optional<double> at;
    in_.drain([&at](const armada_ServiceEvent& e) -> std::optional<reject> {
      if (e.header.sender_id == leader_sender && e.kind == armada_EVENT_STARTED && e.value > 0) at = e.value;
      return std::nullopt;
    });
    return at;
  }

private:
  inbox<armada_ServiceEvent> in_;
};

}  // namespace armada::svc
