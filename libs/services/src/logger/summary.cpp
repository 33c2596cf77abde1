// summary.json's run section, from what the logger recorded and what every service reported.
#include "logger/logger.hpp"

namespace armada::svc {

run_info assemble_run_info(const run_facts& f) {
  const scenario& sc = f.ctx.sc();
  const end_reports& r = f.reports;
  const std::int64_t K = f.ctx.steps();
  const std::size_t N = sc.sim.followers.size();
  run_info info;
  info.steps = std::max<std::int64_t>(0, std::min<std::int64_t>(f.next_step, K + 1) - f.first_step);  // (none recorded: 0)
  info.wall_seconds = f.wall_seconds;
  info.mode = std::string("dds-") + to_string(sc.mode);
  // Paced services' loop timing and the deadline misses every service was told of.
  if (f.ctx.cat().find_topic(topics::loop_timing.name())) {
    std::uint64_t missed = f.ctx.deadline_missed();
    for (const auto& [service, t] : r.timing) {
      missed += t.deadline_missed;
      info.timing.push_back(t);
    }
    info.deadline_missed = missed;
  }
  info.incidents = r.incidents;  // counted as the events came (every one)
  std::sort(info.incidents.begin(), info.incidents.end(),
            [](const link_incidents& a, const link_incidents& b) { return std::tie(a.service, a.peer) < std::tie(b.service, b.peer); });
  info.crashes = crashes_of(r.log, 2 * f.ctx.options().lease, sc.sim.step.seconds());
  // Links in the order simulate lists them: per robot i, the leader link, the neighbour
  // links by neighbour, its joint link, its neighbours' estimate links, its torque link.
  for (int i = 1; i <= static_cast<int>(N); ++i) {
    auto add = [&](link_kind k, int from) {
      if (auto it = r.link_by_name.find(link_name(k, from, i)); it != r.link_by_name.end()) info.links.push_back(*it);
    };
    add(link_kind::leader, 0);
    for (int j = 1; j <= static_cast<int>(N); ++j) add(link_kind::neighbour, j);
    add(link_kind::joint, i);
    for (int j = 1; j <= static_cast<int>(N); ++j) add(link_kind::estimate, j);
    add(link_kind::torque, i);
  }
  info.recording = f.recording;
  // Every service's own account, the logger's included.
  for (const auto& [service, a] : r.accounts) info.services.push_back(a);
  service_account mine;
  mine.service = f.ctx.name();
  mine.steps = static_cast<std::uint64_t>(std::max<std::int64_t>(0, f.next_step - f.first_step));
  mine.received = f.ctx.intake().received;
  mine.rejected = f.ctx.intake().rejected;
  mine.deadline_missed = f.ctx.deadline_missed();
  mine.inputs_lost = f.inputs_lost;
  mine.inputs_resumed = f.inputs_resumed;
  info.services.push_back(mine);
  info.external = f.ctx.options().external;
  for (service_account& a : info.services)
    a.external = std::find(info.external.begin(), info.external.end(), a.service) != info.external.end();
  if (sc.mode == time_mode::lockstep) {
    exactness_facts x;
    x.reports = info.services;
    for (const std::string& s : service_names(static_cast<int>(N)))  // not those the schedule leaves dead at the end
      if (s != f.ctx.name() && f.ctx.env().up(s, K)) x.expected.push_back(s);
    x.steps_held = f.steps_held;
    x.first_step = f.first_step;
    x.steps_recorded = info.steps;
    x.last_step = K;
    if (f.recording)
      for (const recorded_stream& s : f.recording->streams) x.recording_gaps += s.gaps;
    info.exact = exactness_of(x);
  }
  return info;
}

}  // namespace armada::svc
