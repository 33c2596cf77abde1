#pragma once
/// The run protocol's constants, named once: how far services run ahead of the recording,
/// how often the logger reports progress, how long a restart waits to learn where the run
/// is, the depth of durable topics. Every service and driver uses these names.
#include <chrono>
#include <cstddef>
#include <cstdint>

namespace armada::svc::protocol {

using namespace std::chrono_literals;

/// The wire protocol's version (docs/protocol.md). It travels in the USER_DATA tag of every
/// reader a service makes ("armada:plant-2#0;protocol=1", see reader_tag_of); a writer does
/// not count a reader of another version as matched, and says so (EVENT_ERROR).
inline constexpr int version = 1;

/// Lockstep: no service runs more than this many steps ahead of the steps the logger has
/// recorded (RunProgress). It bounds the leader (which needs no input) and every service
/// whose inputs were given up, and so the memory a lagging logger's readers hold.
inline constexpr std::int64_t progress_window = 128;
/// Lockstep: while the logger is gone (no progress for `time.lockstep_timeout`, or its
/// liveliness lost), services go on at this many times real time instead.
inline constexpr double pace_without_logger = 5.0;
/// The logger publishes its progress every this many recorded steps, or at least every
/// `progress_interval`.
inline constexpr std::int64_t progress_period_steps = 32;
inline constexpr auto progress_interval = 500ms;
/// A restarted service waits this long for the logger's progress (where the run is).
inline constexpr auto restart_patience = 2s;
/// Realtime: the leader announces a wall-clock start this far ahead, so every service
/// is waiting, warm, when step 0 comes.
inline constexpr auto realtime_start_delay = 1s;
/// Durable depths: the events topic (late joiners see the run's history), the neighbour
/// lists (every topology version), the end-of-run reports.
inline constexpr std::int32_t events_depth = 256;
inline constexpr std::int32_t neighbour_lists_depth = 16;
inline constexpr std::int32_t link_stats_depth = 32;
/// Lockstep: how long a service's step may wait before it is reported as stalled.
inline constexpr auto stall_report_after = 2s;
/// The logger writes trajectory.csv and closes run.mcap's chunk at least this often,
/// so a killed logger loses at most this much.
inline constexpr auto output_flush_interval = 250ms;
/// The driver checks stalled inputs, timers and late peers this often when idle.
inline constexpr auto idle_period = 20ms;
/// The logger keeps at most this many events for the crash analysis (liveliness, inputs,
/// restarts; about 200 bytes each): a long realtime run's incidents are counted, not kept.
inline constexpr std::size_t max_kept_events = 20'000;
/// Realtime: every paced service reports its loop timing of each window of this much
/// simulated time as it goes (an EVENT_INFO), so that hours-long runs show how it evolves.
inline constexpr auto timing_window = std::chrono::minutes(10);
/// A follower publishes its fault log (LinkFaultLog) every this many steps.
inline constexpr std::int64_t fault_log_period_steps = 100;

}  // namespace armada::svc::protocol
