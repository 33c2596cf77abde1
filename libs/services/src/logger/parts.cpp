#include "logger/logger.hpp"

namespace armada::svc {

namespace {
constexpr std::size_t batch = 512;  // the logger is off the critical path: it takes in batches
}

logged_robot::logged_robot(run_context& ctx, input_set& inputs, int i)
    : id(static_cast<std::uint32_t>(i)),
      dof(static_cast<int>(follower_of(ctx, i).arm.links.size())),
      joint(ctx, topics::joint_state, i, "joint", batch),
      ee(ctx, topics::end_effector, i, "end_effector", batch),
      torque(ctx, topics::torque, i, "torque", batch),
      diag(ctx, topics::diagnostics, i, "diagnostics", batch),
      jq(inputs, "the joint state of plant " + std::to_string(i), service_name(service_kind::plant, i)),
      eq(inputs, "the end effector of plant " + std::to_string(i), service_name(service_kind::plant, i)),
      tq(inputs, "the torque of follower " + std::to_string(i), service_name(service_kind::follower, i), service_name(service_kind::plant, i)),
      model(link_lengths(follower_of(ctx, i).arm), ctx.sc().sim.gravity),
      ws(model),
      J(2, model.dof()) {
  const std::string n = std::to_string(i);
  joint.watch("joint state " + n, service_name(service_kind::plant, i));
  ee.watch("end effector " + n, service_name(service_kind::plant, i));
  torque.watch("torque " + n, service_name(service_kind::follower, i));
  diag.watch("diagnostics " + n, service_name(service_kind::follower, i), false);
  if (ctx.cat().reads(ctx.name(), topics::leader_estimate.name(i))) {  // with the leader observer
    estimate.emplace(ctx, topics::leader_estimate, i, "leader estimate", batch);
    estimate->watch("leader estimate " + n, service_name(service_kind::follower, i));
  }
}

void logged_robot::drain() {
  joint.drain(queue_joint(jq.queue(), id, dof));
  ee.drain(queue_ee(eq.queue(), id));
  torque.drain(queue_torque(tq.queue(), id, dof));
  if (estimate) estimate->drain([&](const armada_LeaderState& s) { return check_leader(s, id); });
  // Checked and counted; the statistics recompute sigma_min from the joint state.
  diag.drain([&](const armada_ControllerDiagnostics& s) -> std::optional<reject> {
    if (s.id != id || s.header.sender_id != id) return reject::unknown_sender;
    if (static_cast<std::int64_t>(s.header.step) >= params_step) {  // the law's parameters at the newest step
      params_step = static_cast<std::int64_t>(s.header.step);
      if (params.law.empty()) {  // (fixed per follower: taken once)
        params.law.assign(s.law, strnlen(s.law, sizeof s.law));
        params.names = dds::split_parameter_names(s.parameter_names);
      }
      params.values.assign(s.theta_hat._buffer, s.theta_hat._buffer + s.theta_hat._length);
    }
    return std::nullopt;
  });
}

end_reports::end_reports(run_context& ctx)
    : events(ctx, topics::events, 0, "events", 64, false),
      reports(ctx, topics::service_report, 0, "service reports", 64, false),
      lists(ctx, topics::neighbour_lists, 0, "neighbours", 64, false) {
  // Those of some runs only (realtime; faults): what the catalog lists.
  auto listed = [&](const topic_info& t) { return ctx.cat().reads(ctx.name(), t.name()); };
  if (listed(topics::loop_timing)) timings.emplace(ctx, topics::loop_timing, 0, "timing", 64, false);
  if (listed(topics::link_stats)) links.emplace(ctx, topics::link_stats, 0, "link stats", 64, false);
  if (listed(topics::fault_log)) fault_logs.emplace(ctx, topics::fault_log, 0, "fault log", 16, false);
  events.watch("events", {}, false);
  if (timings) timings->watch("loop timing", {}, false);
  if (links) links->watch("link stats", {}, false);
  if (fault_logs) fault_logs->watch("fault log", {}, false);
  reports.watch("service reports", {}, false);
  lists.watch("neighbour lists", service_name(service_kind::topology), false);
}

void end_reports::drain(spdlog::logger& log_to, const std::function<void(const logged_event&)>& on_event) {
  lists.drain([](const armada_NeighbourList&) -> std::optional<reject> { return std::nullopt; });
  if (fault_logs) fault_logs->drain([](const armada_LinkFaultLog&) -> std::optional<reject> { return std::nullopt; });
  if (timings) timings->drain([&](const armada_LoopTiming& t) -> std::optional<reject> {
    if (t.id != t.header.sender_id) return reject::unknown_sender;
    timing[t.service] = {t.service, t.ticks, t.lateness_p50_us, t.lateness_p99_us, t.lateness_max_us, t.late_inputs, t.deadline_missed};
    return std::nullopt;
  });
  if (links) links->drain([&](const armada_LinkStats& s) -> std::optional<reject> {
    link_stats st;
    st.sent = s.sent;
    st.dropped = s.dropped;
    st.cut = s.cut;
    st.delay_steps_total = s.delay_steps_total;
    st.delay_steps_max = s.delay_steps_max;
    st.missing_steps = s.missing_steps;
    link_by_name[s.link] = st;
    // Plant i reports its torque link, follower i every other (both carry id i).
    link_reporters.insert(service_name(std::string_view(s.link).starts_with("torque->") ? service_kind::plant : service_kind::follower, static_cast<int>(s.id)));
    return std::nullopt;
  });
  reports.drain([&](const armada_ServiceReport& r) -> std::optional<reject> {
    service_account a;
    a.service = r.service;
    a.steps = r.steps;
    a.received = r.received;
    for (std::size_t i = 0; i < a.rejected.size(); ++i) a.rejected[i] = r.rejected[i];
    a.inputs_lost = r.inputs_lost;
    a.inputs_resumed = r.inputs_resumed;
    a.late_steps = r.late_steps;
    a.missed_steps = r.missed_steps;
    a.deadline_missed = r.deadline_missed;
    accounts[a.service] = a;  // a restarted service's report replaces its killed incarnation's
    return std::nullopt;
  });
  events.drain([&](const armada_ServiceEvent& s) -> std::optional<reject> {
    if (s.header.sender_id != logger_sender) log_to.info("event from {}: {}", s.service, s.text);
    logged_event e{s.kind, s.service, s.peer, s.text, s.wall_time, s.value, s.header.step};
    add_incident(incidents, e);
    if (on_event) on_event(e);
    if (!crash_relevant(e.kind)) return std::nullopt;
    if (log.size() < protocol::max_kept_events) {
      log.push_back(std::move(e));
    } else if (events_not_kept++ == 0) {
      log_to.warn("more than {} liveliness, input and restart events: later ones are counted as incidents, not kept for "
                  "the crash analysis", protocol::max_kept_events);
    }
    return std::nullopt;
  });
}

std::vector<std::string> move_outputs_aside(const std::filesystem::path& dir) {
  std::vector<std::string> moved;
  for (const char* name : {"run.mcap", "trajectory.csv", "summary.json"}) {
    const std::filesystem::path from = dir / name;
    if (!std::filesystem::exists(from)) continue;
    for (int n = 1;; ++n) {
      const std::filesystem::path to = dir / (from.stem().string() + ".before-restart-" + std::to_string(n) + from.extension().string());
      if (std::filesystem::exists(to)) continue;
      std::filesystem::rename(from, to);
      moved.push_back(to.filename().string());
      break;
    }
  }
  return moved;
}

}  // namespace armada::svc
