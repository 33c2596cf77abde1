#include "armada/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "armada/error.hpp"
#include "armada/graph.hpp"
#include "armada/plants.hpp"
#include "armada/rng.hpp"
#include "hosts_parse.hpp"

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

namespace {

/// A YAML node with the path that reached it, for error messages.
class field {
public:
  field(YAML::Node node, std::string path, const std::string* file) : n_(std::move(node)), path_(std::move(path)), file_(file) {}

  [[noreturn]] void fail(const std::string& problem) const {
    std::ostringstream os;
    os << *file_;
    const YAML::Mark m = n_.Mark();
    if (m.line >= 0) os << ':' << m.line + 1 << ':' << m.column + 1;
    os << ": " << (path_.empty() ? "(top level)" : path_) << ": " << problem;
    throw scenario_error(os.str());
  }
  [[noreturn]] void fail_value(const std::string& problem) const { fail(problem + " (got '" + text() + "')"); }

  std::string text() const {
    if (n_.IsScalar()) return n_.Scalar();
    YAML::Emitter e;
    e << YAML::Flow << n_;
    std::string s = e.c_str();
    return s.size() > 60 ? s.substr(0, 57) + "..." : s;
  }
  const std::string& path() const { return path_; }
  const std::string& file() const { return *file_; }
  const YAML::Node& node() const { return n_; }
  bool is_map() const { return n_.IsMap(); }
  bool is_seq() const { return n_.IsSequence(); }
  bool is_scalar() const { return n_.IsScalar(); }
  bool is_null() const { return n_.IsNull(); }

  void expect_map() const {
    if (!n_.IsMap()) fail_value("must be a mapping");
  }
  /// Rejects keys not in `allowed` and duplicate keys.
  void allow_keys(std::initializer_list<const char*> allowed) const {
    expect_map();
    std::set<std::string> seen;
    for (const auto& kv : n_) {
      const std::string key = kv.first.Scalar();
      field k(kv.first, join(key), file_);
      if (!seen.insert(key).second) k.fail("duplicate key");
      bool ok = false;
      for (const char* a : allowed) ok = ok || key == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        k.fail("unknown key (allowed here: " + list + ")");
      }
    }
  }
  bool has(const char* key) const { return n_.IsMap() && n_[key].IsDefined(); }
  field operator[](const char* key) const {
    if (!has(key)) fail(std::string("missing required key '") + key + "'");
    return field(n_[key], join(key), file_);
  }
  std::optional<field> optional(const char* key) const {
    if (!has(key) || n_[key].IsNull()) return std::nullopt;
    return field(n_[key], join(key), file_);
  }
  std::size_t size() const { return n_.size(); }
  field at(std::size_t i) const { return field(n_[i], path_ + "[" + std::to_string(i) + "]", file_); }

  double as_double() const {
    if (!n_.IsScalar()) fail_value("must be a number");
    const std::string s = n_.Scalar();
    if (auto v = parse_number(s)) return *v;
    fail_value("must be a number");
  }
  double as_finite() const {
    const double v = as_double();
    if (!std::isfinite(v)) fail_value("must be finite");
    return v;
  }
  double as_positive() const {
    const double v = as_finite();
    if (!(v > 0.0)) fail_value("must be > 0");
    return v;
  }
  double as_nonnegative() const {
    const double v = as_finite();
    if (v < 0.0) fail_value("must be >= 0");
    return v;
  }
  std::int64_t as_int() const {
    if (!n_.IsScalar()) fail_value("must be an integer");
    const std::string& s = n_.Scalar();
    std::int64_t v = 0;
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size()) fail_value("must be an integer");
    return v;
  }
  bool as_bool() const {
    if (n_.IsScalar()) {
      const std::string& s = n_.Scalar();
      if (s == "true") return true;
      if (s == "false") return false;
    }
    fail_value("must be true or false");
  }
  std::string as_string() const {
    if (!n_.IsScalar()) fail_value("must be a string");
    return n_.Scalar();
  }
  /// One of `choices`; returns its index.
  std::size_t as_choice(std::initializer_list<const char*> choices) const {
    const std::string s = as_string();
    std::size_t i = 0;
    std::string list;
    for (const char* c : choices) {
      if (s == c) return i;
      list += std::string(list.empty() ? "" : ", ") + c;
      ++i;
    }
    fail_value("must be one of: " + list);
  }
  sim_duration as_duration() const { return sim_duration::from_seconds(as_positive()); }
  /// A list of finite numbers; `expected` < 0 means any length >= 1.
  Eigen::VectorXd as_vector(Eigen::Index expected = -1) const {
    if (!n_.IsSequence()) fail_value("must be a list of numbers");
    if (expected >= 0 && static_cast<Eigen::Index>(n_.size()) != expected)
      fail_value("must have " + std::to_string(expected) + " entries, has " + std::to_string(n_.size()));
    if (n_.size() == 0) fail_value("must not be empty");
    Eigen::VectorXd v(static_cast<Eigen::Index>(n_.size()));
    for (std::size_t i = 0; i < n_.size(); ++i) v[static_cast<Eigen::Index>(i)] = at(i).as_finite();
    return v;
  }
  /// A list of rows, all of the same length.
  Eigen::MatrixXd as_matrix() const {
    if (!n_.IsSequence() || n_.size() == 0) fail_value("must be a non-empty list of rows");
    const std::size_t rows = n_.size();
    std::size_t cols = 0;
    Eigen::MatrixXd m;
    for (std::size_t i = 0; i < rows; ++i) {
      const field r = at(i);
      if (!r.is_seq()) r.fail_value("must be a list of numbers (a matrix row)");
      if (i == 0) {
        cols = r.size();
        m.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
      } else if (r.size() != cols) {
        r.fail_value("has " + std::to_string(r.size()) + " entries but row 0 has " + std::to_string(cols));
      }
      m.row(static_cast<Eigen::Index>(i)) = r.as_vector(static_cast<Eigen::Index>(cols)).transpose();
    }
    return m;
  }

  /// Numbers, plus "pi" forms: [-][k*]pi[/d], e.g. "-pi", "pi/2", "0.5*pi".
  static std::optional<double> parse_number(const std::string& s) {
    double v = 0;
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec == std::errc() && p == s.data() + s.size()) return v;
    if (s == ".inf" || s == "+.inf") return std::numeric_limits<double>::infinity();
    if (s == "-.inf") return -std::numeric_limits<double>::infinity();
    if (s == ".nan" || s == ".NaN") return std::numeric_limits<double>::quiet_NaN();
    const auto pi_at = s.find("pi");
    if (pi_at == std::string::npos) return std::nullopt;
    std::string head = s.substr(0, pi_at), tail = s.substr(pi_at + 2);
    double sign = 1, factor = 1, divisor = 1;
    if (!head.empty() && head[0] == '-') { sign = -1; head.erase(0, 1); }
    if (!head.empty()) {
      if (head.back() != '*') return std::nullopt;
      head.pop_back();
      const auto [q, e2] = std::from_chars(head.data(), head.data() + head.size(), factor);
      if (e2 != std::errc() || q != head.data() + head.size()) return std::nullopt;
    }
    if (!tail.empty()) {
      if (tail[0] != '/') return std::nullopt;
      const auto [q, e3] = std::from_chars(tail.data() + 1, tail.data() + tail.size(), divisor);
      if (e3 != std::errc() || q != tail.data() + tail.size() || divisor == 0) return std::nullopt;
    }
    return sign * factor * std::numbers::pi / divisor;
  }

private:
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  YAML::Node n_;
  std::string path_;
  const std::string* file_;
};

/// Recursively merges `defaults` under `node`: keys of `node` win; maps are merged.
YAML::Node merge(const YAML::Node& defaults, const YAML::Node& node) {
  if (!defaults.IsMap() || !node.IsMap()) return node;
  YAML::Node out = YAML::Clone(node);
  for (const auto& kv : defaults) {
    const std::string key = kv.first.Scalar();
    if (!node[key].IsDefined()) out[key] = kv.second;
    else if (node[key].IsMap() && kv.second.IsMap()) out[key] = merge(kv.second, node[key]);
  }
  return out;
}

/// Rethrows an input_error from core code with the field it concerns.
template <class F>
auto with_field(const field& f, F&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const input_error& e) {
    f.fail(e.what());
  } catch (const std::invalid_argument& e) {
    f.fail(e.what());
  }
}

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
  return c;
}

/// Reads a value that is given explicitly or drawn: a list, {uniform: [lo, hi]}.
Eigen::VectorXd parse_initial_vector(const field& f, Eigen::Index n, std::uint64_t seed) {
  if (f.is_seq()) return f.as_vector(n);
  if (f.is_map()) {
    f.allow_keys({"uniform"});
    const Eigen::VectorXd r = f["uniform"].as_vector(2);
    if (!(r[0] < r[1])) f["uniform"].fail_value("must be [low, high] with low < high");
    rng g(seed);
    Eigen::VectorXd v(n);
    for (Eigen::Index k = 0; k < n; ++k) v[k] = g.uniform(r[0], r[1]);
    return v;
  }
  f.fail_value("must be a list of numbers or {uniform: [low, high]}");
}

subtask_config parse_subtask(const field& f, Eigen::Index n) {
  f.allow_keys({"type", "K", "offset", "gain", "center"});
  subtask_config s;
  s.type = static_cast<subtask_config::kind>(f["type"].as_choice({"none", "paper_eq22", "linear", "joint_centering"}));
  auto forbid = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys)
      if (f.has(k)) f[k].fail(std::string("not used by subtask type ") + f["type"].as_string());
  };
  switch (s.type) {
    case subtask_config::kind::none:
    case subtask_config::kind::paper_eq22: forbid({"K", "offset", "gain", "center"}); break;
    case subtask_config::kind::linear:
      forbid({"gain", "center"});
      s.K = f["K"].as_matrix();
      if (auto o = f.optional("offset")) s.offset = o->as_vector(n);
      break;
    case subtask_config::kind::joint_centering:
      forbid({"K", "offset"});
      s.gain = f["gain"].as_nonnegative();
      if (auto c = f.optional("center")) s.center = c->as_vector(n);
      break;
  }
  return s;
}

controller_config parse_controller(const field& f, Eigen::Index n, int np, double kp) {
  f.allow_keys({"variant", "gamma", "adapt", "ks", "damping", "singular_threshold", "torque_limit", "subtask", "leader_observer"});
  controller_config c;
  c.kp = kp;
  c.term = static_cast<torque_term>(f["variant"].as_choice({"paper", "local", "none"}));
  if (auto g = f.optional("gamma")) {
    if (g->is_seq()) {
      const Eigen::VectorXd v = g->as_vector(np);
      if ((v.array() <= 0.0).any()) g->fail_value("entries must be > 0");
      c.adaptation_gain = v.cwiseInverse();
    } else {
      c.adaptation_gain = Eigen::VectorXd::Constant(np, 1.0 / g->as_positive());
    }
  }
  if (auto a = f.optional("adapt")) c.adapt = a->as_bool();
  if (auto v = f.optional("ks")) c.ks = v->as_nonnegative();
  if (auto v = f.optional("damping")) c.damping = v->as_nonnegative();
  if (auto v = f.optional("singular_threshold")) c.singular_threshold = v->as_nonnegative();
  if (auto v = f.optional("torque_limit")) c.torque_limit = v->as_positive();
  if (auto s = f.optional("subtask")) {
    c.subtask = parse_subtask(*s, n);
    with_field(*s, [&] { return make_subtask(c.subtask, static_cast<int>(n)); });
  }
  return c;
}

/// controller.leader_observer: {gain: MU, initial: zeros | own_position | [v_1 .. v_q]}. The checks that
/// need the whole scenario (every follower or none, the leader's exosystem, no faults, the
/// gain condition) are in validate_leader_observer, run once every follower is read.
observer_gains parse_leader_observer(const field& f) {
  f.allow_keys({"gain", "initial"});
  observer_gains g;
  g.mu = f["gain"].as_positive();
  if (auto in = f.optional("initial")) {
    if (in->is_scalar() && in->node().Scalar() == "zeros") return g;
    if (in->is_scalar() && in->node().Scalar() == "own_position") {
      g.start_at_own_position = true;
      return g;
    }
    if (in->is_scalar()) in->fail_value("must be zeros, own_position or a list of numbers");
    const Eigen::VectorXd v = in->as_vector();
    if (v.size() > max_exo_states) in->fail_value("has more entries than an exosystem state (" + std::to_string(max_exo_states) + ")");
    g.initial = v;
  }
  return g;
}

/// plant: {engine: builtin | mujoco, model: FILE.xml, integrator: RK4 | Euler | implicit}.
/// A relative model path is resolved against the scenario file's folder. The model itself
/// is checked against the follower's arm by check_plant (libs/plants) once it is read.
plant_spec parse_plant(const field& f) {
  f.allow_keys({"engine", "model", "integrator"});
  plant_spec p;
  if (auto e = f.optional("engine")) p.engine = static_cast<plant_engine_kind>(e->as_choice({"builtin", "mujoco"}));
  if (auto i = f.optional("integrator")) {
    p.integrator = static_cast<plant_integrator>(i->as_choice({"RK4", "Euler", "implicit"}));
    if (p.engine == plant_engine_kind::builtin && p.integrator != plant_integrator::rk4)
      i->fail_value("the builtin engine integrates with RK4 only (Euler and implicit need engine: mujoco)");
  }
  if (auto m = f.optional("model")) {
    if (p.engine != plant_engine_kind::mujoco) m->fail("a model file needs engine: mujoco");
    const std::filesystem::path given(m->as_string());
    if (given.empty()) m->fail_value("must be an MJCF file name");
    p.model = (given.is_absolute() ? given : (std::filesystem::path(f.file()).parent_path() / given).lexically_normal()).string();
  }
  return p;
}

follower_setup parse_follower(const field& f, std::uint64_t seed, const Eigen::Vector2d& gravity, double kp, int expected_id) {
  f.allow_keys({"id", "links", "friction", "controller", "initial", "missing_data", "plant"});
  follower_setup s;
  const field idf = f["id"];
  const std::int64_t id = idf.as_int();
  if (id != expected_id)
    idf.fail_value("followers must be listed in order with ids 1..N; expected " + std::to_string(expected_id));
  s.id = static_cast<int>(id);
  const field links = f["links"];
  if (!links.is_seq() || links.size() < 2) links.fail_value("must be a list of at least 2 links");
  for (std::size_t a = 0; a < links.size(); ++a) {
    const field L = links.at(a);
    L.allow_keys({"mass", "length", "com", "inertia"});
    link_params p;
    p.mass = L["mass"].as_positive();
    p.length = L["length"].as_positive();
    p.com = L.has("com") ? L["com"].as_finite() : 0.5 * p.length;
    const field in = L["inertia"];
    if (in.is_scalar() && in.node().Scalar() == "uniform_rod") p.inertia = p.mass * p.length * p.length / 12.0;
    else p.inertia = in.as_nonnegative();
    s.arm.links.push_back(p);
  }
  const auto n = static_cast<Eigen::Index>(s.arm.links.size());
  const Eigen::VectorXd fr = f["friction"].as_vector(n);
  if ((fr.array() < 0.0).any()) f["friction"].fail_value("entries must be >= 0");
  s.arm.friction.assign(fr.data(), fr.data() + fr.size());

  const planar_arm model(link_lengths(s.arm), gravity);
  const Eigen::VectorXd theta = with_field(links, [&] { return model.theta(s.arm); });
  if (auto pl = f.optional("plant")) {
    s.plant = parse_plant(*pl);
    with_field(pl->has("model") ? (*pl)["model"] : *pl, [&] { check_plant(s, model); });
  }
  s.controller = parse_controller(f["controller"], n, model.num_params(), kp);
  if (auto o = f["controller"].optional("leader_observer")) s.observer = parse_leader_observer(*o);

  const field init = f["initial"];
  init.allow_keys({"q", "qd", "theta_hat"});
  const auto uid = static_cast<std::uint64_t>(id);
  s.q0 = parse_initial_vector(init["q"], n, stream_seed(seed, uid, 1));
  s.qd0 = parse_initial_vector(init["qd"], n, stream_seed(seed, uid, 2));
  const field th = init["theta_hat"];
  if (th.is_scalar() && th.node().Scalar() == "true_parameters") s.theta_hat0 = theta;
  else s.theta_hat0 = parse_initial_vector(th, model.num_params(), stream_seed(seed, uid, 3));
  if (auto m = f.optional("missing_data")) {
    m->allow_keys({"policy", "max_age"});
    s.missing.policy = static_cast<missing_policy>((*m)["policy"].as_choice({"hold", "age_limit", "drop"}));
    if (s.missing.policy == missing_policy::age_limit) s.missing.max_age = (*m)["max_age"].as_duration();
    else if (m->has("max_age")) (*m)["max_age"].fail("only with policy: age_limit");
  }
  return s;
}

/// A list of [from, to] windows in seconds (from < to).
std::vector<time_window> parse_windows(const field& f) {
  if (!f.is_seq()) f.fail_value("must be a list of [from, to] windows in seconds");
  std::vector<time_window> ws;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Eigen::VectorXd w = f.at(i).as_vector(2);
    if (!(w[0] >= 0) || !(w[1] > w[0])) f.at(i).fail_value("must be [from, to] with 0 <= from < to");
    ws.push_back({sim_time::from_ns(sim_duration::from_seconds(w[0]).ns()), sim_time::from_ns(sim_duration::from_seconds(w[1]).ns())});
  }
  return ws;
}

link_fault parse_link_fault(const field& f) {
  link_fault lf;
  if (auto d = f.optional("delay")) lf.delay = sim_duration::from_seconds(d->as_nonnegative());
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
  return lf;
}

std::vector<crash_spec> parse_crashes(const field& f, int n_followers, sim_duration duration) {
  if (!f.is_seq()) f.fail_value("must be a list of {service, at, restart_after}");
  std::vector<crash_spec> out;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const field c = f.at(i);
    c.allow_keys({"service", "at", "restart_after"});
    crash_spec cs;
    cs.service = c["service"].as_string();
    const auto dash = cs.service.find('-');
    const std::string kind = cs.service.substr(0, dash);
    if (kind == "plant" || kind == "follower") {
      int id = 0;
      const std::string num = dash == std::string::npos ? "" : cs.service.substr(dash + 1);
      const auto [p, ec] = std::from_chars(num.data(), num.data() + num.size(), id);
      if (num.empty() || ec != std::errc() || p != num.data() + num.size() || id < 1 || id > n_followers)
        c["service"].fail_value("must be " + kind + "-<i> with i a follower id 1.." + std::to_string(n_followers));
    } else if (cs.service != "leader" && cs.service != "topology" && cs.service != "logger") {
      c["service"].fail_value("must be leader, topology, logger, plant-<i> or follower-<i>");
    }
    cs.at = c["at"].as_duration();
    if (cs.at >= duration) c["at"].fail_value("must be before the end of the run");
    if (auto r = c.optional("restart_after")) cs.restart_after = r->as_positive();
    else if (cs.service == "logger")
      c.fail("the logger must restart (give restart_after): nothing else records the run");
    for (const crash_spec& o : out)
      if (o.service == cs.service) c["service"].fail_value("is already in faults.crashes (one crash per service)");
    out.push_back(cs);
  }
  std::stable_sort(out.begin(), out.end(), [](const crash_spec& a, const crash_spec& b) { return a.at < b.at; });
  return out;
}

fault_config parse_faults(const field& f, std::uint64_t seed, int n_followers, const Eigen::MatrixXd& adjacency) {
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
    if (!links->is_seq()) links->fail_value("must be a list of link rules");
    for (std::size_t i = 0; i < links->size(); ++i) {
      const field r = links->at(i);
      r.allow_keys({"links", "from", "to", "delay", "jitter", "loss", "gilbert_elliott", "down"});
      fault_rule rule;
      if (r.has("links")) {
        if (r.has("from") || r.has("to")) r["links"].fail("give either links: (a group) or from: + to: (one link)");
        rule.links.which = static_cast<link_selector::group>(r["links"].as_choice({"all", "neighbours", "leader"}));
      } else {
        rule.links.which = link_selector::group::one;
        const std::int64_t from = r["from"].as_int(), to = r["to"].as_int();
        if (from < 0 || from > n_followers) r["from"].fail_value("must be 0 (the leader) or a follower id 1.." + std::to_string(n_followers));
        if (to < 1 || to > n_followers) r["to"].fail_value("must be a follower id 1.." + std::to_string(n_followers));
        if (from == to) r["to"].fail_value("a link goes from one follower to another");
        if (from > 0 && !(adjacency(to - 1, from - 1) > 0))
          r.fail("follower " + std::to_string(to) + " does not receive follower " + std::to_string(from) +
                 " in the initial graph (a_ij = 0): the rule would only matter after a topology change");
        rule.links.from = static_cast<int>(from);
        rule.links.to = static_cast<int>(to);
      }
      rule.fault = parse_link_fault(r);
      fc.rules.push_back(std::move(rule));
    }
  }
  return fc;
}

}  // namespace

scenario parse_scenario(const std::string& text, const std::string& file, std::optional<std::uint64_t> seed) {
  scenario sc;
  sc.file = file;
  sc.text = text;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << file << ':' << e.mark.line + 1 << ':' << e.mark.column + 1 << ": YAML syntax error: " << e.msg;
    throw scenario_error(os.str());
  }
  const field top(root, "", &sc.file);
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

  const field t = top["time"];
  t.allow_keys({"step", "substep", "duration", "mode", "realtime_factor", "deadline_periods", "lockstep_timeout"});
  sc.sim.step = t["step"].as_duration();
  sc.sim.substep = t.has("substep") ? t["substep"].as_duration() : sc.sim.step;
  sc.sim.duration = t["duration"].as_duration();
  with_field(t, [&] { validate_timing(sc.sim.step, sc.sim.substep, sc.sim.duration); });
  if (auto m = t.optional("mode")) sc.mode = static_cast<time_mode>(m->as_choice({"lockstep", "realtime"}));
  if (auto r = t.optional("realtime_factor")) sc.realtime_factor = r->as_positive();
  if (auto d = t.optional("deadline_periods")) {
    sc.deadline_periods = d->as_positive();
    if (sc.deadline_periods < 1) d->fail_value("must be >= 1 (a deadline shorter than one exchange period always misses)");
  }
  if (auto lt = t.optional("lockstep_timeout")) sc.lockstep_timeout = lt->as_positive();

  if (auto g = top.optional("gravity")) sc.sim.gravity = g->as_vector(2);
  sc.sim.leader = parse_leader(top["leader"]);

  const field g = top["graph"];
  g.allow_keys({"adjacency", "leader_weights", "H", "P", "changes"});
  auto parse_graph = [&](const field& gf) {
    if (gf.has("H")) {
      if (gf.has("adjacency") || gf.has("leader_weights")) gf["H"].fail("give either H or adjacency + leader_weights, not both");
      const field h = gf["H"];
      return with_field(h, [&] { return network_graph::from_H(h.as_matrix()); });
    }
    const Eigen::MatrixXd A = gf["adjacency"].as_matrix();
    const Eigen::VectorXd b = gf["leader_weights"].as_vector();
    return with_field(gf, [&] { return network_graph(A, b); });
  };
  const network_graph graph = parse_graph(g);
  if (auto ch = g.optional("changes")) {
    if (!ch->is_seq()) ch->fail_value("must be a list of {at, adjacency, leader_weights} or {at, H}");
    if (ch->size() > 15) ch->fail("at most 15 topology changes");
    sim_duration last = sim_duration::from_ns(0);
    for (std::size_t i = 0; i < ch->size(); ++i) {
      const field c = ch->at(i);
      c.allow_keys({"at", "adjacency", "leader_weights", "H"});
      graph_change gc;
      gc.at = c["at"].as_duration();
      if (gc.at <= last) c["at"].fail_value("changes must come in increasing time, after 0");
      if (gc.at % sc.sim.step != 0) c["at"].fail_value("must be a whole multiple of time.step");
      if (gc.at >= sc.sim.duration) c["at"].fail_value("must be before the end of the run");
      last = gc.at;
      const network_graph ng = parse_graph(c);
      if (ng.size() != graph.size())
        c.fail("has " + std::to_string(ng.size()) + " followers, the graph has " + std::to_string(graph.size()));
      gc.adjacency = ng.adjacency();
      gc.leader_weights = ng.leader_weights();
      sc.sim.graph_changes.push_back(std::move(gc));
    }
  }
  sc.sim.adjacency = graph.adjacency();
  sc.sim.leader_weights = graph.leader_weights();
  const auto N = static_cast<Eigen::Index>(graph.size());
  if (auto p = g.optional("P")) {
    sc.P_given = true;
    if (p->is_scalar()) sc.P = p->as_positive() * Eigen::MatrixXd::Identity(N, N);
    else if (p->size() > 0 && p->at(0).is_seq()) sc.P = p->as_matrix();
    else sc.P = p->as_vector(N).asDiagonal();
    if (sc.P.rows() != N || sc.P.cols() != N)
      p->fail_value("must be " + std::to_string(N) + "x" + std::to_string(N));
    if (!sc.P.isDiagonal(0.0))
      p->fail("must be diagonal: an off-diagonal P_ij would need follower j's error at follower i (not distributed)");
    if ((sc.P.diagonal().array() <= 0.0).any()) p->fail_value("diagonal entries must be > 0");
  } else {
    sc.P = graph.stabilising_P();
  }

  const std::optional<field> defaults = top.optional("follower_defaults");
  if (defaults) defaults->expect_map();
  const field fl = top["followers"];
  if (!fl.is_seq()) fl.fail_value("must be a list of followers");
  if (static_cast<Eigen::Index>(fl.size()) != N)
    fl.fail("the graph has " + std::to_string(N) + " followers but " + std::to_string(fl.size()) + " are listed");
  for (std::size_t i = 0; i < fl.size(); ++i) {
    field one = fl.at(i);
    one.expect_map();
    if (defaults) one = field(merge(defaults->node(), one.node()), one.path(), &sc.file);
    sc.sim.followers.push_back(parse_follower(one, sc.seed, sc.sim.gravity, sc.P(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)),
                                              static_cast<int>(i) + 1));
  }

  // The fault seed derives from the scenario's seed also without a faults section, so that
  // faults added later (armada sweep) draw as they would from the file.
  sc.sim.faults.seed = stream_seed(sc.seed, 0xFA0175);
  if (auto fs = top.optional("faults")) {
    sc.sim.faults = parse_faults(*fs, stream_seed(sc.seed, 0xFA0175), static_cast<int>(N), sc.sim.adjacency);
    if (auto cr = fs->optional("crashes")) sc.crashes = parse_crashes(*cr, static_cast<int>(N), sc.sim.duration);
  }

  // The leader observer's whole-scenario checks, reported where the key is written (the
  // first follower's controller.leader_observer, or follower_defaults'), or, if only some
  // followers have it, at the first follower without it.
  if (std::any_of(sc.sim.followers.begin(), sc.sim.followers.end(), [](const follower_setup& s) { return s.observer.has_value(); })) {
    const bool all = std::all_of(sc.sim.followers.begin(), sc.sim.followers.end(), [](const follower_setup& s) { return s.observer.has_value(); });
    std::size_t at = 0;
    while (at < sc.sim.followers.size() && sc.sim.followers[at].observer.has_value() != all) ++at;
    const field one = fl.at(at);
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

  if (auto o = top.optional("output")) {
    o->allow_keys({"sample_period"});
    if (auto sp = o->optional("sample_period")) {
      sc.output.sample_period = sp->as_duration();
      if (sc.output.sample_period % sc.sim.step != 0) sp->fail_value("must be a whole multiple of time.step");
    }
  }
  sc.deploy = parse_deployment(root, sc.file, static_cast<int>(N));
  return sc;
}

void override_duration(scenario& sc, double seconds) {
  sc.sim.duration = sim_duration::from_seconds(seconds);
  validate_timing(sc.sim.step, sc.sim.substep, sc.sim.duration);
}

scenario load_scenario(const std::string& path, std::optional<std::uint64_t> seed) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw scenario_error(path + ": cannot open scenario file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path, seed);
}

}  // namespace armada
