#pragma once
/// The logger's live view (`--live [ADDR:]PORT`): a Foxglove WebSocket server (libs/live) fed
/// with what the logger takes from DDS. Every recorded topic is one channel with the bytes that
/// travelled (cdr, omgidl schema: the same encodings as run.mcap); per step the JSON snapshot
/// the built-in page reads (`armada/live`) and the simulated time; every service event as a
/// Foxglove `status` (deadline misses, lost liveliness, lost inputs and crashes as warnings).
///
/// Off the critical path: publishing copies bytes into bounded per-client queues (or, with no
/// subscriber, loads one atomic); the server writes to sockets on its own thread. A slow or
/// stuck client loses messages (counted in summary.json "live"), never the run's time.
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include <Eigen/Core>

#include "armada/dds/dds.hpp"
#include "armada/live/snapshot.hpp"
#include "armada/recorder.hpp"
#include "armada/services/context.hpp"
#include "logger/analysis.hpp"

namespace armada::live {
class server;
}

namespace armada::svc {

class live_feed {
public:
  /// Starts the server on the options' --live endpoint. Throws input_error naming --live and
  /// the OS error when it cannot listen.
  explicit live_feed(const run_context& ctx);
  ~live_feed();
  live_feed(const live_feed&) = delete;
  live_feed& operator=(const live_feed&) = delete;

  /// The channel of DDS topic `topic` (type T), advertised to clients. `stepped` (one sample
  /// per step) channels are rate-limited; reports and events are forwarded whole.
  template <dds::topic_type T>
  std::uint32_t channel(const std::string& topic, bool stepped) {
    return channel_for(topic, dds::topic_traits<T>::name, stepped);
  }
  /// One sample as it travelled, stamped with its simulated time.
  void record(std::uint32_t channel, const armada_SampleHeader& h, std::span<const std::byte> cdr);
  /// Step k is recorded: the time and (decimated to the live rate) the page's snapshot.
  void step(sim_time t, const Eigen::Vector2d& leader, std::span<const step_record> followers);
  /// Forwards the events not forwarded yet (`all` only grows).
  void event(const logged_event& e);
  /// The server's counters (summary.json "live"), as JSON text.
  std::string stats_json() const;
  /// "ADDR:PORT" actually bound.
  std::string endpoint() const;

private:
  std::uint32_t channel_for(const std::string& topic, std::string_view type, bool stepped);
  std::unique_ptr<live::server> server_;
  std::uint32_t snapshot_channel_ = 0;
  std::int64_t min_gap_ns_ = 0, last_snapshot_ns_ = -1;
  std::string json_;
  std::vector<double> xs_;
  std::vector<live::follower_snapshot> fs_;
};

}  // namespace armada::svc
