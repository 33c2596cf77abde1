#pragma once
/// What the runtime needs of a service's DDS side (its events, its peers' liveliness, the
/// crash schedule, its end-of-run publications), as an interface: run_context implements
/// it over DDS; the runtime's tests implement it with plain data (tests/services/
/// test_drivers.cpp), so that input_set, the base component and the drivers run without a
/// DDS domain.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armada.h"
#include "armada/crashes.hpp"

namespace armada::svc {

class service_io {
public:
  virtual ~service_io() = default;

  virtual const std::string& name() const = 0;
  /// Publishes a ServiceEvent and logs it.
  virtual void event(armada_ServiceEventKind kind, const std::string& text, std::uint32_t related = 0, double value = 0.0,
                     std::uint64_t step = 0, const std::string& peer = {}) = 0;
  /// A watched reader of `peer` had live writers and has none now.
  virtual bool peer_lost(const std::string& peer) const = 0;

  /// The crash schedule (run_env): the scheduled crash of `service`, or none; the
  /// incarnation that runs at step k; the steps at which writers wait for a service that
  /// restarts (other than `except`).
  virtual std::optional<outage> outage_of(const std::string& service) const = 0;
  virtual int incarnation_at(const std::string& service, std::int64_t k) const = 0;
  virtual std::vector<std::int64_t> restart_steps(const std::string& except) const = 0;
  /// Whether `service` is up at step k by the crash schedule.
  bool up(const std::string& service, std::int64_t k) const { return up_at(outage_of(service), k); }

  /// The step whose readers its writers must reach before it goes on (see run_context).
  virtual void set_match_step(std::int64_t k, bool rejoining_only = false) = 0;
  virtual std::int64_t match_step() const = 0;
  virtual bool match_rejoining() const = 0;

  /// The readers and writers the catalog lists for it that it has not made ("reads X"),
  /// checked once it is prepared (run_context: ports.hpp).
  virtual std::vector<std::string> unmade_ports() const = 0;

  /// Its last step ran: missed deadlines are no longer counted from here on.
  virtual void streams_ended() = 0;
  /// DEADLINE_MISSED reported so far on its watched entities.
  virtual std::uint64_t deadline_missed() const = 0;
  /// The loop timing of a paced service, and the end-of-run report (durable).
  virtual void publish_timing(std::uint64_t ticks, double p50_us, double p99_us, double max_us, std::uint64_t late_inputs) = 0;
  virtual void publish_report(std::uint64_t steps, std::uint64_t inputs_lost, std::uint64_t inputs_resumed, std::uint64_t late_steps,
                              std::uint64_t missed_steps) = 0;
};

}  // namespace armada::svc
