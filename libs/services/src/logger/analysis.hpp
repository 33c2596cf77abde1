#pragma once
/// What a run's events and reports say about it, as pure functions over typed values (never
/// over an event's text, which is for people): communication incidents per service and
/// peer, the injected crashes and who noticed them, and whether a lockstep run is exact.
#include <span>
#include <string>
#include <vector>

#include "armada.h"
#include "armada/recorder.hpp"

namespace armada::svc {

/// A ServiceEvent as the logger keeps it.
struct logged_event {
  armada_ServiceEventKind kind{};
  std::string service, peer, text;
  double wall = 0, value = 0;
  std::uint64_t step = 0;
};

/// Per (service, peer), in that order: deadline misses, liveliness losses, inputs lost and
/// resumed, from every service's events.
std::vector<link_incidents> incidents_of(std::span<const logged_event> events);
/// Counts one event into `into` (unsorted), as incidents_of does: a run's incidents can be
/// kept as the events come, whatever their number.
void add_incident(std::vector<link_incidents>& into, const logged_event& e);
/// Whether the crash analysis (crashes_of) reads events of this kind: the logger keeps only
/// those (a long run has unboundedly many others, counted as incidents as they come).
bool crash_relevant(armada_ServiceEventKind kind);

/// Per scheduled crash (EVENT_CRASH_INJECTED, from the orchestrator once the service died):
/// the steps it was down (from the kill to its own restart event), who noticed (a
/// liveliness loss or an input down or given up naming it, from the kill's step on and
/// before its restart), and what the others did (its reset and restarted start, inputs from
/// it back). `limit_s`: by when it must be noticed (twice the lease); `step_s`: time.step.
std::vector<crash_report> crashes_of(std::span<const logged_event> events, double limit_s, double step_s);

/// What exactness is judged on.
struct exactness_facts {
  std::vector<service_account> reports;      ///< every report that came
  std::vector<std::string> expected;         ///< the services that should have reported
  std::uint64_t steps_held = 0;              ///< steps the logger recorded with a stream held
  std::int64_t first_step = 0, steps_recorded = 0, last_step = 0;  ///< what was recorded of 0..last_step
  std::uint64_t recording_gaps = 0;
};
/// A lockstep run is exact when no input was given up, every step was recorded from the
/// samples of that step, no stream had a second writer and the run went to its end.
/// Scheduled crashes are part of the scenario: they take nothing from exactness.
exactness exactness_of(const exactness_facts& f);

}  // namespace armada::svc
