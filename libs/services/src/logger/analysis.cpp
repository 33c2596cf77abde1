#include "logger/analysis.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <optional>

namespace armada::svc {

void add_incident(std::vector<link_incidents>& out, const logged_event& e) {
  if (e.peer.empty() || e.service.empty() || e.kind == armada_EVENT_CRASH_INJECTED || e.kind == armada_EVENT_RESTARTED) return;
  auto it = std::find_if(out.begin(), out.end(), [&](const link_incidents& i) { return i.service == e.service && i.peer == e.peer; });
  if (it == out.end()) it = out.insert(out.end(), link_incidents{e.service, e.peer});
  switch (e.kind) {
    case armada_EVENT_DEADLINE_MISSED: it->deadline_missed += static_cast<std::uint64_t>(e.value); break;
    case armada_EVENT_LIVELINESS_CHANGED: ++it->liveliness_lost; break;
    case armada_EVENT_INPUT_LOST: ++it->inputs_lost; break;
    case armada_EVENT_INPUT_RESUMED: ++it->inputs_resumed; break;
    default: break;
  }
}

std::vector<link_incidents> incidents_of(std::span<const logged_event> events) {
  std::vector<link_incidents> out;
  for (const logged_event& e : events) add_incident(out, e);
  std::sort(out.begin(), out.end(),
            [](const link_incidents& a, const link_incidents& b) { return std::tie(a.service, a.peer) < std::tie(b.service, b.peer); });
  return out;
}

bool crash_relevant(armada_ServiceEventKind kind) {
  switch (kind) {
    case armada_EVENT_CRASH_INJECTED:
    case armada_EVENT_RESTARTED:
    case armada_EVENT_RESET:
    case armada_EVENT_STARTED:
    case armada_EVENT_LIVELINESS_CHANGED:
    case armada_EVENT_INPUT_LOST:
    case armada_EVENT_INPUT_RESUMED: return true;
    default: return false;
  }
}

std::vector<crash_report> crashes_of(std::span<const logged_event> events, double limit_s, double step_s) {
  std::vector<crash_report> out;
  for (const logged_event& kill : events) {
    if (kill.kind != armada_EVENT_CRASH_INJECTED) continue;
    // The dying service's own event and the orchestrator's name the same crash (one per service).
    if (std::any_of(out.begin(), out.end(), [&](const crash_report& c) { return c.service == kill.peer; })) continue;
    double death = kill.wall;
    for (const logged_event& e : events)
      if (e.kind == armada_EVENT_CRASH_INJECTED && e.peer == kill.peer) death = std::min(death, e.wall);
    crash_report c;
    c.service = kill.peer;
    c.at_s = kill.value;
    c.killed_at_step = static_cast<std::int64_t>(kill.step);
    c.limit_s = limit_s;
    // Its restart: its own RESTARTED (or, for a plant, RESET) at a step after the kill.
    std::optional<double> rejoin_wall;
    for (const logged_event& e : events) {
      const bool own = e.service == c.service && ((e.kind == armada_EVENT_RESTARTED && e.peer.empty()) || e.kind == armada_EVENT_RESET);
      if (own && static_cast<std::int64_t>(e.step) >= c.killed_at_step &&
          (!c.rejoined_at_step || static_cast<std::int64_t>(e.step) < *c.rejoined_at_step)) {
        c.rejoined_at_step = static_cast<std::int64_t>(e.step);
        rejoin_wall = e.wall;
      }
    }
    if (c.rejoined_at_step) c.down_s = static_cast<double>(*c.rejoined_at_step - c.killed_at_step) * step_s;
    for (const logged_event& e : events) {
      const auto step = static_cast<std::int64_t>(e.step);
      const bool before_rejoin_wall = !rejoin_wall || e.wall < *rejoin_wall;
      const bool in_outage = step >= c.killed_at_step && (!c.rejoined_at_step || step < *c.rejoined_at_step);
      const bool noticed = e.peer == c.service && e.service != c.service &&
                           ((e.kind == armada_EVENT_LIVELINESS_CHANGED && e.wall >= death && before_rejoin_wall) ||
                            (e.kind == armada_EVENT_INPUT_LOST && in_outage));
      if (noticed) {
        const std::string how = e.kind == armada_EVENT_LIVELINESS_CHANGED ? "liveliness" : "input_lost";
        const bool known = std::any_of(c.detections.begin(), c.detections.end(),
                                       [&](const crash_report::detection& d) { return d.by == e.service && d.how == how; });
        if (!known) c.detections.push_back({e.service, how, std::max(0.0, e.wall - death)});
      }
      // What the others did: the restarted service's reset and start, inputs from it back.
      const bool own_restart = rejoin_wall && e.wall >= *rejoin_wall && e.service == c.service &&
                               (e.kind == armada_EVENT_RESET || e.kind == armada_EVENT_STARTED || (e.kind == armada_EVENT_RESTARTED && e.peer.empty()));
      const bool back = e.kind == armada_EVENT_INPUT_RESUMED && e.peer == c.service && c.rejoined_at_step && step >= *c.rejoined_at_step;
      if (own_restart || back) c.notes.push_back(fmt::format("{} (+{:.3f} s)", e.text, e.wall - death));
    }
    out.push_back(std::move(c));
  }
  return out;
}

exactness exactness_of(const exactness_facts& f) {
  exactness x;
  std::vector<std::string> losers, duplicated;
  for (const service_account& a : f.reports) {
    x.inputs_lost += a.inputs_lost;
    if (a.inputs_lost > 0) losers.push_back(fmt::format("{} ({})", a.service, a.inputs_lost));
    const std::uint64_t dup = a.rejected[4] + a.rejected[5];  // step_backwards, duplicate_step
    x.duplicate_samples += dup;
    if (dup > 0) duplicated.push_back(fmt::format("{} ({})", a.service, dup));
  }
  std::vector<std::string> silent;
  for (const std::string& s : f.expected)
    if (std::none_of(f.reports.begin(), f.reports.end(), [&](const service_account& a) { return a.service == s; })) silent.push_back(s);
  x.services_unreported = silent.size();
  x.steps_held = f.steps_held;
  const std::int64_t want = f.last_step + 1 - f.first_step;
  x.steps_missing = static_cast<std::uint64_t>(std::max<std::int64_t>(0, want - f.steps_recorded));
  x.recording_gaps = f.recording_gaps;
  auto join = [](const std::vector<std::string>& v) { return fmt::format("{}", fmt::join(v, ", ")); };
  if (x.inputs_lost > 0)
    x.reasons.push_back(fmt::format("{} lockstep inputs were given up (their samples did not come), by {}", x.inputs_lost, join(losers)));
  if (x.steps_held > 0) x.reasons.push_back(fmt::format("{} steps were recorded with a stream held or missing", x.steps_held));
  if (x.steps_missing > 0)
    x.reasons.push_back(fmt::format("{} of the run's {} steps were not recorded", x.steps_missing, want));
  if (x.duplicate_samples > 0)
    x.reasons.push_back(fmt::format("{} samples came again or out of order (a second writer on a stream?), refused by {}",
                                    x.duplicate_samples, join(duplicated)));
  if (!silent.empty()) x.reasons.push_back("no end-of-run report from " + join(silent));
  x.exact = x.reasons.empty();
  return x;
}

}  // namespace armada::svc
