// The service drivers without DDS or processes: lockstep_driver and realtime_driver step
// scripted components (deriving from component) on a fake clock, whose time moves only
// when a test advances it, with the service's DDS side (service_io), the logger's progress
// (progress_feed) and the leader's announced start (start_feed) as plain data. Nothing here
// reads the wall clock: every time below is the fake clock's.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "runtime/driver.hpp"
#include "runtime/protocol.hpp"
#include "runtime/step_input.hpp"

namespace {

using namespace armada;
using namespace armada::svc;
using namespace std::chrono_literals;
using us = std::chrono::microseconds;
using time_point = driver_clock::time_point;

/// Manual time: advance(dt) runs the timers that fall due, in time order (ties in the
/// order they were set), each at its own time; spend(dt) is time a callback takes. A timer
/// that keeps re-arming itself for the same instant (a busy loop on a real clock) fails the
/// test instead of hanging it.
class fake_clock final : public driver_clock {
public:
  time_point now() const override { return now_; }
  std::chrono::system_clock::time_point wall_now() const override { return wall_base + (now_ - start); }
  std::unique_ptr<timer> make_timer() override { return std::make_unique<fake_timer>(*this, next_id_++); }

  void advance(us dt) {
    const time_point until = now_ + dt;
    int same_instant = 0;
    for (;;) {
      auto due = pending_.end();
      for (auto it = pending_.begin(); it != pending_.end(); ++it)
        if (it->second.t <= until && (due == pending_.end() || std::pair(it->second.t, it->second.seq) < std::pair(due->second.t, due->second.seq)))
          due = it;
      if (due == pending_.end()) break;
      same_instant = due->second.t <= now_ ? same_instant + 1 : 0;
      if (same_instant > 10'000) throw std::logic_error("fake_clock: a timer is re-armed for a time already past, over and over");
      now_ = std::max(now_, due->second.t);
      std::function<void()> fn = std::move(due->second.fn);
      pending_.erase(due);
      fn();
    }
    now_ = std::max(now_, until);
  }
  void spend(us dt) { now_ += dt; }
  /// Microseconds since the clock began.
  std::int64_t at_us(time_point t) const { return std::chrono::duration_cast<us>(t - start).count(); }
  std::int64_t now_us() const { return at_us(now_); }

  /// A large steady time (a host's uptime: "never" is long ago) and a whole-second wall time.
  const time_point start = time_point(std::chrono::seconds(100'000));
  const std::chrono::system_clock::time_point wall_base = std::chrono::system_clock::time_point(std::chrono::seconds(1'000'000));

private:
  struct entry {
    time_point t;
    std::uint64_t seq;
    std::function<void()> fn;
  };
  class fake_timer final : public timer {
  public:
    fake_timer(fake_clock& c, std::uint64_t id) : c_(c), id_(id) {}
    ~fake_timer() override { cancel(); }
    void at(time_point t, std::function<void()> fn) override { c_.pending_[id_] = {t, c_.seq_++, std::move(fn)}; }
    void cancel() override { c_.pending_.erase(id_); }

  private:
    fake_clock& c_;
    std::uint64_t id_;
  };
  time_point now_ = start;
  std::uint64_t next_id_ = 0, seq_ = 0;
  std::map<std::uint64_t, entry> pending_;  // by timer: one wait each
};

/// A service's DDS side as plain data: what it published, whom it has lost.
struct fake_io final : service_io {
  struct published {
    armada_ServiceEventKind kind;
    std::string text;
    double value;
    std::uint64_t step;
    std::string peer;
  };
  explicit fake_io(std::string n) : name_(std::move(n)) {}
  const std::string& name() const override { return name_; }
  void event(armada_ServiceEventKind kind, const std::string& text, std::uint32_t, double value, std::uint64_t step,
             const std::string& peer) override {
    events.push_back({kind, text, value, step, peer});
  }
  bool peer_lost(const std::string& peer) const override { return lost.count(peer) > 0; }
  std::optional<outage> outage_of(const std::string& service) const override {
    const auto it = outages.find(service);
    return it == outages.end() ? std::nullopt : std::optional<outage>(it->second);
  }
  int incarnation_at(const std::string& service, std::int64_t k) const override {
    const auto o = outage_of(service);
    return o && o->until && k >= *o->until ? 1 : 0;
  }
  std::vector<std::int64_t> restart_steps(const std::string&) const override { return {}; }
  void set_match_step(std::int64_t k, bool rejoining_only) override {
    match_step_ = k;
    match_rejoining_ = rejoining_only;
  }
  std::int64_t match_step() const override { return match_step_; }
  bool match_rejoining() const override { return match_rejoining_; }
  void streams_ended() override { ended = true; }
  std::uint64_t deadline_missed() const override { return 0; }
  std::vector<std::string> unmade_ports() const override { return unmade; }
  std::vector<std::string> unmade;  // what the catalog lists that it has not made
  void publish_timing(std::uint64_t ticks, double, double, double, std::uint64_t late_inputs) override {
    timing = std::pair(ticks, late_inputs);
  }
  void publish_report(std::uint64_t steps, std::uint64_t inputs_lost, std::uint64_t, std::uint64_t, std::uint64_t missed) override {
    report = {steps, inputs_lost, missed};
  }

  std::vector<published> of(armada_ServiceEventKind kind) const {
    std::vector<published> r;
    std::copy_if(events.begin(), events.end(), std::back_inserter(r), [kind](const published& e) { return e.kind == kind; });
    return r;
  }

  std::string name_;
  std::vector<published> events;
  std::set<std::string> lost;
  std::map<std::string, outage> outages;
  std::int64_t match_step_ = 0;
  bool match_rejoining_ = false;
  bool ended = false;
  std::optional<std::pair<std::uint64_t, std::uint64_t>> timing;  // ticks, late inputs
  std::optional<std::array<std::uint64_t, 3>> report;             // steps, inputs lost, missed
};

/// The logger's progress as the test publishes it.
struct fake_progress final : progress_feed {
  explicit fake_progress(const fake_clock& c) : clock_(c), last_news_(c.now()) {}
  std::int64_t recorded() override {
    for (const std::int64_t k : news) {
      recorded_ = std::max(recorded_, k);
      last_news_ = clock_.now();
    }
    news.clear();
    return recorded_;
  }
  std::int64_t last() const override { return recorded_; }
  clock::duration since_news() const override { return clock_.now() - last_news_; }

  std::vector<std::int64_t> news;  // published, not yet taken

private:
  const fake_clock& clock_;
  std::int64_t recorded_ = -1;
  time_point last_news_;
};

struct fake_start final : start_feed {
  std::optional<double> announced_start() override { return std::exchange(announced, std::nullopt); }
  std::optional<double> announced;
};

/// A scripted service: its inputs are real step_inputs (fed by the test), ready(k) when
/// each has its sample of k (or is skipped, given up, down by the schedule), as the
/// logger's streams are; it records what the driver made it do, and when.
class scripted final : public component {
public:
  scripted(fake_io& fio, fake_clock& clock, std::optional<double> ph, std::int64_t last_k)
      : component(fio), clock_(clock), phase_(ph), last_(last_k) {}

  step_input<int>& add_input(const std::string& what, const std::string& peer) {
    return *ins.emplace_back(std::make_unique<step_input<int>>(inputs_, what, peer));
  }

  std::optional<double> phase() const override { return phase_; }
  std::int64_t last_step() const override { return last_; }
  bool prepare() override {
    prepares.emplace_back(io().match_step(), io().match_rejoining());
    return prepare_ok && !unmatched.count(io().match_step());
  }
  std::optional<std::int64_t> join(const join_point& at) override {
    joins.push_back(at);
    return at.restart ? std::max<std::int64_t>(0, at.step) : 0;  // as the leader and a plant join
  }
  void drain() override {}
  bool ready(std::int64_t k) override {
    if (not_ready.count(k)) return false;
    return std::all_of(ins.begin(), ins.end(), [k](const auto& in) { return in->has(k) || in->skipped(k) || in->lost(k) || !in->expected(k); });
  }
  void step(std::int64_t k) override {
    steps.push_back(k);
    step_us.push_back(clock_.now_us());
    if (takes.count() > 0) clock_.spend(takes);
  }
  bool finish(steady_clock::duration) override { return true; }
  std::string waiting_for(std::int64_t k) const override {
    if (!names_peers) return "the test's sample of step " + std::to_string(k);
    std::string text = "samples of";  // as the logger says it
    for (const std::string& p : inputs_.missing_peers(k)) text += " " + p;
    return text;
  }
  bool names_peers = false;  // waiting_for names the peers step k misses

  std::vector<std::unique_ptr<step_input<int>>> ins;
  bool prepare_ok = true;
  std::set<std::int64_t> unmatched;  // rejoin steps whose rejoining reader has not matched yet
  std::set<std::int64_t> not_ready;  // steps whose inputs never come (realtime: missed ticks)
  us takes{0};                       // how long a step takes
  std::vector<std::pair<std::int64_t, bool>> prepares;  // the match step asked for, rejoining only
  std::vector<join_point> joins;
  std::vector<std::int64_t> steps;
  std::vector<std::int64_t> step_us;  // when each ran [us of the fake clock]

private:
  fake_clock& clock_;
  std::optional<double> phase_;
  std::int64_t last_;
};

/// A host on the fake clock: the drivers' callbacks, the first polls, and the idle timer
/// every protocol::idle_period, as component_host has them.
struct rig {
  explicit rig(bool ls) : lockstep(ls) {
    cfg.step = sim_duration::from_ns(10'000'000);  // 10 ms
    cfg.lockstep_timeout = 1.0;
    cfg.realtime_factor = 1.0;
    cfg.deadline = lockstep ? std::chrono::nanoseconds(protocol::stall_report_after) : std::chrono::nanoseconds(50ms);
  }

  /// A service; `restart`: it comes back after a crash.
  scripted& add(const std::string& name, std::optional<double> phase, std::int64_t last, bool restart = false) {
    fake_io& fio = ios.emplace_back(name);
    fio.outages = outages;
    slot& s = slots.emplace_back();
    s.name = name;
    s.id = *parse_service_id(name);
    auto c = std::make_unique<scripted>(fio, clock, phase, last);
    scripted& sc = *c;
    s.c = std::move(c);
    restart_slot(s, restart);
    return sc;
  }
  /// What component_host::create does, but the component (kept): restart it.
  void restart_slot(slot& s, bool restart) {
    s.restart = restart;
    s.crash = outages.count(s.name) ? std::optional<outage>(outages.at(s.name)) : std::nullopt;
    s.c->inputs().set_policy(the_driver().policy());
    if (lockstep && s.id.info().paced_by_progress) {
      auto p = std::make_unique<fake_progress>(clock);
      progress[s.name] = p.get();
      s.progress = std::move(p);
    }
    if (!lockstep) {
      auto f = std::make_unique<fake_start>();
      starts[s.name] = f.get();
      s.start_events = std::move(f);
    }
    s.next = s.steps_run = s.matched_at = 0;
    s.missed = 0;
    s.since = s.progressed = clock.now();
    s.st = slot::state::preparing;
  }
  /// A crashed service comes back (component_host::restart), with a new component; the
  /// test polls it.
  scripted& restart(slot& s) {
    auto c = std::make_unique<scripted>(io(s.name), clock, s.c->phase(), s.c->last_step());
    scripted& sc = *c;
    s.timer.reset();
    s.c = std::move(c);
    ++s.restarts;
    restart_slot(s, true);
    return sc;
  }

  svc::driver& the_driver() {
    if (!drv) {
      const host_view view{clock, cfg, start_epoch,
                           [](slot& s, const std::function<void()>& fn) {
                             if (s.c && s.st != slot::state::dead && s.st != slot::state::failed) fn();
                           },
                           [this](slot& s) {
                             s.st = slot::state::dead;
                             crashed.push_back({s.name, s.next});
                           }};
      drv = lockstep ? make_lockstep_driver(view) : make_realtime_driver(view);
    }
    return *drv;
  }
  /// The host begins: every service polled once, then idle() every idle period.
  void start() {
    for (slot& s : slots) poll(s);
    idle_timer = clock.make_timer();
    arm_idle();
  }
  void arm_idle() {
    idle_timer->at(clock.now() + protocol::idle_period, [this] {
      for (slot& s : slots)
        if (s.c && s.st != slot::state::dead) the_driver().idle(s);
      arm_idle();
    });
  }
  /// Data arrived for `s` (its listener posts a poll).
  void poll(slot& s) {
    if (s.c && s.st != slot::state::dead) the_driver().poll(s);
  }
  slot& at(const std::string& name) {
    return *std::find_if(slots.begin(), slots.end(), [&](const slot& s) { return s.name == name; });
  }
  fake_io& io(const std::string& name) {
    return *std::find_if(ios.begin(), ios.end(), [&](const fake_io& x) { return x.name() == name; });
  }

  bool lockstep;
  fake_clock clock;
  driver_config cfg;
  std::map<std::string, outage> outages;  // the crash schedule (set before add())
  std::optional<double> start_epoch;
  std::vector<std::pair<std::string, std::int64_t>> crashed;  // who died, before which step
  std::deque<fake_io> ios;                                    // (outlive the components)
  std::map<std::string, fake_progress*> progress;
  std::map<std::string, fake_start*> starts;
  std::deque<slot> slots;
  std::unique_ptr<svc::driver> drv;
  std::unique_ptr<driver_clock::timer> idle_timer;
};

const std::string leader_name = service_name(service_kind::leader);
const std::string logger_name = service_name(service_kind::logger);
const std::string plant1 = service_name(service_kind::plant, 1);
const std::string plant2 = service_name(service_kind::plant, 2);
const std::string follower1 = service_name(service_kind::follower, 1);

std::vector<std::int64_t> range(std::int64_t from, std::int64_t to) {  // [from, to]
  std::vector<std::int64_t> r;
  for (std::int64_t k = from; k <= to; ++k) r.push_back(k);
  return r;
}

// ---- lockstep ---------------------------------------------------------------------------

TEST(LockstepDriver, AFreshStartRunsEachStepOnceItsInputsAreIn) {
  rig r(true);
  scripted& p = r.add(plant1, 0.0, 5);
  step_input<int>& torque = p.add_input("the torque of follower 1", follower1);
  p.prepare_ok = false;
  r.start();
  r.clock.advance(100ms);
  EXPECT_TRUE(p.joins.empty()) << "no join before its writers are matched";
  EXPECT_EQ(r.at(plant1).st, slot::state::preparing);
  p.prepare_ok = true;
  r.clock.advance(20ms);
  ASSERT_EQ(p.joins.size(), 1u);
  EXPECT_FALSE(p.joins[0].restart);
  EXPECT_EQ(p.joins[0].step, 0);
  EXPECT_TRUE(p.steps.empty()) << "step 0 waits for its torque";
  torque.queue().push(0, 0);
  r.poll(r.at(plant1));
  EXPECT_EQ(p.steps, range(0, 0));
  torque.queue().push(1, 1);
  torque.queue().push(2, 2);
  r.poll(r.at(plant1));
  EXPECT_EQ(p.steps, range(0, 2));
  r.clock.advance(500ms);  // (under the timeout: nothing is given up)
  EXPECT_EQ(p.steps, range(0, 2));
  for (int k = 3; k <= 5; ++k) torque.queue().push(static_cast<std::uint64_t>(k), k);
  r.poll(r.at(plant1));
  EXPECT_EQ(p.steps, range(0, 5));
  EXPECT_EQ(r.at(plant1).st, slot::state::done);
  EXPECT_TRUE(r.io(plant1).ended);
  ASSERT_TRUE(r.io(plant1).report);
  EXPECT_EQ((*r.io(plant1).report)[0], 6u) << "steps run";
  EXPECT_EQ((*r.io(plant1).report)[1], 0u) << "inputs lost";
  EXPECT_TRUE(r.io(plant1).of(armada_EVENT_INPUT_LOST).empty());
}

// The catalog's ports (ports.hpp): a service that, once prepared, has not made a reader or
// writer the catalog lists for it fails (its writer would wait forever, or a sample go
// missing), naming the ports; it never joins.
TEST(LockstepDriver, APreparedServiceMissingAListedPortFailsNamingIt) {
  rig r(true);
  scripted& p = r.add(plant1, 0.0, 5);
  r.io(plant1).unmade = {"reads TorqueCommand_1"};
  try {
    r.start();
    r.clock.advance(20ms);
    FAIL() << "a service without its listed ports was prepared";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("plant-1 is listed by the catalog but never made these ports: reads TorqueCommand_1"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(p.joins.empty());
}

TEST(LockstepDriver, TheProgressWindowHoldsAServiceUntilProgressMoves) {
  rig r(true);
  scripted& l = r.add(leader_name, 0.0, 1000);  // it needs no input
  r.start();
  const std::int64_t w = protocol::progress_window;
  EXPECT_EQ(l.steps, range(0, w - 1)) << "no progress yet (-1): steps up to -1 + window";
  r.clock.advance(500ms);  // under the lockstep timeout
  EXPECT_EQ(r.at(leader_name).next, w);
  r.progress[leader_name]->news.push_back(100);
  r.poll(r.at(leader_name));
  EXPECT_EQ(l.steps, range(0, 100 + w)) << "released up to recorded + window";
  r.clock.advance(900ms);  // the news is 0.9 s old: still held
  EXPECT_EQ(r.at(leader_name).next, 100 + w + 1);
  r.progress[leader_name]->news.push_back(300);
  r.clock.advance(20ms);  // (the idle poll takes it)
  EXPECT_EQ(r.at(leader_name).next, 300 + w + 1);
}

TEST(LockstepDriver, WithoutProgressForTheTimeoutItPacesAtFiveTimesRealTime) {
  rig r(true);
  scripted& l = r.add(leader_name, 0.0, 1000);
  r.start();
  const std::int64_t w = protocol::progress_window;
  r.progress[leader_name]->news.push_back(0);
  r.poll(r.at(leader_name));  // the news at t = 0
  ASSERT_EQ(l.steps.size(), static_cast<std::size_t>(w + 1));
  r.clock.advance(999ms);
  EXPECT_EQ(l.steps.size(), static_cast<std::size_t>(w + 1)) << "held while the news is younger than the timeout";
  r.clock.advance(301ms);
  // From the first idle poll at or after the timeout, one step per step / pace_without_logger.
  const auto first = std::find(l.steps.begin(), l.steps.end(), w + 1) - l.steps.begin();
  ASSERT_LT(static_cast<std::size_t>(first), l.step_us.size());
  EXPECT_GE(l.step_us[first], 1'000'000);
  EXPECT_LE(l.step_us[first], 1'000'000 + 20'000);
  const std::int64_t period_us = static_cast<std::int64_t>(10'000 / protocol::pace_without_logger);  // 2 ms
  for (std::size_t i = first + 1; i < l.step_us.size(); ++i) EXPECT_EQ(l.step_us[i] - l.step_us[i - 1], period_us) << "step " << l.steps[i];
  EXPECT_GE(l.steps.size() - first, 140u);  // about 300 ms / 2 ms
  EXPECT_LE(l.steps.size() - first, 151u);
  // The logger is back: held by the window again.
  r.progress[leader_name]->news.push_back(10);
  const std::int64_t at = r.at(leader_name).next;
  r.clock.advance(100ms);
  EXPECT_EQ(r.at(leader_name).next, at) << "beyond 10 + window: held again";
}

TEST(LockstepDriver, TheLoggersLostLivelinessPacesAtOnce) {
  rig r(true);
  scripted& l = r.add(leader_name, 0.0, 1000);
  r.start();
  const std::size_t held = l.steps.size();
  r.clock.advance(200ms);
  EXPECT_EQ(l.steps.size(), held);
  r.io(leader_name).lost.insert(logger_name);  // progress is recent, but its writer is gone
  r.clock.advance(100ms);
  const std::size_t paced = l.steps.size() - held;
  EXPECT_GE(paced, 40u);  // 100 ms at 2 ms a step, from the next idle poll
  EXPECT_LE(paced, 51u);
  for (std::size_t i = held + 1; i < l.step_us.size(); ++i) EXPECT_EQ(l.step_us[i] - l.step_us[i - 1], 2'000);
  r.io(leader_name).lost.clear();
  const std::int64_t at = r.at(leader_name).next;
  r.clock.advance(100ms);
  EXPECT_EQ(r.at(leader_name).next, at) << "its writer back and progress recent: held";
}

TEST(LockstepDriver, BeforeItsFirstStepAStallIsOneEventSaidAgainWhenWhomItWaitsForChanges) {
  rig r(true);
  r.cfg.lockstep_timeout = 60.0;  // nothing is given up here
  scripted& l = r.add(logger_name, std::nullopt, 100);
  l.names_peers = true;
  step_input<int>& joint = l.add_input("the joint state of plant 1", plant1);
  step_input<int>& torque = l.add_input("the torque of follower 1", follower1);
  r.start();
  const auto stalls = [&] { return r.io(logger_name).of(armada_EVENT_DEADLINE_MISSED); };
  r.clock.advance(2030ms);
  ASSERT_EQ(stalls().size(), 1u);
  EXPECT_EQ(stalls()[0].text, "step 0: still waiting for samples of plant-1 follower-1");
  r.clock.advance(9000ms);
  EXPECT_EQ(stalls().size(), 1u) << "the same services missing: no second event (a realtime start said it 24 times)";
  joint.queue().push(0, 0);
  r.poll(r.at(logger_name));
  r.clock.advance(100ms);
  ASSERT_EQ(stalls().size(), 2u) << "whom it waits for changed";
  EXPECT_EQ(stalls()[1].text, "step 0: still waiting for samples of follower-1");
  torque.queue().push(0, 0);
  r.poll(r.at(logger_name));
  EXPECT_EQ(l.steps, range(0, 0));
  EXPECT_EQ(stalls().size(), 2u);
}

TEST(LockstepDriver, AStalledStepIsReportedOncePerDeadline) {
  rig r(true);
  r.cfg.lockstep_timeout = 60.0;  // nothing is given up here
  scripted& p = r.add(plant1, 0.0, 100);
  step_input<int>& torque = p.add_input("the torque of follower 1", follower1);
  torque.queue().push(0, 0);
  r.start();
  ASSERT_EQ(p.steps, range(0, 0));
  const auto stalls = [&] { return r.io(plant1).of(armada_EVENT_DEADLINE_MISSED); };
  r.clock.advance(1990ms);
  EXPECT_TRUE(stalls().empty()) << "under the deadline (2 s)";
  r.clock.advance(40ms);
  ASSERT_EQ(stalls().size(), 1u);
  EXPECT_EQ(stalls()[0].text, "step 1: still waiting for the test's sample of step 1");
  EXPECT_EQ(stalls()[0].step, 1u);
  EXPECT_NEAR(stalls()[0].value, 2.0, 0.021);
  r.clock.advance(1950ms);
  EXPECT_EQ(stalls().size(), 1u) << "once per deadline";
  r.clock.advance(100ms);
  EXPECT_EQ(stalls().size(), 2u);
  EXPECT_NEAR(stalls()[1].value, 4.0, 0.041);
  torque.queue().push(1, 1);
  r.poll(r.at(plant1));
  r.clock.advance(1900ms);
  EXPECT_EQ(stalls().size(), 2u) << "a step ran: the stall is over";
  EXPECT_EQ(p.steps, range(0, 1));
}

TEST(LockstepDriver, ALostInputIsGivenUpAfterTheTimeoutAndTheStepGoesOn) {
  rig r(true);
  scripted& p = r.add(plant1, 0.0, 5);
  step_input<int>& torque = p.add_input("the torque of follower 1", follower1);
  torque.queue().push(0, 0);
  r.start();
  ASSERT_EQ(p.steps, range(0, 0));
  r.clock.advance(990ms);
  EXPECT_EQ(p.steps, range(0, 0)) << "under the lockstep timeout (1 s)";
  r.clock.advance(30ms);
  EXPECT_EQ(p.steps, range(0, 5)) << "given up: steps 1..5 go on without it";
  EXPECT_GE(p.step_us[1], 1'000'000);
  const auto lost = r.io(plant1).of(armada_EVENT_INPUT_LOST);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].text.rfind("plant-1: the torque of follower 1 counts as lost from step 1 (no sample after 1.0", 0), 0u) << lost[0].text;
  EXPECT_EQ(lost[0].peer, follower1);
  ASSERT_TRUE(r.io(plant1).report);
  EXPECT_EQ((*r.io(plant1).report)[1], 1u) << "inputs lost";
}

TEST(LockstepDriver, AnInputWhoseWriterLostLivelinessIsGivenUpAtOnce) {
  rig r(true);
  scripted& p = r.add(plant1, 0.0, 3);
  step_input<int>& torque = p.add_input("the torque of follower 1", follower1);
  torque.queue().push(0, 0);
  r.start();
  r.clock.advance(100ms);
  EXPECT_EQ(p.steps, range(0, 0));
  r.io(plant1).lost.insert(follower1);
  r.poll(r.at(plant1));
  EXPECT_EQ(p.steps, range(0, 3));
  ASSERT_EQ(r.io(plant1).of(armada_EVENT_INPUT_LOST).size(), 1u);
  EXPECT_NE(r.io(plant1).of(armada_EVENT_INPUT_LOST)[0].text.find("its writer lost liveliness after 0.100 s"), std::string::npos);
}

TEST(LockstepDriver, AScheduledCrashKillsBeforeItsStepAndTheRestartJoinsAtItsStep) {
  rig r(true);
  r.outages[leader_name] = outage{5, 8};  // dies before step 5, back at step 8
  scripted& l = r.add(leader_name, 0.0, 20);
  r.start();
  EXPECT_EQ(l.steps, range(0, 4));
  ASSERT_EQ(r.crashed.size(), 1u);
  EXPECT_EQ(r.crashed[0], std::pair(leader_name, std::int64_t{5}));
  EXPECT_EQ(r.at(leader_name).st, slot::state::dead);
  r.clock.advance(100ms);
  scripted& back = r.restart(r.at(leader_name));
  r.progress[leader_name]->news.push_back(3);  // the logger recorded 3: a scheduled restart ignores it
  back.prepare_ok = false;                     // its readers have not matched its new writers yet
  r.poll(r.at(leader_name));
  r.clock.advance(100ms);
  EXPECT_TRUE(back.joins.empty() && back.steps.empty()) << "no join before prepare()";
  ASSERT_FALSE(back.prepares.empty());
  EXPECT_EQ(back.prepares[0], std::pair(std::int64_t{8}, false)) << "its writers must reach the readers of step 8";
  back.prepare_ok = true;
  r.clock.advance(20ms);
  ASSERT_EQ(back.joins.size(), 1u);
  EXPECT_TRUE(back.joins[0].restart && back.joins[0].scheduled);
  EXPECT_EQ(back.joins[0].step, 8);
  ASSERT_FALSE(back.steps.empty());
  EXPECT_EQ(back.steps.front(), 8);
  EXPECT_EQ(back.steps.back(), 20);
  EXPECT_EQ(r.crashed.size(), 1u) << "a restarted service does not die again";
}

TEST(LockstepDriver, BeforeAStepWhereAReaderRejoinsItsWritersArePreparedAgain) {
  rig r(true);
  scripted& p = r.add(plant1, 0.0, 10);
  r.at(plant1).rejoins = {6, 7};  // a reader rejoins at 7 (and reads what is written at 6)
  r.start();
  EXPECT_EQ(p.steps, range(0, 10));
  const std::vector<std::pair<std::int64_t, bool>> want{{0, false}, {6, true}, {7, true}};
  EXPECT_EQ(p.prepares, want) << "its first step (every reader), then only the rejoining readers of 6 and 7";
}

TEST(LockstepDriver, AWriterWaitsAtARejoinStepUntilTheRejoinedReaderIsMatched) {
  rig r(true);
  scripted& p = r.add(plant1, 0.0, 10);
  r.at(plant1).rejoins = {6, 7};
  p.unmatched = {7};  // the reader that rejoins at 7 has not matched yet
  r.start();
  EXPECT_EQ(p.steps, range(0, 6));
  r.clock.advance(200ms);
  EXPECT_EQ(p.steps, range(0, 6)) << "step 7 waits for the rejoining reader";
  EXPECT_EQ(p.prepares.back(), std::pair(std::int64_t{7}, true));
  EXPECT_GT(p.prepares.size(), 5u) << "asked again at each idle poll";
  p.unmatched.clear();
  r.clock.advance(20ms);
  EXPECT_EQ(p.steps, range(0, 10));
}

TEST(LockstepDriver, AnUnscheduledRestartJoinsAtTheLoggersRecordedStep) {
  rig r(true);
  scripted& l = r.add(leader_name, 0.0, 500, true);
  r.start();
  r.clock.advance(1500ms);
  EXPECT_TRUE(l.joins.empty()) << "where the run is is not known yet (no progress, under restart_patience)";
  r.progress[leader_name]->news.push_back(42);
  r.clock.advance(20ms);
  ASSERT_EQ(l.joins.size(), 1u);
  EXPECT_TRUE(l.joins[0].restart);
  EXPECT_FALSE(l.joins[0].scheduled);
  EXPECT_EQ(l.joins[0].step, 42);
  ASSERT_FALSE(l.steps.empty());
  EXPECT_EQ(l.steps.front(), 42);
  EXPECT_EQ(l.steps.back(), 42 + protocol::progress_window) << "and the window counts from there";
}

TEST(LockstepDriver, AnUnscheduledRestartWithoutNewsJoinsAtZeroAfterPatience) {
  rig r(true);
  scripted& l = r.add(leader_name, 0.0, 500, true);
  r.start();
  r.clock.advance(std::chrono::duration_cast<us>(protocol::restart_patience) - 30ms);
  EXPECT_TRUE(l.joins.empty());
  r.clock.advance(40ms);
  ASSERT_EQ(l.joins.size(), 1u);
  EXPECT_EQ(l.joins[0].step, 0);
}

// ---- realtime ---------------------------------------------------------------------------

TEST(RealtimeDriver, EachServiceTicksAtStartPlusStepAndPhaseTimesThePeriod) {
  rig r(false);
  scripted& l = r.add(leader_name, 0.0, 20);
  scripted& f = r.add(follower1, 0.5, 20);
  r.start();
  ASSERT_TRUE(r.start_epoch) << "the leader announces the start";
  EXPECT_DOUBLE_EQ(*r.start_epoch, 1'000'001.0) << "a second ahead of its first poll";
  ASSERT_EQ(l.joins.size(), 1u);
  ASSERT_EQ(f.joins.size(), 1u);
  EXPECT_EQ(l.joins[0].start_epoch, r.start_epoch);
  EXPECT_EQ(f.joins[0].start_epoch, r.start_epoch);
  r.clock.advance(999ms);
  EXPECT_TRUE(l.steps.empty() && f.steps.empty()) << "nothing before the start";
  r.clock.advance(300ms);
  ASSERT_EQ(l.steps, range(0, 20));
  ASSERT_EQ(f.steps, range(0, 20));
  for (std::size_t k = 0; k <= 20; ++k) {
    EXPECT_EQ(l.step_us[k], 1'000'000 + static_cast<std::int64_t>(k) * 10'000) << "leader step " << k;
    EXPECT_EQ(f.step_us[k], 1'000'000 + static_cast<std::int64_t>(k) * 10'000 + 5'000) << "follower step " << k;
  }
  EXPECT_EQ(r.at(leader_name).missed, 0u);
  EXPECT_EQ(r.at(leader_name).st, slot::state::done);
  ASSERT_TRUE(r.io(leader_name).timing);
  EXPECT_EQ(r.io(leader_name).timing->first, 21u) << "ticks";
}

TEST(RealtimeDriver, WithoutTheLeaderHereTheStartComesFromItsAnnouncement) {
  rig r(false);
  scripted& f = r.add(follower1, 0.5, 10);
  r.start();
  r.clock.advance(300ms);
  EXPECT_TRUE(f.joins.empty()) << "the start is not known yet";
  r.starts[follower1]->announced = 1'000'000.5;  // 0.5 s into the fake clock
  r.clock.advance(20ms);
  ASSERT_EQ(f.joins.size(), 1u);
  EXPECT_EQ(f.joins[0].start_epoch, std::optional<double>(1'000'000.5));
  r.clock.advance(500ms);
  ASSERT_EQ(f.steps, range(0, 10));
  EXPECT_EQ(f.step_us[0], 505'000);
  EXPECT_EQ(f.step_us[10], 605'000);
}

TEST(RealtimeDriver, ATickWithoutReadyInputsCountsMissedAndTheNextTickComesOnTime) {
  rig r(false);
  r.start_epoch = 1'000'001.0;
  scripted& f = r.add(follower1, 0.5, 9);
  f.not_ready = {3, 4};
  r.start();
  r.clock.advance(1200ms);
  EXPECT_EQ(f.steps, (std::vector<std::int64_t>{0, 1, 2, 5, 6, 7, 8, 9}));
  EXPECT_EQ(f.step_us[3], 1'000'000 + 55'000) << "step 5 at its own tick";
  EXPECT_EQ(r.at(follower1).missed, 2u);
  EXPECT_EQ(r.at(follower1).steps_run, 8u);
  ASSERT_TRUE(r.io(follower1).timing);
  EXPECT_EQ(r.io(follower1).timing->first, 10u) << "ticks";
  EXPECT_EQ(r.io(follower1).timing->second, 2u) << "late or missing inputs";
  const auto info = r.io(follower1).of(armada_EVENT_INFO);
  ASSERT_EQ(info.size(), 1u);
  EXPECT_NE(info[0].text.find("over 10 ticks; 2 steps on late or missing inputs"), std::string::npos) << info[0].text;
  ASSERT_TRUE(r.io(follower1).report);
  EXPECT_EQ((*r.io(follower1).report)[2], 2u) << "missed steps in the report";
}

TEST(RealtimeDriver, LatenessIsMeasuredFromTheDueTime) {
  rig r(false);
  r.start_epoch = 1'000'001.0;
  scripted& a = r.add(plant1, 0.0, 4);
  scripted& b = r.add(plant2, 0.0, 4);
  a.takes = 300us;  // plant-1 runs first at each tick (by name): plant-2 wakes 300 us late
  r.start();
  r.clock.advance(1100ms);
  ASSERT_EQ(a.steps, range(0, 4));
  ASSERT_EQ(b.steps, range(0, 4));
  for (std::size_t k = 0; k <= 4; ++k) EXPECT_EQ(b.step_us[k] - a.step_us[k], 300);
  const duration_histogram& la = r.at(plant1).lateness;
  const duration_histogram& lb = r.at(plant2).lateness;
  EXPECT_EQ(la.count(), 5u);
  EXPECT_EQ(la.max(), 0.0);
  EXPECT_EQ(lb.count(), 5u);
  EXPECT_NEAR(lb.max(), 300e3, 1.0);
  EXPECT_NEAR(lb.percentile(0.5), 300e3, 300e3 * 0.01);
  const auto info = r.io(plant2).of(armada_EVENT_INFO);
  ASSERT_EQ(info.size(), 1u);
  EXPECT_EQ(info[0].text.rfind("plant-2 wake-up lateness p50 ", 0), 0u) << info[0].text;
  EXPECT_NE(info[0].text.find("max 300 us over 5 ticks"), std::string::npos) << info[0].text;
}

TEST(RealtimeDriver, TheLoggerRunsOnItsDataAndGivesUpForOneStepOnlyAfterPatience) {
  rig r(false);
  r.start_epoch = 1'000'001.0;
  scripted& g = r.add(logger_name, std::nullopt, 5);
  step_input<int>& joints = g.add_input("the joint state of plant 1", plant1);
  r.start();
  ASSERT_EQ(g.joins.size(), 1u);
  joints.queue().push(0, 0);
  joints.queue().push(1, 1);
  r.poll(r.at(logger_name));
  EXPECT_EQ(g.steps, range(0, 1)) << "on its data, not at a tick";
  EXPECT_EQ(g.step_us[1], 0);
  // Step 2 never comes: the patience is max(0.2 s, 100 periods) = 1 s.
  r.clock.advance(980ms);
  EXPECT_EQ(g.steps, range(0, 1));
  r.clock.advance(40ms);
  ASSERT_EQ(g.steps, range(0, 2)) << "given up for step 2";
  EXPECT_GE(g.step_us[2], 1'000'000);
  r.clock.advance(500ms);
  EXPECT_EQ(g.steps, range(0, 2)) << "for that step only: step 3 waits again";
  EXPECT_FALSE(joints.lost(3));
  EXPECT_EQ(g.inputs().lost_count(), 0u);
  EXPECT_TRUE(r.io(logger_name).of(armada_EVENT_INPUT_LOST).empty());
  joints.queue().push(3, 3);
  r.poll(r.at(logger_name));
  EXPECT_EQ(g.steps, range(0, 3));
  const auto stalls = r.io(logger_name).of(armada_EVENT_DEADLINE_MISSED);
  ASSERT_FALSE(stalls.empty()) << "its stalls are reported (deadline 50 ms here)";
  EXPECT_EQ(stalls[0].text, "step 2: still waiting for the test's sample of step 2");
}

}  // namespace
