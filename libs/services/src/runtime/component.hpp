#pragma once
/// The service interface. A service is a component: it declares its inputs (the catalog
/// says which topics, which peer writes each, whether a lockstep step waits for it) and
/// implements a lifecycle; a driver decides how it is stepped (lockstep: step k runs when
/// its inputs for k are in or given up; realtime: at its tick) and a host decides whether
/// it runs alone in a process or beside the others. A component never knows either.
/// The base knows the service's DDS side only as a service_io (its events, peers, crash
/// schedule), so that the drivers can be tested with fake components; a concrete
/// component keeps its own run_context& for its DDS I/O.
///
/// Lifecycle, all calls from one thread at a time (the host's):
///   prepare()       until true: create what depends on other services (a follower's
///                   neighbour readers), wait until every writer is matched with the
///                   readers the catalog lists (a volatile sample written earlier is lost);
///   join(at)        until it returns a step: where this component starts (a fresh run
///                   at 0; a restart where the run is, possibly later once its inputs have
///                   data); it publishes what its first step needs (a plant its state);
///   drain()         takes what has arrived (whenever data may be there);
///   ready(k)        whether step k can run with what has been taken;
///   step(k)         runs step k and writes its outputs;
///   finish(waited)  after the last step, until true: end-of-run reports (the logger also
///                   waits for the others' and writes its outputs);
///   stop()          the run is interrupted: write what must not be lost.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "armada/services/context.hpp"
#include "armada/services/service_io.hpp"
#include "runtime/inputs.hpp"

namespace armada::svc {

using steady_clock = std::chrono::steady_clock;

/// Where a component starts.
struct join_point {
  bool restart = false;
  /// Where the run is: 0 for a fresh run; for a restart the steps the logger has recorded
  /// (lockstep) or the next tick (realtime); -1 if unknown.
  std::int64_t step = 0;
  /// How long join() has been asked (a restart waits a bounded time for data).
  steady_clock::duration waited{};
  /// A restart by the crash schedule: `step` is exactly where it rejoins (nothing to learn).
  bool scheduled = false;
  /// Realtime: the run's start [s since the Unix epoch], which the leader announces.
  std::optional<double> start_epoch;
};

class component {
public:
  explicit component(service_io& io) : io_(io), inputs_(io) {}
  virtual ~component() = default;
  component(const component&) = delete;
  component& operator=(const component&) = delete;

  /// Its DDS side as the driver uses it.
  service_io& io() { return io_; }
  const std::string& name() const { return io_.name(); }
  /// The inputs the driver may give up on (see input_set).
  input_set& inputs() { return inputs_; }

  /// Realtime: when its step k runs, in exchange periods after t_k (the leader and the
  /// plants 0: they publish the state of step k; a controller 0.5: the state of step k has
  /// arrived and its torque reaches the plant before the plant's next tick). None: it runs
  /// whenever its data arrive (the logger).
  virtual std::optional<double> phase() const = 0;
  /// The last step it runs.
  virtual std::int64_t last_step() const = 0;

  virtual bool prepare() = 0;
  virtual std::optional<std::int64_t> join(const join_point& at) = 0;
  virtual void drain() = 0;
  virtual bool ready(std::int64_t k) = 0;
  virtual void step(std::int64_t k) = 0;
  virtual bool finish(steady_clock::duration waited) = 0;
  virtual void stop() {}
  /// It dies now by the crash schedule, as a killed process would: nothing more is written
  /// (no reports, no stop event); only what a process flushes as it goes is kept (the
  /// logger's rows of the steps it recorded).
  virtual void crash() {}
  /// Now and then while it waits (every protocol::idle_period): flush outputs.
  virtual void housekeeping() {}
  /// Realtime: how many steps ran on an older sample of an input (late inputs).
  virtual std::uint64_t late_steps() const { return 0; }
  /// Before step k: the run has gone past k for this component (its plant went on without
  /// it, or restarted), so it goes on from the returned step instead.
  virtual std::optional<std::int64_t> resync(std::int64_t) { return std::nullopt; }
  /// What a stalled step k waits for (for the stall report).
  virtual std::string waiting_for(std::int64_t) const { return "its inputs"; }
  /// The component's exit status once finished (armada/exit_status.hpp; the logger's says
  /// whether the run is complete and exact).
  virtual int exit_code() const { return 0; }

protected:
  service_io& io_;
  input_set inputs_;
};

}  // namespace armada::svc
