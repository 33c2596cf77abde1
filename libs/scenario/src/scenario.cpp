#include "armada/scenario.hpp"
#include "armada/substep_check.hpp"

#include <yaml-cpp/depthguard.h>

#include <fstream>

#include "armada/graph.hpp"
#include "armada/rng.hpp"
#include "hosts_parse.hpp"
#include "sections.hpp"

namespace armada {

const char* to_string(time_mode m) { return m == time_mode::lockstep ? "lockstep" : "realtime"; }
const char* to_string(torque_term t) {
  switch (t) {
    case torque_term::paper: return "paper";
    case torque_term::local: return "local";
    case torque_term::none: return "none";
  }
  return "?";
}

namespace scenario_parse {
namespace {

leader_config parse_leader(const field& f) {
  f.allow_keys({"type", "position", "terms"});
  leader_config c;
  c.type = static_cast<leader_config::kind>(f["type"].as_choice({"paper_eq21", "constant", "sinusoids"}));
  switch (c.type) {
    case leader_config::kind::paper_eq21:
      if (f.has("position")) f["position"].fail("not used by type paper_eq21");
      if (f.has("terms")) f["terms"].fail("not used by type paper_eq21");
      break;
    case leader_config::kind::constant:
      c.position = f["position"].as_vector(2);
      if (f.has("terms")) f["terms"].fail("not used by type constant");
      break;
    case leader_config::kind::sinusoids: {
      c.position = f["position"].as_vector(2);
      const field terms = f["terms"];
      if (!terms.is_seq() || terms.size() == 0) terms.fail_value("must be a non-empty list of terms");
      if (terms.size() > static_cast<std::size_t>(limits::max_leader_terms))
        terms.fail("has " + std::to_string(terms.size()) + " terms, at most " + std::to_string(limits::max_leader_terms) + " are allowed");
      for (std::size_t i = 0; i < terms.size(); ++i) {
        const field t = terms.at(i);
        t.allow_keys({"amplitude", "omega", "phase"});
        sinusoid_term s;
        s.amplitude = t["amplitude"].as_vector(2);
        s.omega = t["omega"].as_finite();
        if (auto ph = t.optional("phase")) s.phase = ph->as_vector(2);
        c.terms.push_back(s);
      }
      break;
    }
  }
  with_field(f, [&] { return make_leader(c); });  // what the simulator would refuse
  return c;
}

/// `time`: step, substep, duration, mode, realtime factor, deadline, lockstep timeout.
void parse_time_section(const field& t, scenario& sc) {
  t.allow_keys({"step", "substep", "tolerance", "duration", "mode", "realtime_factor", "deadline_periods", "lockstep_timeout"});
  sc.sim.step = t["step"].as_duration();
  const bool automatic = t.has("substep") && t["substep"].node().IsScalar() && t["substep"].node().Scalar() == "auto";
  sc.sim.substep = t.has("substep") && !automatic ? t["substep"].as_duration() : sc.sim.step;  // auto: chosen once parsed
  if (automatic) sc.substep_auto = auto_substep{};
  if (auto tol = t.optional("tolerance")) {
    if (!automatic) tol->fail_value("applies only with time.substep: auto");
    sc.substep_auto->tolerance = tol->as_in_range(1e-15, 1.0, "metres of end-effector position");
  }
  sc.sim.duration = t["duration"].as_duration();
  with_field(t, [&] { validate_timing(sc.sim.step, sc.sim.substep, sc.sim.duration); });
  if (auto m = t.optional("mode")) sc.mode = static_cast<time_mode>(m->as_choice({"lockstep", "realtime"}));
  if (auto r = t.optional("realtime_factor"))
    sc.realtime_factor = r->as_in_range(limits::min_realtime_factor, limits::max_realtime_factor, "simulated seconds per wall second");
  if (auto d = t.optional("deadline_periods")) {
    sc.deadline_periods = d->as_positive();
    if (sc.deadline_periods < 1) d->fail_value("must be >= 1 (a deadline shorter than one exchange period always misses)");
    const double wall = sc.deadline_periods * sc.sim.step.seconds() / sc.realtime_factor;
    if (!(wall <= limits::max_wall_seconds))
      d->fail_value("gives a deadline of " + num(wall) + " s of wall time (periods x time.step / realtime_factor); at most " +
                    num(limits::max_wall_seconds) + " s");
  }
  if (auto lt = t.optional("lockstep_timeout"))
    sc.lockstep_timeout = lt->as_in_range(1e-3, limits::max_wall_seconds, "wall seconds, at most a day");
}

/// The leader observer's whole-scenario checks (every follower or none, ...), reported where
/// the key is written (the first follower's controller.leader_observer, or
/// follower_defaults'), or, if only some followers have it, at the first follower without it.
void check_observer_placement(const scenario& sc, const field& fl, const std::optional<field>& defaults) {
  if (std::any_of(sc.sim.followers.begin(), sc.sim.followers.end(), [](const follower_setup& s) { return s.observer.has_value(); })) {
    const bool all = std::all_of(sc.sim.followers.begin(), sc.sim.followers.end(), [](const follower_setup& s) { return s.observer.has_value(); });
    std::size_t at = 0;
    while (at < sc.sim.followers.size() && sc.sim.followers[at].observer.has_value() != all) ++at;
    field one = fl.at(at);
    if (defaults) one = field(one.node(), one.path(), &sc.file, defaults->node(), fl.sets());
    auto written = [](const field& f) -> std::optional<field> {
      if (!f.has("controller")) return std::nullopt;
      const field c = f["controller"];
      if (!c.has("leader_observer")) return std::nullopt;
      return c["leader_observer"];
    };
    std::optional<field> where = all ? written(one) : std::optional<field>(one);
    if (!where && defaults) where = written(*defaults);
    with_field(where ? *where : one, [&] { validate_leader_observer(sc.sim); });
  }
}

/// The whole scenario from its document (sc.file and sc.text set). Throws scenario_error.
void parse_document(const YAML::Node& root, scenario& sc, std::optional<std::uint64_t> seed, const plant_registry& engines,
                    const override_list& sets) {
  check_expansion(root, sc.text, sc.file);  // first: every later walk is then bounded
  const field top(root, "", &sc.file, std::nullopt, &sets);
  if (!root.IsMap()) top.fail("the scenario must be a YAML mapping");
  top.allow_keys({"name", "description", "seed", "time", "gravity", "leader", "graph", "follower_defaults", "followers", "output",
                  "faults", "hosts", "dds", "security"});
  sc.name = top["name"].as_string();
  if (auto d = top.optional("description")) sc.description = d->as_string();
  if (auto s = top.optional("seed")) {
    const std::int64_t v = s->as_int();
    if (v < 0) s->fail_value("must be >= 0");
    sc.seed = static_cast<std::uint64_t>(v);
  }
  if (seed) sc.seed = *seed;

  parse_time_section(top["time"], sc);

  if (auto gr = top.optional("gravity")) {
    sc.sim.gravity = gr->as_vector(2);
    if (!(sc.sim.gravity.norm() <= limits::max_gravity))
      gr->fail_value("must have a magnitude of at most " + num(limits::max_gravity) + " m/s^2");
  }
  sc.sim.leader = parse_leader(top["leader"]);

  const Eigen::Index N = parse_graph_section(top["graph"], sc);

  const std::optional<field> defaults = top.optional("follower_defaults");
  if (defaults) defaults->expect_map();
  const field fl = top["followers"];
  if (!fl.is_seq()) fl.fail_value("must be a list of followers");
  if (static_cast<Eigen::Index>(fl.size()) != N)
    fl.fail("the graph has " + std::to_string(N) + " followers but " + std::to_string(fl.size()) + " are listed");
  for (std::size_t i = 0; i < fl.size(); ++i) {
    field one = fl.at(i);
    one.expect_map();
    if (defaults) one = field(one.node(), one.path(), &sc.file, defaults->node(), fl.sets());
    sc.sim.followers.push_back(parse_follower(one, sc.seed, sc.sim.gravity, sc.P(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)),
                                              static_cast<int>(i) + 1, engines));
  }

  // The fault seed derives from the scenario's seed also without a faults section, so that
  // faults added later (armada sweep) draw as they would from the file.
  sc.sim.faults.seed = stream_seed(sc.seed, 0xFA0175);
  if (auto fs = top.optional("faults")) {
    const bool observer = !sc.sim.followers.empty() && sc.sim.followers.front().observer.has_value();
    sc.sim.faults = parse_faults(*fs, stream_seed(sc.seed, 0xFA0175), static_cast<int>(N), sc.sim.adjacency, sc.sim.duration, observer);
    with_field(fs->has("links") ? (*fs)["links"] : *fs, [&] { check_fault_limits(sc.sim); });
    if (auto cr = fs->optional("crashes")) {
      sc.crashes = parse_crashes(*cr, static_cast<int>(N), sc.sim.step, sc.sim.duration);
      sc.sim.crashes = schedule_of(sc.crashes, static_cast<std::size_t>(N));
    }
  }

  check_observer_placement(sc, fl, defaults);

  if (auto o = top.optional("output")) {
    o->allow_keys({"sample_period"});
    if (auto sp = o->optional("sample_period")) {
      sc.output.sample_period = sp->as_duration();
      if (sc.output.sample_period % sc.sim.step != 0) sp->fail_value("must be a whole multiple of time.step");
    }
  }
  sc.deploy = parse_deployment(root, sc.file, static_cast<int>(N));
}

}  // namespace
}  // namespace scenario_parse

using scenario_parse::location;
using scenario_parse::num;
using scenario_parse::parse_document;
using scenario_parse::override_list;
using scenario_parse::check_expansion;

namespace {

/// "followers[2].controller.law" -> {followers, [2], controller, law}: a key, or an index
/// (`key` empty) into the list before it.
struct path_step {
  std::string key;
  std::size_t index = 0;
};

std::vector<path_step> parse_path(const std::string& spec, const std::string& path) {
  auto bad = [&](const std::string& why) -> std::vector<path_step> {
    throw scenario_error("--set " + spec + ": " + why + " (a path is keys joined by '.', with [N] for the N-th entry of a list, from 0: "
                         "e.g. follower_defaults.controller.law or followers[1].controller.law)");
  };
  std::vector<path_step> steps;
  std::size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (steps.empty() || close == std::string::npos || close == i + 1) return bad("'[' without a key before it or an index and ']' after");
      std::size_t v = 0;
      for (std::size_t k = i + 1; k < close; ++k) {
        if (path[k] < '0' || path[k] > '9' || v > 1'000'000) return bad("'" + path.substr(i, close - i + 1) + "' is not a list index");
        v = v * 10 + static_cast<std::size_t>(path[k] - '0');
      }
      steps.push_back({"", v});
      i = close + 1;
      if (i < path.size() && path[i] == '.') {
        ++i;
        if (i == path.size()) return bad("the path ends with '.'");
      }
      continue;
    }
    std::size_t end = i;
    while (end < path.size() && path[end] != '.' && path[end] != '[') ++end;
    if (end == i) return bad("an empty key");
    steps.push_back({path.substr(i, end - i), 0});
    i = end;
    if (i < path.size() && path[i] == '.') {
      ++i;
      if (i == path.size()) return bad("the path ends with '.'");
    }
  }
  if (steps.empty()) return bad("no path");
  return steps;
}

/// Puts `--set PATH=VALUE` into the document: VALUE is YAML (a number, a word, a flow
/// list or mapping); maps on the path are made where missing; a list entry must exist.
void apply_override(YAML::Node& root, const std::string& spec, override_list& applied) {
  const std::size_t eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw scenario_error("--set " + spec + ": expected PATH=VALUE (e.g. --set follower_defaults.controller.law=composite)");
  const std::string path = spec.substr(0, eq);
  const std::vector<path_step> steps = parse_path(spec, path);
  YAML::Node value;
  try {
    value = YAML::Load(spec.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw scenario_error("--set " + spec + ": the value is not YAML (" + e.msg + ")");
  }
  if (!root.IsMap() && !root.IsNull()) throw scenario_error("--set " + spec + ": the scenario is not a YAML mapping");
  YAML::Node at = root;
  std::string reached;
  std::optional<YAML::Node> made;  // the outermost map this override made (messages about it name the override)
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const path_step& st = steps[k];
    const bool last = k + 1 == steps.size();
    if (st.key.empty()) {
      if (!at.IsSequence())
        throw scenario_error("--set " + spec + ": " + reached + " is not a list");
      if (st.index >= at.size())
        throw scenario_error("--set " + spec + ": " + reached + " has " + std::to_string(at.size()) + " entries (indices from 0)");
      reached.append("[").append(std::to_string(st.index)).append("]");
      if (last) at[st.index] = value;
      else at.reset(at[st.index]);
    } else {
      if (!at.IsMap() && !at.IsNull())
        throw scenario_error("--set " + spec + ": " + (reached.empty() ? std::string("the document") : reached) + " is not a mapping");
      reached.append(reached.empty() ? "" : ".").append(st.key);
      if (last) {
        at[st.key] = value;
      } else {
        if (!at[st.key].IsDefined() || at[st.key].IsNull()) {
          at[st.key] = YAML::Node(YAML::NodeType::Map);
          if (!made) made = at[st.key];
        }
        at.reset(at[st.key]);
      }
    }
  }
  applied.push_back({made ? *made : value, spec});
}

}  // namespace

scenario parse_scenario(const std::string& text, const std::string& file, std::optional<std::uint64_t> seed,
                        const plant_registry& engines, const std::vector<std::string>& overrides) {
  scenario sc;
  sc.file = file;
  sc.text = text;
  sc.overrides = overrides;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw scenario_error(location(file, e.mark) + ": YAML syntax error: nested deeper than " + std::to_string(e.depth()) + " levels");
  } catch (const YAML::Exception& e) {
    throw scenario_error(location(file, e.mark) + ": YAML syntax error: " + e.msg);
  }
  override_list applied;
  if (!overrides.empty()) {
    check_expansion(root, text, file);  // (before the overrides walk it)
    for (const std::string& o : overrides) apply_override(root, o, applied);
    // What the run was: the file with the overrides in (recorded, and what sweep --dds and
    // a reproduction read), parsed as from the file (its folder resolves relative paths).
    std::string header = "# " + file;
    for (const std::string& o : overrides) header += " --set " + o;
    sc.text = header + "\n" + YAML::Dump(root) + "\n";
  }
  try {
    parse_document(root, sc, seed, engines, applied);
    sc.sim.make_plant = engines.factory();  // every engine the scenario may name
    sc.sim.make_law = engines.laws();       // and its law plugins
    if (sc.substep_auto) choose_auto_substep(sc);
    return sc;
  } catch (const YAML::Exception& e) {
    // A yaml-cpp lookup no field guarded: never let it out without a location.
    throw scenario_error(location(file, e.mark) + ": cannot be read (" + e.msg + ")");
  }
}

void choose_auto_substep(scenario& sc) {
  auto_substep& a = *sc.substep_auto;
  a.horizon = std::min(sc.sim.duration, auto_substep_trial);
  try {
    const substep_choice c = choose_substep(sc.sim, a.tolerance, a.horizon, sim_duration::from_ns(std::max<std::int64_t>(4, sc.sim.step.ns() / 100)));
    sc.sim.substep = c.substep;
    a.estimate = c.tried.back().max_dx();
  } catch (const input_error& e) {
    throw scenario_error(sc.file + ": " + e.what());
  }
}

void override_duration(scenario& sc, double seconds) {
  if (!std::isfinite(seconds) || !(seconds > 0) || seconds > limits::max_sim_seconds)
    throw input_error("--duration: must be a number of seconds in (0, " + num(limits::max_sim_seconds) + "] (got " + num(seconds) + ")");
  const double ns = seconds * 1e9;
  if (ns < 0.5 || std::fabs(ns - std::round(ns)) > 1e-3 + 1e-9 * ns)
    throw input_error("--duration: must be a whole number of nanoseconds (got " + num(seconds) + ")");
  sc.sim.duration = sim_duration::from_ns(std::llround(ns));
  try {
    validate_timing(sc.sim.step, sc.sim.substep, sc.sim.duration);
  } catch (const input_error& e) {
    throw input_error(std::string("--duration ") + num(seconds) + ": " + e.what());
  }
  for (const graph_change& c : sc.sim.graph_changes)
    if (c.at >= sc.sim.duration)
      throw input_error("--duration " + num(seconds) + ": graph.changes has a change at " + num(c.at.seconds()) +
                        " s, not before the end of the run");
  const std::int64_t K = sc.sim.duration / sc.sim.step;
  for (const crash_spec& c : sc.crashes)
    if (c.kill_step >= K || (c.restart_step && *c.restart_step > K))
      throw input_error("--duration " + num(seconds) + ": faults.crashes has " + c.service + (c.kill_step >= K ? " killed at " : " restarted at ") +
                        num(sim_time::at_step(c.kill_step >= K ? c.kill_step : *c.restart_step, sc.sim.step).seconds()) +
                        " s, not before the end of the run");
  try {
    check_fault_limits(sc.sim);
  } catch (const input_error& e) {
    throw input_error(std::string("--duration ") + num(seconds) + ": " + e.what());
  }
}

scenario load_scenario(const std::string& path, std::optional<std::uint64_t> seed, const plant_registry& engines,
                       const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw scenario_error(path + ": cannot open scenario file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path, seed, engines, overrides);
}

const crash_spec* crash_of(const std::vector<crash_spec>& crashes, const std::string& service) {
  for (const crash_spec& c : crashes)
    if (c.service == service) return &c;
  return nullptr;
}

crash_schedule schedule_of(const std::vector<crash_spec>& crashes, std::size_t N) {
  crash_schedule s;
  s.plants.resize(N);
  s.followers.resize(N);
  for (const crash_spec& c : crashes) {
    const auto who = parse_service_id(c.service);
    if (!who) throw input_error("faults.crashes: '" + c.service + "' is not a service");
    if (who->kind == service_kind::leader) s.leader = c.down();
    if (!who->info().moves_arm) continue;  // the logger and the topology move no arm
    const auto i = static_cast<std::size_t>(who->index - 1);
    (who->kind == service_kind::plant ? s.plants : s.followers).at(i) = c.down();
  }
  return s;
}

}  // namespace armada
