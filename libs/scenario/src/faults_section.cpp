// The scenario's faults: link rules, silent leader windows, crashes, and the limits of
// what the delays may hold in flight.
#include "armada/faults.hpp"
#include "sections.hpp"

namespace armada::scenario_parse {

/// The largest delay a link_fault can give a sample [s], in floating point (so that no
/// integer nanosecond sum can overflow on the way).
double worst_delay_seconds(const link_fault& lf) {
  double worst = lf.delay.seconds();
  if (lf.jitter == jitter_kind::uniform) worst += lf.jitter_amount.seconds();
  if (lf.jitter == jitter_kind::normal) worst += 4 * lf.jitter_amount.seconds();
  return worst;
}

/// A list of [from, to] windows in seconds (from < to).
std::vector<time_window> parse_windows(const field& f) {
  if (!f.is_seq() || f.size() == 0) f.fail_value("must be a non-empty list of [from, to] windows in seconds (remove the key for none)");
  if (f.size() > static_cast<std::size_t>(limits::max_windows))
    f.fail("has " + std::to_string(f.size()) + " windows, at most " + std::to_string(limits::max_windows) + " are allowed");
  std::vector<time_window> ws;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const field wf = f.at(i);
    const Eigen::VectorXd w = wf.as_vector(2);
    if (!(w[0] >= 0) || !(w[1] > w[0])) wf.fail_value("must be [from, to] with 0 <= from < to");
    ws.push_back({sim_time::from_ns(wf.at(0).to_duration(w[0]).ns()), sim_time::from_ns(wf.at(1).to_duration(w[1]).ns())});
  }
  return ws;
}

/// `duration`: the run's; a delay (with its worst jitter) must be shorter.
link_fault parse_link_fault(const field& f, sim_duration duration) {
  link_fault lf;
  if (auto d = f.optional("delay")) lf.delay = d->as_duration_or_zero();
  if (auto j = f.optional("jitter")) {
    j->allow_keys({"kind", "amount", "reorder"});
    lf.jitter = static_cast<jitter_kind>(1 + (*j)["kind"].as_choice({"uniform", "normal"}));
    lf.jitter_amount = (*j)["amount"].as_duration();
    if (auto r = j->optional("reorder")) lf.reorder = r->as_bool();
  }
  if (auto l = f.optional("loss")) {
    lf.loss = l->as_nonnegative();
    if (lf.loss > 1) l->fail_value("must be a probability in [0, 1]");
  }
  if (auto g = f.optional("gilbert_elliott")) {
    g->allow_keys({"p_good_bad", "p_bad_good", "loss_good", "loss_bad"});
    lf.gilbert_elliott = true;
    auto prob = [&](const char* key, double def) {
      if (!g->has(key)) return def;
      const field v = (*g)[key];
      const double p = v.as_nonnegative();
      if (p > 1) v.fail_value("must be a probability in [0, 1]");
      return p;
    };
    lf.p_good_bad = prob("p_good_bad", 0.0);
    lf.p_bad_good = prob("p_bad_good", 1.0);
    lf.loss_good = prob("loss_good", 0.0);
    lf.loss_bad = prob("loss_bad", 1.0);
  }
  if (auto d = f.optional("down")) lf.down = parse_windows(*d);
  if (!(worst_delay_seconds(lf) < duration.seconds())) {
    const field where = f.has("delay") ? f["delay"] : f["jitter"];
    where.fail_value("the delay plus the worst jitter (" + num(worst_delay_seconds(lf)) + " s) must be shorter than time.duration (" +
                     num(duration.seconds()) + " s): a sample delayed past the end never arrives");
  }
  return lf;
}

std::vector<crash_spec> parse_crashes(const field& f, int n_followers, sim_duration step, sim_duration duration) {
  if (!f.is_seq() || f.size() == 0) f.fail_value("must be a non-empty list of {service, at, restart_after} (remove the key for none)");
  std::vector<crash_spec> out;
  std::vector<field> where;
  const std::int64_t K = duration / step;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const field c = f.at(i);
    c.allow_keys({"service", "at", "restart_after"});
    crash_spec cs;
    cs.service = c["service"].as_string();
    const auto kind = parse_service_kind(std::string_view(cs.service).substr(0, cs.service.find('-')));
    const auto who = parse_service_id(cs.service);
    if (kind && row(*kind).indexed) {
      if (!who || who->index > n_followers)
        c["service"].fail_value("must be " + std::string(row(*kind).name) + "-<i> with i a follower id 1.." + std::to_string(n_followers));
    } else if (!who) {
      c["service"].fail_value("must be " + service_forms_text());
    }
    // Steps, not wall time: the crash happens at the same step in every run.
    cs.at = c["at"].as_duration();
    if (cs.at % step != 0) c["at"].fail_value("must be a whole multiple of time.step (" + num(step.seconds()) + " s): a crash falls between two steps");
    if (cs.at >= duration) c["at"].fail_value("must be before the end of the run");
    cs.kill_step = cs.at / step;
    if (auto r = c.optional("restart_after")) {
      cs.restart_after = r->as_duration();
      if (*cs.restart_after % step != 0)
        r->fail_value("must be a whole multiple of time.step (" + num(step.seconds()) + " s): the restart joins at a step");
      cs.restart_step = cs.kill_step + *cs.restart_after / step;
      if (*cs.restart_step > K)
        r->fail_value("the restart at t = " + num((cs.at + *cs.restart_after).seconds()) + " s comes after the end of the run (" +
                      num(duration.seconds()) + " s): remove restart_after for a crash without restart");
    } else if (who->info().ends_run) {
      c.fail("the logger must restart (give restart_after): nothing else records the run");
    }
    for (const crash_spec& o : out)
      if (o.service == cs.service) c["service"].fail_value("is already in faults.crashes (one crash per service)");
    out.push_back(cs);
    where.push_back(c);
  }
  // A restarted logger has only what it receives: a stream that is down when it rejoins
  // would have nothing to record (the value to hold was sent before it came back).
  const std::string logger = service_name(service_kind::logger);
  if (const crash_spec* lg = crash_of(out, logger))
    for (std::size_t i = 0; i < out.size(); ++i)
      if (const service_kind_row& r = parse_service_id(out[i].service)->info();
          r.stepped && !r.ends_run && lg->restart_step && out[i].down().contains(*lg->restart_step)) {
        const std::size_t at = static_cast<std::size_t>(std::find_if(out.begin(), out.end(), [&](const crash_spec& c) { return c.service == logger; }) - out.begin());
        where[at]["restart_after"].fail_value("the logger rejoins at t = " + num((lg->at + *lg->restart_after).seconds()) + " s while " +
                                              out[i].service + " is down (from " + num(out[i].at.seconds()) + " s" +
                                              (out[i].restart_after ? " to " + num((out[i].at + *out[i].restart_after).seconds()) + " s" : "") +
                                              "): it would have nothing of " + out[i].service + " to record");
      }
  std::stable_sort(out.begin(), out.end(), [](const crash_spec& a, const crash_spec& b) { return a.at < b.at; });
  return out;
}

fault_config parse_faults(const field& f, std::uint64_t seed, int n_followers, const Eigen::MatrixXd& adjacency, sim_duration duration,
                          bool observer) {
  f.allow_keys({"seed", "links", "leader_silent", "crashes"});
  fault_config fc;
  fc.seed = seed;
  if (auto s = f.optional("seed")) {
    const std::int64_t v = s->as_int();
    if (v < 0) s->fail_value("must be >= 0");
    fc.seed = static_cast<std::uint64_t>(v);
  }
  if (auto ls = f.optional("leader_silent")) fc.leader_silent = parse_windows(*ls);
  if (auto links = f.optional("links")) {
    if (!links->is_seq() || links->size() == 0) links->fail_value("must be a non-empty list of link rules (remove the key for none)");
    if (links->size() > static_cast<std::size_t>(limits::max_fault_rules))
      links->fail("has " + std::to_string(links->size()) + " rules, at most " + std::to_string(limits::max_fault_rules) + " are allowed");
    for (std::size_t i = 0; i < links->size(); ++i) {
      const field r = links->at(i);
      r.allow_keys({"links", "from", "to", "stream", "delay", "jitter", "loss", "gilbert_elliott", "down"});
      fault_rule rule;
      if (r.has("links")) {
        if (r.has("from") || r.has("to") || r.has("stream"))
          r["links"].fail("give either links: (a group) or from: + to: (one link, with its stream:)");
        using g = link_selector::group;
        static constexpr g groups[] = {g::all, g::neighbours, g::leader, g::plant, g::joint, g::torque, g::estimates};
        rule.links.which = groups[r["links"].as_choice({"all", "neighbours", "leader", "plant", "joint", "torque", "estimates"})];
        if (rule.links.which == g::estimates && !observer)
          r["links"].fail_value("no leader estimates travel without the leader observer (controller.leader_observer)");
      } else {
        rule.links.which = link_selector::group::one;
        static constexpr link_kind streams[] = {link_kind::neighbour, link_kind::estimate, link_kind::joint, link_kind::torque};
        const link_kind stream = r.has("stream") ? streams[r["stream"].as_choice({"end_effector", "estimate", "joint", "torque"})]
                                                 : link_kind::neighbour;
        rule.links.kind = stream;
        const std::int64_t to = r["to"].as_int();
        if (to < 1 || to > n_followers) r["to"].fail_value("must be a follower id 1.." + std::to_string(n_followers));
        if (stream == link_kind::joint || stream == link_kind::torque) {
          // A robot's own link: plant i's joint state to follower i, or follower i's torque to plant i.
          if (r.has("from") && r["from"].as_int() != to)
            r["from"].fail_value("a " + std::string(to_string(stream)) + " link joins robot " + std::to_string(to) +
                                 "'s plant and controller: give to: only (or from: equal to to:)");
          rule.links.from = rule.links.to = static_cast<int>(to);
        } else {
          const std::int64_t from = r["from"].as_int();
          if (stream == link_kind::estimate && !observer)
            r["stream"].fail_value("no leader estimates travel without the leader observer (controller.leader_observer)");
          if (from < (stream == link_kind::estimate ? 1 : 0) || from > n_followers)
            r["from"].fail_value(stream == link_kind::estimate ? "must be a follower id 1.." + std::to_string(n_followers)
                                                               : "must be 0 (the leader) or a follower id 1.." + std::to_string(n_followers));
          if (from == to) r["to"].fail_value("a link goes from one follower to another");
          if (from > 0 && !(adjacency(to - 1, from - 1) > 0))
            r.fail("follower " + std::to_string(to) + " does not receive follower " + std::to_string(from) +
                   " in the initial graph (a_ij = 0): the rule would only matter after a topology change");
          rule.links.from = static_cast<int>(from);
          rule.links.to = static_cast<int>(to);
        }
      }
      rule.fault = parse_link_fault(r, duration);
      fc.rules.push_back(std::move(rule));
    }
  }
  return fc;
}

}  // namespace armada::scenario_parse

namespace armada {

using scenario_parse::num;
using scenario_parse::worst_delay_seconds;

void check_fault_limits(const simulation_config& cfg) {
  if (!cfg.faults.any()) return;
  const auto n = static_cast<int>(cfg.followers.size());
  // Links a follower may receive over the run: its neighbours in any graph version.
  Eigen::MatrixXd used = (cfg.adjacency.array() > 0.0).cast<double>();
  for (const graph_change& c : cfg.graph_changes)
    if (c.adjacency.rows() == used.rows() && c.adjacency.cols() == used.cols())
      used = used.cwiseMax((c.adjacency.array() > 0.0).cast<double>().matrix());
  auto steps_of = [&](const link_fault& lf, const std::string& link) {
    const double worst = worst_delay_seconds(lf);
    if (!(worst < cfg.duration.seconds()))
      throw input_error("faults: link " + link + ": the delay plus the worst jitter (" + num(worst) +
                        " s) must be shorter than time.duration (" + num(cfg.duration.seconds()) + " s)");
    return lf.max_delay_steps(cfg.step) + 2;  // what the receiver reserves (faults.cpp)
  };
  const bool observer = !cfg.followers.empty() && cfg.followers.front().observer.has_value();
  std::int64_t in_flight = 0;
  for (int i = 1; i <= n; ++i) {
    for (const link_kind k : {link_kind::leader, link_kind::joint, link_kind::torque}) {
      const int from = k == link_kind::leader ? 0 : i;
      in_flight += steps_of(cfg.faults.fault_of(k, from, i), link_name(k, from, i));
    }
    for (int j = 1; j <= n && used.rows() == n; ++j)
      if (used(i - 1, j - 1) > 0.0) {
        in_flight += steps_of(cfg.faults.fault_of(link_kind::neighbour, j, i), link_name(link_kind::neighbour, j, i));
        if (observer) in_flight += steps_of(cfg.faults.fault_of(link_kind::estimate, j, i), link_name(link_kind::estimate, j, i));
      }
  }
  if (in_flight > limits::max_samples_in_flight)
    throw input_error("the delays would hold up to " + std::to_string(in_flight) + " samples in flight over all links (at most " +
                      std::to_string(limits::max_samples_in_flight) + ", about 1 GB): shorten the delays or use a longer time.step");
}

}  // namespace armada
