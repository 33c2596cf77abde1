#include "runtime/driver.hpp"

#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "runtime/protocol.hpp"

#include <algorithm>

namespace armada::svc {

bool driver::lifecycle(slot& s, const std::function<join_point()>& where) {
  const auto now = h_.clock.now();
  if (s.st == slot::state::preparing) {
    // Its writers must reach the readers of its first step (0, or where it rejoins).
    if (const auto j = scheduled_join(s)) s.c->io().set_match_step(j->step);
    if (!s.c->prepare()) return false;
    // Every reader and writer the catalog lists for it exists now (a listed reader never
    // made would hang its writer's wait; a missing one would lose what was sent before).
    if (const std::vector<std::string> unmade = s.c->io().unmade_ports(); !unmade.empty())
      throw std::logic_error(fmt::format("{} is listed by the catalog but never made these ports: {} (libs/services/src/ports.cpp)",
                                         s.name, fmt::join(unmade, ", ")));
    s.matched_at = s.c->io().match_step();
    s.st = slot::state::joining;
    s.since = now;
  }
  if (s.st == slot::state::joining) {
    join_point at = where();
    if (at.step < 0) return false;  // where the run is is not known yet
    at.restart = s.restart;
    at.waited = now - s.since;
    if (at.scheduled) s.c->io().set_match_step(at.step);
    const std::optional<std::int64_t> first = s.c->join(at);
    if (!first) return false;
    s.next = s.joined_at = *first;
    s.st = slot::state::running;
    s.since = s.progressed = now;
  }
  return s.st == slot::state::running;
}

bool driver::dies_before(slot& s, std::int64_t k) {
  if (s.restart || !s.crash || k != s.crash->from) return false;
  h_.crash(s);
  return true;
}

bool driver::rejoined_readers_matched(slot& s, std::int64_t k) {
  if (k <= s.matched_at || !std::binary_search(s.rejoins.begin(), s.rejoins.end(), k)) return true;
  s.c->io().set_match_step(k, true);  // only the readers that rejoin with what it writes at k
  if (!s.c->prepare()) return false;
  s.matched_at = k;
  return true;
}

std::optional<join_point> driver::scheduled_join(const slot& s) const {
  if (!s.restart || !s.crash || !s.crash->until) return std::nullopt;
  join_point at;
  at.restart = true;
  at.scheduled = true;
  at.step = *s.crash->until;
  return at;
}

void driver::run_steps(slot& s) {
  component& c = *s.c;
  input_set& in = c.inputs();
  const std::int64_t last = c.last_step();
  while (s.next <= last) {
    const std::int64_t k = s.next;
    if (dies_before(s, k)) return;
    if (!rejoined_readers_matched(s, k)) break;
    in.seen(k);
    if (const auto to = c.resync(k)) {
      s.next = *to;
      continue;
    }
    if (!may_step(s, k)) break;
    if (!c.ready(k)) {
      const auto stalled = h_.clock.now() - s.progressed;
      if (in.may_give_up(stalled) && in.give_up(k, stalled)) continue;
      break;
    }
    c.step(k);
    ++s.next;
    ++s.steps_run;
    s.progressed = h_.clock.now();
    s.stall_text.clear();
  }
  if (s.next > last) begin_finish(s);
}

void driver::begin_finish(slot& s) {
  s.st = slot::state::finishing;
  s.since = h_.clock.now();
  s.c->io().streams_ended();
  finish(s);
}

void driver::finish(slot& s) {
  if (!s.c->finish(h_.clock.now() - s.since)) return;
  const input_set& in = s.c->inputs();
  s.c->io().publish_report(static_cast<std::uint64_t>(s.steps_run), in.lost_count(), in.resumed_count(), s.c->late_steps(),
                        s.missed);
  s.exit_code = s.c->exit_code();
  s.st = slot::state::done;
}

void driver::poll_at(slot& s, steady_clock::time_point at) {
  if (!s.timer) s.timer = h_.clock.make_timer();
  s.timer->at(at, [this, &s] { h_.guarded(s, [this, &s] { poll(s); }); });
}

void driver::report_stall(slot& s, steady_clock::time_point now) {
  const auto limit = h_.cfg.deadline;
  if (now - s.progressed <= limit) return;
  // Before its first step (the run's start: services still coming) a stall is one event,
  // said again only when whom it waits for changes; later, once per deadline.
  const bool starting = s.steps_run == 0;
  if (!starting && now - s.stall_reported <= limit) return;
  std::string waits = s.c->waiting_for(s.next);
  if (starting && waits == s.stall_text) return;
  s.c->io().event(armada_EVENT_DEADLINE_MISSED, fmt::format("step {}: still waiting for {}", s.next, waits), 0,
                  std::chrono::duration<double>(now - s.progressed).count(), static_cast<std::uint64_t>(s.next));
  s.stall_reported = now;
  s.stall_text = std::move(waits);
}

}  // namespace armada::svc
