// The logger service: records every topic of the run into run.mcap as it travelled, and
// every step, once all its samples are in and in step order, into trajectory.csv and the
// statistics of summary.json (the same run_recorder `armada simulate` uses, so that the
// outputs agree bit for bit). Its progress paces lockstep runs.
#include "logger/logger.hpp"
#include "logger/live_feed.hpp"

#include "armada/exit_status.hpp"

namespace armada::svc {

namespace {

class logger final : public component {
  run_context& ctx_;  // its DDS side
public:
  explicit logger(run_context& ctx)
      : component(ctx), ctx_(ctx),
        dir_(ctx.options().out_dir),
        K_(ctx.steps()),
        leaders_(ctx, topics::leader, 0, service_name(service_kind::leader), 512),
        lq_(inputs_, "the leader state", service_name(service_kind::leader)),
        reports_(ctx) {
    if (dir_.empty()) throw input_error("the logger needs --out DIR");
    std::filesystem::create_directories(dir_);
    if (!ctx.options().live.empty()) live_ = std::make_unique<live_feed>(ctx);  // refuses a port it cannot listen on
    leaders_.watch("leader state", service_name(service_kind::leader));
    for (int i = 1; i <= static_cast<int>(ctx.sc().sim.followers.size()); ++i)
      robots_.push_back(std::make_unique<logged_robot>(ctx, inputs_, i));
    records_.resize(robots_.size());
    for (const auto& r : robots_) no_torque_.push_back({small_vector::Zero(r->dof), false});
  }

  std::optional<double> phase() const override { return std::nullopt; }
  std::int64_t last_step() const override { return K_; }
  /// Whom step k waits for, by name ("samples of leader, plant-2, follower-3"): at a
  /// realtime start, the services not there yet.
  std::string waiting_for(std::int64_t k) const override {
    const std::vector<std::string> who = inputs_.missing_peers(k);
    if (who.empty()) return "a first value of every stream";
    std::string text = "samples of ";
    for (std::size_t i = 0; i < who.size(); ++i) text.append(i ? ", " : "").append(who[i]);
    return text;
  }
  bool prepare() override { return true; }

  std::optional<std::int64_t> join(const join_point& at) override {
    if (!rec_) open(at.restart);
    if (!at.restart) return 0;
    // A restart joins where the run is: by the crash schedule exactly there, else at the
    // first step at which every stream has data.
    const auto first =
        at.scheduled ? std::optional(at.step) : first_step_with_data(at, protocol::restart_patience, 0, [&](auto&& fn) { for_each_queue(fn); });
    if (!first) return std::nullopt;
    first_step_ = *first;
    ctx_.event(armada_EVENT_RESTARTED, fmt::format("logger restarted: recording from step {}", first_step_), 0, 0.0,
               static_cast<std::uint64_t>(first_step_));
    return first_step_;
  }

  void drain() override {
    if (!rec_ || written_) return;  // nothing is taken before the recording is open or after it closed
    leaders_.drain(queue_leader(lq_.queue()));
    for (auto& r : robots_) r->drain();
    reports_.drain(ctx_.log(), [this](const logged_event& e) {
      if (live_) live_->event(e);
    });
  }

  bool ready(std::int64_t k) override {
    bool ok = stream_ready(lq_, last_leader_, k, true);
    for (auto& r : robots_)
      ok = ok && stream_ready(r->jq, r->last_joint, k, true) && stream_ready(r->eq, r->last_ee, k, true) &&
           stream_ready(r->tq, r->last_torque, k, false);
    return ok;
  }

  void step(std::int64_t k) override;

  bool finish(steady_clock::duration waited) override;
  void stop() override {
    if (written_) return;
    if (!rec_) {  // stopped before it opened the recording: there is nothing to write
      ctx_.log().warn("stopped before the recording began: no outputs written");
      return;
    }
    ctx_.log().warn("stopped at step {} of {}: outputs cover the steps recorded so far", next_, K_);
    write_outputs();
  }
  /// Dying by the schedule, it leaves what it recorded on disk, as its flushes would have
  /// by now on a slower run: every row up to its last step, and run.mcap up to its last chunk.
  void crash() override {
    if (!rec_) return;
    rec_->flush();
    if (mcap_) mcap_->flush_chunk();
  }
  void housekeeping() override { flush_if_due(); }
  int exit_code() const override { return exit_code_; }

private:
  /// Step k need not wait for this stream: its sample of step k is in, its sender is past
  /// k (it restarted), it is given up or down by the crash schedule; and there is a value to record (a torque may be
  /// missing: a follower without inputs published none, and its plant held nothing).
  template <class P>
  static bool stream_ready(step_input<P>& in, const std::optional<P>& last, std::int64_t k, bool needs_value) {
    const bool settled = in.has(k) || in.skipped(k) || in.lost(k) || !in.expected(k);
    return settled && (!needs_value || last || in.held(k));
  }
  /// The value recorded for a stream at step k: its sample of the step, or the newest
  /// before it. Returns whether it was the step's own.
  template <class P>
  static bool take_value(step_input<P>& in, std::optional<P>& last, std::int64_t k) {
    const P* v = in.held(k);
    if (v) last = *v;
    return (v && in.fresh(k)) || !in.expected(k);
  }
  template <class F>
  void for_each_queue(F&& fn) {
    fn(lq_.queue());
    for (auto& r : robots_) {
      fn(r->jq.queue());
      fn(r->eq.queue());
      fn(r->tq.queue());
    }
  }
  void open(bool restart);
  void flush_if_due();
  void write_outputs();

  std::filesystem::path dir_;
  std::int64_t K_;
  inbox<armada_LeaderState> leaders_;
  step_input<leader_sample> lq_;
  std::optional<leader_sample> last_leader_;
  std::vector<std::unique_ptr<logged_robot>> robots_;
  end_reports reports_;
  std::optional<run_recording> mcap_;
  std::unique_ptr<live_feed> live_;
  std::unique_ptr<run_recorder> rec_;
  std::vector<step_record> records_;
  std::vector<torque_payload> no_torque_;
  std::vector<std::string> previous_files_;
  bool restarted_ = false;
  std::int64_t first_step_ = 0, next_ = 0;
  std::uint64_t held_ = 0;
  std::optional<steady_clock::time_point> t0_;
  steady_clock::time_point last_progress_{}, last_flush_{};
  bool written_ = false;
  int exit_code_ = 0;
};

void logger::open(bool restart) {
  restarted_ = restart;
  // A restarted logger keeps what its previous incarnation recorded (moved aside).
  if (restart) previous_files_ = move_outputs_aside(dir_);
  if (ctx_.options().record) mcap_.emplace(dir_ / "run.mcap", ctx_);
  if (mcap_ || live_) {
    // Everything of the run goes into run.mcap and to the live view, as it travelled:
    // every stream the catalog says the logger reads.
    std::set<std::string> tapped;
    auto tap = [this, &tapped]<class T>(inbox<T>& in) {
      const bool stepped = ctx_.cat().topic(in.topic()).stepped;
      const std::optional<std::uint16_t> ch = mcap_ ? std::optional(mcap_->channel<T>(in.topic(), stepped)) : std::nullopt;
      const std::uint32_t live_ch = live_ ? live_->channel<T>(in.topic(), stepped) : 0;
      in.record_to([this, ch, live_ch](const T& s, std::span<const std::byte> cdr) {
        if (ch) mcap_->record(*ch, s.header, cdr);
        if (live_) live_->record(live_ch, s.header, cdr);
      });
      tapped.insert(in.topic());
    };
    tap(leaders_);
    reports_.for_each_stream(tap);
    for (auto& r : robots_) r->for_each_stream(tap);
    for (const input_port& in : ctx_.cat().service(ctx_.name()).inputs)
      if (!tapped.count(in.topic)) throw std::logic_error("the logger reads " + in.topic + " (the catalog) but records no stream of it");
  }
  rec_ = std::make_unique<run_recorder>(ctx_.sc(), (dir_ / "trajectory.csv").string());
  ctx_.event(armada_EVENT_STARTED, fmt::format("logger started, writing to {}", dir_.string()));
  if (live_)  // peer "live": the orchestrator prints where to connect
    ctx_.event(armada_EVENT_INFO, fmt::format("live view on http://{0}/ (Foxglove: ws://{0})", live_->endpoint()), 0, 0.0, 0, "live");
}

void logger::step(std::int64_t k) {
  // A stream down by the crash schedule is held as simulate holds it: that is exact.
  bool exact = take_value(lq_, last_leader_, k);
  for (auto& r : robots_)
    exact = take_value(r->jq, r->last_joint, k) & take_value(r->eq, r->last_ee, k) & take_value(r->tq, r->last_torque, k) & exact;
  if (!exact) ++held_;
  const sim_time tk = sim_time::at_step(k, ctx_.sc().sim.step);
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    logged_robot& r = *robots_[i];
    const joint_payload& j = *r.last_joint;
    const torque_payload& t = r.last_torque ? *r.last_torque : no_torque_[i];
    if (!r.diverged && (j.diverged || t.diverged)) r.diverged = tk;
    step_record& rr = records_[i];
    rr.id = static_cast<int>(r.id);
    rr.x = r.last_ee->x;
    rr.n = r.dof;
    rr.q = j.q.data();
    rr.qd = j.qd.data();
    rr.tau = t.tau.data();
    // sigma_min(J(q_k)) with the controller's own functions: the same bits it used.
    r.ws.set_angles(j.q);
    jacobian(r.ws, r.J);
    rr.sigma_min = sigma_min_2xn(r.J);
    rr.singular = rr.sigma_min < ctx_.sc().sim.followers[i].controller.singular_threshold;
    rr.diverged = r.diverged;
  }
  const auto now = steady_clock::now();
  if (!t0_) t0_ = now;
  rec_->add(k, tk, last_leader_->x, records_);
  if (live_) live_->step(tk, last_leader_->x, records_);
  next_ = k + 1;
  // Progress (steps recorded so far) paces lockstep runs and feeds armada run's display.
  if (k % protocol::progress_period_steps == 0 || now - last_progress_ > protocol::progress_interval || k == K_) {
    last_progress_ = now;
    ctx_.progress(next_, sim_time::at_step(next_, ctx_.sc().sim.step).seconds());
  }
  flush_if_due();
}

void logger::flush_if_due() {
  if (!rec_) return;
  if (mcap_) mcap_->flush_if_due();
  const auto now = steady_clock::now();
  if (now - last_flush_ > protocol::output_flush_interval) {  // as often as run.mcap's chunks
    rec_->flush();
    last_flush_ = now;
  }
}

bool logger::finish(steady_clock::duration waited) {
  // End-of-run reports come once each, right after the senders' last step: every live
  // service's ServiceReport, the loop timing of paced services (realtime), every
  // follower's link statistics (with faults). A dead service sends nothing more; the
  // others are waited for as long as a lockstep input would be (a loaded host may take
  // seconds).
  const auto limit = std::chrono::duration_cast<steady_clock::duration>(
      std::chrono::duration<double>(std::max(2.0, ctx_.sc().lockstep_timeout)));
  auto missing = [&](const std::string& topic, auto&& has) {
    std::vector<std::string> out;
    if (const topic_entry* t = ctx_.cat().find_topic(topic))
      for (const std::string& w : t->writers)  // (a service down at the end by the schedule sends nothing)
        if (w != ctx_.name() && !ctx_.peer_lost(w) && ctx_.env().up(w, K_) && !has(w)) out.push_back(w);
    return out;
  };
  const auto no_report = missing(topics::service_report.name(), [&](const std::string& w) { return reports_.accounts.count(w) > 0; });
  const auto no_timing = missing(topics::loop_timing.name(), [&](const std::string& w) { return reports_.timing.count(w) > 0; });
  const auto no_links = missing(topics::link_stats.name(), [&](const std::string& w) { return reports_.link_reporters.count(w) > 0; });
  if ((!no_report.empty() || !no_timing.empty() || !no_links.empty()) && waited < limit) return false;
  if (!no_timing.empty()) ctx_.log().warn("no loop timing from {}", fmt::join(no_timing, ", "));
  if (!no_links.empty()) ctx_.log().warn("no link statistics from {}", fmt::join(no_links, ", "));
  write_outputs();
  return true;
}

void logger::write_outputs() {
  written_ = true;
  if (held_ > 0)
    ctx_.event(armada_EVENT_WARNING, fmt::format("{} steps recorded with samples missing", held_), 0, static_cast<double>(held_));
  ctx_.streams_ended();
  rec_->finish();
  if (mcap_) mcap_->finish();
  const double wall = t0_ ? std::chrono::duration<double>(steady_clock::now() - *t0_).count() : 0.0;
  run_info info = assemble_run_info(
      {ctx_, reports_, mcap_ ? std::optional<recording_info>(mcap_->info()) : std::nullopt, first_step_, next_, held_, wall,
       inputs_.lost_count(), inputs_.resumed_count()});
  if (live_) info.live = live_->stats_json();
  for (const auto& r : robots_) info.laws.push_back(r->params);
  if (restarted_) {
    info.resumed_at_step = first_step_;
    info.previous_files = previous_files_;
  }
  write_summary((dir_ / "summary.json").string(), ctx_.sc(), rec_->statistics(), info);
  ctx_.event(armada_EVENT_STOPPED, fmt::format("logger wrote {} steps in {:.3f} s", next_, wall), 0, wall,
             static_cast<std::uint64_t>(next_));
  // (armada/exit_status.hpp) complete, and exact in lockstep (scheduled crashes included);
  // stopped before its end; complete but a lockstep run that is not exact; or complete
  // (and exact) with a follower diverged.
  if (next_ <= K_) exit_code_ = code(exit_status::incomplete);
  else if (info.exact && !info.exact->exact) exit_code_ = code(exit_status::not_exact);
  else if (rec_->any_diverged()) exit_code_ = code(exit_status::diverged);
  if (info.exact && !info.exact->exact)
    for (const std::string& r : info.exact->reasons) ctx_.log().warn("not exact: {}", r);
}

}  // namespace

std::unique_ptr<component> make_logger_service(run_context& ctx) { return std::make_unique<logger>(ctx); }

}  // namespace armada::svc
