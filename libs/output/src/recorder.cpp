#include "armada/recorder.hpp"

#include <cerrno>
#include <cstring>

#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace armada {

void append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

namespace {
void append_int(std::string& out, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}
void append_time(std::string& out, sim_time t) { append_number(out, t.seconds()); }
}  // namespace

trajectory_csv::trajectory_csv(const std::string& path, int max_dof) : path_(path), max_dof_(max_dof) {
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw std::runtime_error(path + ": cannot open for writing");
  std::string h = "t,follower,x_1,x_2,xd_1,xd_2,e_norm";
  for (const char* name : {"q", "qd", "tau"})
    for (int k = 1; k <= max_dof; ++k) h += std::string(",") + name + "_" + std::to_string(k);
  h += '\n';
  buf_ = std::move(h);
  buf_.reserve(1 << 20);
}

trajectory_csv::~trajectory_csv() {
  if (f_) {
    std::fwrite(buf_.data(), 1, buf_.size(), f_);
    std::fclose(f_);
  }
}

void trajectory_csv::row(sim_time t, int follower, const Eigen::Vector2d& x, const Eigen::Vector2d& xd, double e_norm,
                         const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                         const Eigen::Ref<const Eigen::VectorXd>& tau) {
  append_time(buf_, t);
  buf_ += ',';
  append_int(buf_, follower);
  for (double v : {x[0], x[1], xd[0], xd[1], e_norm}) {
    buf_ += ',';
    append_number(buf_, v);
  }
  for (const Eigen::Ref<const Eigen::VectorXd>* vec : {&q, &qd, &tau})
    for (int k = 0; k < max_dof_; ++k) {
      buf_ += ',';
      if (k < vec->size()) append_number(buf_, (*vec)[k]);
    }
  buf_ += '\n';
  if (buf_.size() > (1u << 20)) flush();
}

void trajectory_csv::flush() {
  // The OS's reason (a full disk: "No space left on device") goes with the file's name.
  errno = 0;
  if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size())
    throw std::runtime_error(path_ + ": write failed: " + (errno != 0 ? std::strerror(errno) : "short write"));
  buf_.clear();
  if (std::fflush(f_) != 0) throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
}

run_recorder::run_recorder(const scenario& sc, const std::string& csv_path)
    : sample_every_(sc.output.sample_period / sc.sim.step), last_step_(sc.sim.duration / sc.sim.step) {
  const sim_time end = sim_time::from_ns(sc.sim.duration.ns());
  int max_dof = 0;
  for (const auto& f : sc.sim.followers) {
    stats_.emplace_back(end, sc.sim.step, sim_duration::from_seconds(10.0));
    max_dof = std::max(max_dof, static_cast<int>(f.arm.links.size()));
  }
  if (!csv_path.empty()) csv_ = std::make_unique<trajectory_csv>(csv_path, max_dof);
}

void run_recorder::on_step(std::int64_t k, sim_time t, const leader_sample& leader, std::span<const follower_view> followers) {
  scratch_.resize(followers.size());
  for (std::size_t i = 0; i < followers.size(); ++i) {
    const follower_view& f = followers[i];
    step_record& r = scratch_[i];
    r.id = f.id;
    r.x = *f.x;
    r.n = static_cast<int>(f.q->size());
    r.q = f.q->data();
    r.qd = f.qd->data();
    r.tau = f.tau->data();
    r.sigma_min = f.sigma_min;
    r.singular = f.singular;
    r.diverged = f.diverged;
    // The law's parameters as the run ends (as the follower service's last diagnostics
    // give them over DDS), not copied at every step.
    if (k == last_step_ && f.law && f.parameters)
      set_parameters(i, f.law->name(), f.law->parameter_names(), {f.parameters->data(), static_cast<std::size_t>(f.parameters->size())});
  }
  add(k, t, leader.x, scratch_);
}

void run_recorder::add(std::int64_t k, sim_time t, const Eigen::Vector2d& x_d, std::span<const step_record> followers) {
  for (std::size_t i = 0; i < followers.size(); ++i) {
    const step_record& f = followers[i];
    tracking_statistics& st = stats_[i];
    const Eigen::Map<const Eigen::VectorXd> q(f.q, f.n), qd(f.qd, f.n), tau(f.tau, f.n);
    const double e = (f.x - x_d).norm();
    if (f.diverged) st.mark_diverged(*f.diverged);
    else st.add(t, e, tau.lpNorm<Eigen::Infinity>(), f.sigma_min, f.singular);
    if (csv_ && k % sample_every_ == 0) csv_->row(t, f.id, f.x, x_d, e, q, qd, tau);
  }
}

void run_recorder::set_parameters(std::size_t i, std::string_view law, const std::vector<std::string>& names, std::span<const double> values) {
  if (laws_.size() <= i) laws_.resize(stats_.size() > i ? stats_.size() : i + 1);
  law_parameters& p = laws_[i];
  if (p.law != law) p.law.assign(law);
  if (p.names.size() != names.size()) p.names = names;
  p.values.assign(values.begin(), values.end());  // (no allocation once sized)
}

void run_recorder::finish() {
  if (csv_) csv_->flush();
}

namespace {
nlohmann::json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
nlohmann::json opt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
/// A measured figure, or null when nothing was measured or it is not finite (JSON has no
/// NaN; nlohmann would write null anyway, but a placeholder must never look measured).
nlohmann::json figure(bool measured, double v) { return measured && std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// summary.json's followers (figures) and initial (the drawn initial values).
std::pair<nlohmann::json, nlohmann::json> followers_json(const scenario& sc, const std::vector<tracking_statistics>& stats,
                                                        const std::vector<law_parameters>& laws) {
  using nlohmann::json;
  json followers = json::array(), initial = json::array();
  for (std::size_t i = 0; i < stats.size(); ++i) {
    const auto& s = stats[i];
    const auto& f = sc.sim.followers[i];
    json tb = json::object();
    const char* names[] = {"0.1", "0.01", "0.001"};
    for (std::size_t b = 0; b < tracking_statistics::bounds.size(); ++b) tb[names[b]] = opt(s.t_below(b));
    // A diverged follower has no tail and no final error: null, not a misleading number.
    // Its max_abs_tau / min_sigma_J cover the steps before the divergence (measured_steps
    // of them); with none measured they are null.
    const bool measured = s.measured_steps() > 0;
    followers.push_back({{"id", f.id},
                         {"t_below", tb},
                         {"rms_e_last10", figure(!s.diverged() && s.tail_steps() > 0, s.rms_tail())},
                         {"final_e_norm", figure(!s.diverged() && measured, s.last_e_norm())},
                         {"max_abs_tau", figure(measured, s.max_abs_tau())},
                         {"min_sigma_J", figure(measured, s.min_sigma())},
                         {"singular_steps", s.singular_steps()},
                         {"measured_steps", s.measured_steps()},
                         {"diverged", s.diverged() ? json(s.diverged()->seconds()) : json(false)}});
    // Its law and the law's own parameters by name at the end (the paper's: Theta_hat).
    if (i < laws.size() && !laws[i].law.empty()) {
      json params = json::array();
      for (std::size_t k = 0; k < laws[i].names.size() && k < laws[i].values.size(); ++k)
        params.push_back({{"name", laws[i].names[k]}, {"value", figure(true, laws[i].values[k])}});
      followers.back()["law"] = laws[i].law;
      followers.back()["parameters"] = params;
    }
    initial.push_back({{"id", f.id}, {"q", vec(f.q0)}, {"qd", vec(f.qd0)}, {"theta_hat", vec(f.theta_hat0)}});
  }
  return {followers, initial};
}

/// summary.json's faults: each link's counts and delays, and the totals.
nlohmann::json faults_json(const scenario& sc, const run_info& run) {
  using nlohmann::json;
  json links = json::array();
  std::uint64_t sent = 0, dropped = 0;
  for (const auto& [name, s] : run.links) {
    links.push_back({{"link", name}, {"sent", s.sent}, {"dropped", s.dropped}, {"cut", s.cut},
                     {"mean_delay_steps", s.sent > s.dropped ? json(static_cast<double>(s.delay_steps_total) /
                                                                    static_cast<double>(s.sent - s.dropped))
                                                             : json(nullptr)},
                     {"max_delay_steps", s.delay_steps_max}, {"missing_steps", s.missing_steps}});
    sent += s.sent;
    dropped += s.dropped;
  }
  return {{"seed", sc.sim.faults.seed}, {"sent", sent}, {"dropped", dropped}, {"links", links}};
}

/// summary.json's crashes: each scheduled or detected crash, who noticed it and when.
nlohmann::json crashes_json(const run_info& run) {
  using nlohmann::json;
  json crashes = json::array();
  for (const crash_report& c : run.crashes) {
    json det = json::array();
    std::optional<double> first;
    for (const auto& d : c.detections) {
      det.push_back({{"by", d.by}, {"how", d.how}, {"after_s", d.after_s}});
      if (!first || d.after_s < *first) first = d.after_s;
    }
    crashes.push_back({{"service", c.service},
                       {"killed_at_s", c.at_s},
                       {"killed_at_step", c.killed_at_step},
                       {"restarted", c.rejoined_at_step.has_value()},
                       {"rejoined_at_step", c.rejoined_at_step ? json(*c.rejoined_at_step) : json(nullptr)},
                       {"down_s", c.down_s ? json(*c.down_s) : json(nullptr)},
                       {"detected", first.has_value()},
                       {"detected_after_s", first ? json(*first) : json(nullptr)},
                       {"limit_s", c.limit_s},
                       {"detected_in_time", first.has_value() && *first <= c.limit_s},
                       {"detections", det},
                       {"notes", c.notes}});
  }
  return crashes;
}

/// summary.json's services: each service's own account of its steps and inputs.
nlohmann::json services_json(const run_info& run) {
  using nlohmann::json;
  json services = json::array();
  static constexpr const char* reasons[6] = {"other_run", "unknown_sender", "wrong_dimension", "not_finite", "step_backwards",
                                             "duplicate_step"};
  for (const service_account& a : run.services) {
    json rejected = json::object();
    for (std::size_t i = 0; i < a.rejected.size(); ++i) rejected[reasons[i]] = a.rejected[i];
    services.push_back({{"service", a.service}, {"steps", a.steps}, {"received", a.received}, {"rejected", rejected},
                        {"inputs_lost", a.inputs_lost}, {"inputs_resumed", a.inputs_resumed}, {"late_steps", a.late_steps},
                        {"missed_steps", a.missed_steps}, {"deadline_missed", a.deadline_missed}, {"external", a.external}});
  }
  return services;
}
}  // namespace

void write_summary(const std::string& path, const scenario& sc, const std::vector<tracking_statistics>& stats,
                   const run_info& run) {
  using nlohmann::json;
  auto [followers, initial] = followers_json(sc, stats, run.laws);
  const double sim_s = sc.sim.duration.seconds();
  json doc = {{"scenario", {{"name", sc.name}, {"file", sc.file}, {"seed", sc.seed}, {"duration", sim_s},
                            {"step", sc.sim.step.seconds()}, {"substep", sc.sim.substep.seconds()},
                            {"sample_period", sc.output.sample_period.seconds()}}},
              {"followers", followers},
              {"initial", initial},
              {"run", {{"mode", run.mode}, {"steps", run.steps}, {"wall_seconds", run.wall_seconds},
                       {"real_time_factor", run.wall_seconds > 0 ? json(sim_s / run.wall_seconds) : json(nullptr)}}}};
  if (const auto& a = sc.substep_auto)  // (the substep above is the chosen one: the run reproduces with it)
    doc["scenario"]["substep_auto"] = {{"tolerance", a->tolerance}, {"horizon", a->horizon.seconds()}, {"estimate", a->estimate}};
  // Which followers diverged and when, in one place (also when none did: an empty list).
  json diverged = json::array();
  for (std::size_t i = 0; i < stats.size(); ++i)
    if (const auto d = stats[i].diverged()) diverged.push_back({{"id", sc.sim.followers[i].id}, {"at", d->seconds()}});
  doc["run"]["diverged"] = diverged;
  if (run.threads) doc["run"]["threads"] = *run.threads;
  if (run.deadline_missed) doc["run"]["deadline_missed"] = *run.deadline_missed;
  if (!run.links.empty()) doc["faults"] = faults_json(sc, run);
  if (run.recording) {
    json streams = json::array();
    std::uint64_t total = 0, gaps = 0;
    for (const recorded_stream& r : run.recording->streams) {
      streams.push_back({{"topic", r.topic}, {"sender_id", r.sender_id}, {"received", r.received}, {"recorded", r.recorded},
                         {"gaps", r.gaps}, {"first_step", r.first_step}, {"last_step", r.last_step}});
      total += r.recorded;
      gaps += r.gaps;
    }
    doc["recording"] = {{"file", run.recording->file}, {"messages", total}, {"gaps", gaps}, {"topics", streams}};
  }
  if (run.resumed_at_step) {
    doc["recording"]["resumed_at_step"] = *run.resumed_at_step;
    doc["recording"]["previous_files"] = run.previous_files;
  }
  if (!run.incidents.empty()) {
    json inc = json::array();
    for (const link_incidents& i : run.incidents)
      inc.push_back({{"service", i.service}, {"peer", i.peer}, {"deadline_missed", i.deadline_missed},
                     {"liveliness_lost", i.liveliness_lost}, {"inputs_lost", i.inputs_lost}, {"inputs_resumed", i.inputs_resumed}});
    doc["incidents"] = inc;
  }
  if (!run.crashes.empty()) doc["crashes"] = crashes_json(run);
  if (!run.timing.empty()) {
    json timing = json::array();
    for (const loop_timing& t : run.timing)
      timing.push_back({{"service", t.service}, {"ticks", t.ticks}, {"lateness_p50_us", t.lateness_p50_us},
                        {"lateness_p99_us", t.lateness_p99_us}, {"lateness_max_us", t.lateness_max_us},
                        {"late_inputs", t.late_inputs}, {"deadline_missed", t.deadline_missed}});
    doc["run"]["timing"] = timing;
  }
  if (!run.services.empty()) {
    doc["services"] = services_json(run);
    doc["run"]["external"] = run.external;
  }
  if (run.exact) {
    const exactness& x = *run.exact;
    doc["run"]["exact"] = x.exact;
    doc["run"]["exactness"] = {{"reasons", x.reasons},
                               {"inputs_lost", x.inputs_lost},
                               {"steps_held", x.steps_held},
                               {"steps_missing", x.steps_missing},
                               {"duplicate_samples", x.duplicate_samples},
                               {"recording_gaps", x.recording_gaps},
                               {"services_unreported", x.services_unreported}};
  }
  if (run.integration_check) {
    const substep_check& c = *run.integration_check;
    json fs = json::array();
    for (const substep_deviation& d : c.followers)
      fs.push_back({{"id", d.id}, {"max_dx", d.max_dx}, {"max_dq", d.max_dq},
                    {"diverged", d.diverged ? json(d.diverged->seconds()) : json(false)}});
    doc["substep_check"] = {{"substep", c.substep.seconds()}, {"reference_substep", c.reference.seconds()},
                            {"horizon", c.horizon.seconds()}, {"max_dx", c.max_dx()}, {"followers", fs}};
  }
  if (run.live) doc["live"] = nlohmann::json::parse(*run.live);
  errno = 0;
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
  out << doc.dump(2) << '\n';
  out.flush();
  if (!out) throw std::runtime_error(path + ": write failed: " + (errno != 0 ? std::strerror(errno) : "stream error"));
}

}  // namespace armada
