#include "armada/scenario.hpp"

#include <yaml-cpp/depthguard.h>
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
#include "armada/limits.hpp"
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

/// Where a node is in the file: "FILE:LINE:COL" (the mark of a node yaml-cpp did not read
/// from the text, e.g. the empty document's root, is taken as 1:1).
std::string location(const std::string& file, const YAML::Mark& m) {
  std::ostringstream os;
  os << file << ':' << (m.line >= 0 ? m.line + 1 : 1) << ':' << (m.column >= 0 ? m.column + 1 : 1);
  return os.str();
}

/// A number as the messages print it: shortest form that reads back the same.
std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// A YAML node with the path that reached it, for error messages. A follower's node
/// carries follower_defaults' node of the same path (`defaults`): keys missing from the
/// node are looked up there, maps present in both merge recursively (the follower's keys
/// win). Nothing is copied: every value keeps the mark of the text it was read from.
class field {
public:
  field(YAML::Node node, std::string path, const std::string* file, std::optional<YAML::Node> defaults = std::nullopt)
      : n_(std::move(node)), d_(std::move(defaults)), path_(std::move(path)), file_(file) {}

  [[noreturn]] void fail(const std::string& problem) const { throw scenario_error(located(problem)); }
  /// fail() for a graph without a spanning tree: the error also carries what was computed.
  [[noreturn]] void fail_unreachable(const std::string& problem, const std::vector<int>& unreachable) const {
    scenario_error e(located(problem));
    e.no_spanning_tree = scenario_error::unreachable_followers{path_, unreachable};
    throw e;
  }
  [[noreturn]] void fail_value(const std::string& problem) const { fail(problem + " (got '" + text() + "')"); }

  std::string located(const std::string& problem) const {
    return location(*file_, n_.Mark()) + ": " + (path_.empty() ? "(top level)" : path_) + ": " + problem;
  }

  std::string text() const {
    if (n_.IsScalar()) return n_.Scalar().size() > 60 ? n_.Scalar().substr(0, 57) + "..." : n_.Scalar();
    if (n_.IsNull()) return "";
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
  /// Rejects keys not in `allowed` and duplicate keys (of the node and of its defaults).
  void allow_keys(std::initializer_list<const char*> allowed) const {
    expect_map();
    check_keys(n_, allowed);
    if (d_) check_keys(*d_, allowed);
  }
  bool has(const char* key) const { return (n_.IsMap() && n_[key].IsDefined()) || (d_ && (*d_)[key].IsDefined()); }
  /// A required key. A key written with no value (`key:` or `key: ~`) is not "default": it
  /// is refused, as an empty list is where a value is required.
  field operator[](const char* key) const {
    if (!has(key)) fail(std::string("missing required key '") + key + "'");
    field c = child(key);
    if (c.is_null()) c.fail("has no value (remove the key to get its default, if it has one)");
    return c;
  }
  /// An optional key: absent gives nullopt; present, it must have a value.
  std::optional<field> optional(const char* key) const {
    if (!has(key)) return std::nullopt;
    return (*this)[key];
  }
  std::size_t size() const { return n_.size(); }
  /// Entry i of a sequence (the caller checked is_seq() and i < size()).
  field at(std::size_t i) const {
    if (!n_.IsSequence() || i >= n_.size()) fail_value("must be a list");
    return field(n_[i], path_ + "[" + std::to_string(i) + "]", file_);
  }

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
  /// A finite number in [lo, hi]; `what` says why the range (e.g. the limit's name).
  double as_in_range(double lo, double hi, const std::string& what) const {
    const double v = as_finite();
    if (!(v >= lo && v <= hi)) fail_value("must be in [" + num(lo) + ", " + num(hi) + "]" + (what.empty() ? "" : " (" + what + ")"));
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
  /// A simulated time span [s] > 0: a whole number of nanoseconds (the time resolution),
  /// at most limits::max_sim_seconds.
  sim_duration as_duration() const { return to_duration(as_positive()); }
  /// As as_duration, 0 allowed.
  sim_duration as_duration_or_zero() const { return to_duration(as_nonnegative()); }
  /// `seconds` (read from this node) as a sim_duration, or the reason it is not one.
  sim_duration to_duration(double seconds) const {
    if (seconds > limits::max_sim_seconds) fail_value("must be at most " + num(limits::max_sim_seconds) + " s (what integer nanoseconds hold)");
    const double ns = seconds * 1e9;
    if (seconds > 0 && ns < 0.5) fail_value("is below the time resolution of 1 ns (it would round to 0)");
    // Whole nanoseconds, up to the rounding of the decimal text (relative 1e-9 of the value).
    if (std::fabs(ns - std::round(ns)) > 1e-3 + 1e-9 * ns) fail_value("must be a whole number of nanoseconds (the time resolution)");
    return sim_duration::from_ns(std::llround(ns));
  }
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
  /// A list of rows, all of the same length, at most `max_rows` rows.
  Eigen::MatrixXd as_matrix(std::size_t max_rows) const {
    if (!n_.IsSequence() || n_.size() == 0) fail_value("must be a non-empty list of rows");
    const std::size_t rows = n_.size();
    if (rows > max_rows) fail("has " + std::to_string(rows) + " rows, at most " + std::to_string(max_rows) + " are allowed");
    std::size_t cols = 0;
    Eigen::MatrixXd m;
    for (std::size_t i = 0; i < rows; ++i) {
      const field r = at(i);
      if (!r.is_seq()) r.fail_value("must be a list of numbers (a matrix row)");
      if (i == 0) {
        cols = r.size();
        if (cols > max_rows) r.fail("has " + std::to_string(cols) + " entries, at most " + std::to_string(max_rows) + " are allowed");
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
    // Out of range (overflow or underflow, subnormals included): strtod gives +-inf,
    // a subnormal or +-0, which the callers then judge (finite? > 0?).
    if (ec == std::errc::result_out_of_range && p == s.data() + s.size()) return std::strtod(s.c_str(), nullptr);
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
  /// The node of `key` (the caller checked has(key)), paired with the defaults' node of
  /// the same key when both are maps.
  field child(const char* key) const {
    const YAML::Node own = n_.IsMap() ? n_[key] : YAML::Node(YAML::NodeType::Undefined);
    if (!own.IsDefined()) return field((*d_)[key], join(key), file_);
    if (d_ && own.IsMap()) {
      const YAML::Node def = (*d_)[key];
      if (def.IsDefined() && def.IsMap()) return field(own, join(key), file_, def);
    }
    return field(own, join(key), file_);
  }
  void check_keys(const YAML::Node& map, std::initializer_list<const char*> allowed) const {
    std::set<std::string> seen;
    for (const auto& kv : map) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : field(kv.first, "", file_).text();
      field k(kv.first, join(key), file_);
      if (!kv.first.IsScalar()) k.fail("a key must be a plain name");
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
  YAML::Node n_;
  std::optional<YAML::Node> d_;
  std::string path_;
  const std::string* file_;
};

/// Refuses a document whose walk would visit more nodes than the budget: aliases are
/// followed (an alias of an alias of ... is how a small file becomes an exponential
/// tree), and follower_defaults counts once more for every follower (it is merged under
/// each). Iterative, so a self-referential alias cannot exhaust the stack; stops as soon
/// as the budget is spent, so it costs at most the budget's visits.
void check_expansion(const YAML::Node& root, const std::string& text, const std::string& file) {
  const std::int64_t budget = limits::yaml_node_budget_floor + limits::yaml_nodes_per_byte * static_cast<std::int64_t>(text.size());
  struct entry {
    YAML::Node node;
    std::size_t depth;
    std::string label;
  };
  // Visits the tree under `top` (path `top_path`); returns the visits left, or fails at
  // the node where the budget ran out.
  auto walk = [&](const YAML::Node& top, const std::string& top_path, std::int64_t left, std::int64_t cost) {
    std::vector<entry> todo{{top, 0, top_path}};
    std::vector<std::string> path;
    while (!todo.empty()) {
      entry e = std::move(todo.back());
      todo.pop_back();
      path.resize(e.depth);
      path.push_back(std::move(e.label));
      left -= cost;
      if (left < 0) {
        std::string p;
        for (const std::string& s : path) p += s;
        field(e.node, p, &file)
            .fail("the document expands to more than " + std::to_string(budget) +
                  " YAML nodes (aliases followed, follower_defaults counted once per follower); at most " +
                  std::to_string(limits::yaml_node_budget_floor) + " + " + std::to_string(limits::yaml_nodes_per_byte) +
                  " per byte of the file are allowed");
      }
      if (e.node.IsMap()) {
        for (const auto& kv : e.node) {
          const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "?";
          todo.push_back({kv.first, e.depth + 1, (path.size() == 1 && path[0].empty() ? "" : ".") + key});
          todo.push_back({kv.second, e.depth + 1, (path.size() == 1 && path[0].empty() ? "" : ".") + key});
        }
      } else if (e.node.IsSequence()) {
        for (std::size_t i = 0; i < e.node.size(); ++i) todo.push_back({e.node[i], e.depth + 1, "[" + std::to_string(i) + "]"});
      }
    }
    return left;
  };
  std::int64_t left = walk(root, "", budget, 1);
  if (root.IsMap()) {
    const YAML::Node d = root["follower_defaults"], f = root["followers"];
    if (d.IsDefined() && f.IsDefined() && f.IsSequence() && f.size() > 0)
      walk(d, "follower_defaults", left, static_cast<std::int64_t>(std::min<std::size_t>(f.size(), static_cast<std::size_t>(budget))));
  }
}

/// Rethrows an input_error from core code with the field it concerns.
template <class F>
auto with_field(const field& f, F&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const no_spanning_tree_error& e) {
    f.fail_unreachable(e.what(), e.unreachable());
  } catch (const input_error& e) {
    f.fail(e.what());
  } catch (const std::invalid_argument& e) {
    f.fail(e.what());
  } catch (const YAML::Exception& e) {
    // A yaml-cpp lookup the parser did not foresee: still an error at this node.
    f.fail("cannot be read (" + e.msg + ")");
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

/// Reads a value that is given explicitly or drawn: a list, {uniform: [lo, hi]}.
Eigen::VectorXd parse_initial_vector(const field& f, Eigen::Index n, std::uint64_t seed) {
  if (f.is_seq()) return f.as_vector(n);
  if (f.is_map()) {
    f.allow_keys({"uniform"});
    const Eigen::VectorXd r = f["uniform"].as_vector(2);
    if (!(r[0] < r[1])) f["uniform"].fail_value("must be [low, high] with low < high");
    if (!std::isfinite(r[1] - r[0])) f["uniform"].fail_value("is too wide: high - low overflows");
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
      s.K = f["K"].as_matrix(static_cast<std::size_t>(limits::max_joints));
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

/// 1/gamma, refused unless both are finite normal numbers (a subnormal gamma's inverse
/// overflows).
double inverse_gain(const field& f, double gamma) {
  const double inv = 1.0 / gamma;
  if (!(gamma >= std::numeric_limits<double>::min()) || !std::isfinite(inv) || !(inv >= std::numeric_limits<double>::min()))
    f.fail_value("must be a normal number in [" + num(std::numeric_limits<double>::min()) + ", " +
                 num(1.0 / std::numeric_limits<double>::min()) + "] (the law uses 1/gamma)");
  return inv;
}

/// `reach`: the arm's sum of link lengths [m], which bounds sigma(J) and so the damping.
controller_config parse_controller(const field& f, Eigen::Index n, int np, double kp, double reach) {
  f.allow_keys({"variant", "gamma", "adapt", "ks", "damping", "singular_threshold", "torque_limit", "subtask", "leader_observer"});
  controller_config c;
  c.kp = kp;
  c.term = static_cast<torque_term>(f["variant"].as_choice({"paper", "local", "none"}));
  if (auto g = f.optional("gamma")) {
    if (g->is_seq()) {
      const Eigen::VectorXd v = g->as_vector(np);
      if ((v.array() <= 0.0).any()) g->fail_value("entries must be > 0");
      c.adaptation_gain.resize(np);
      for (int k = 0; k < np; ++k) c.adaptation_gain[k] = inverse_gain(g->at(static_cast<std::size_t>(k)), v[k]);
    } else {
      c.adaptation_gain = Eigen::VectorXd::Constant(np, inverse_gain(*g, g->as_positive()));
    }
  }
  if (auto a = f.optional("adapt")) c.adapt = a->as_bool();
  if (auto v = f.optional("ks")) c.ks = v->as_nonnegative();
  // Both are lengths compared with sigma(J) <= the arm's reach: beyond it the law would
  // only see lambda (J^+ ~ J^T / lambda^2 -> 0).
  const std::string reach_text = "at most the arm's reach, the sum of its link lengths";
  if (auto v = f.optional("damping")) c.damping = v->as_in_range(0.0, reach, reach_text);
  if (auto v = f.optional("singular_threshold")) c.singular_threshold = v->as_in_range(0.0, reach, reach_text);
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
  f.allow_keys({"id", "links", "friction", "controller", "initial", "missing_data", "missing_torque", "plant"});
  follower_setup s;
  const field idf = f["id"];
  const std::int64_t id = idf.as_int();
  if (id != expected_id)
    idf.fail_value("followers must be listed in order with ids 1..N; expected " + std::to_string(expected_id));
  s.id = static_cast<int>(id);
  const field links = f["links"];
  if (!links.is_seq() || links.size() < 2) links.fail_value("must be a list of at least 2 links");
  if (links.size() > static_cast<std::size_t>(limits::max_joints))
    links.fail("follower " + std::to_string(id) + " has " + std::to_string(links.size()) + " links; at most " +
               std::to_string(limits::max_joints) + " (max_joints) are supported");
  double reach = 0.0;
  for (std::size_t a = 0; a < links.size(); ++a) {
    const field L = links.at(a);
    L.allow_keys({"mass", "length", "com", "inertia"});
    link_params p;
    p.mass = L["mass"].as_positive();
    if (p.mass > limits::max_link_mass) L["mass"].fail_value("must be at most " + num(limits::max_link_mass) + " kg");
    p.length = L["length"].as_positive();
    if (p.length > limits::max_link_length) L["length"].fail_value("must be at most " + num(limits::max_link_length) + " m");
    p.com = L.has("com") ? L["com"].as_in_range(0.0, p.length, "the centre of mass lies on the link: 0 <= com <= length")
                         : 0.5 * p.length;
    const field in = L["inertia"];
    if (in.is_scalar() && in.node().Scalar() == "uniform_rod") p.inertia = p.mass * p.length * p.length / 12.0;
    else p.inertia = in.as_in_range(0.0, limits::max_link_inertia, "kg m^2 about the centre of mass");
    s.arm.links.push_back(p);
    reach += p.length;
  }
  const auto n = static_cast<Eigen::Index>(s.arm.links.size());
  const field frf = f["friction"];
  const Eigen::VectorXd fr = frf.as_vector(n);
  if ((fr.array() < 0.0).any()) frf.fail_value("entries must be >= 0");
  for (Eigen::Index k = 0; k < n; ++k)
    frf.at(static_cast<std::size_t>(k)).as_in_range(0.0, limits::max_friction, "viscous friction, N m s/rad");
  s.arm.friction.assign(fr.data(), fr.data() + fr.size());

  const planar_arm model(link_lengths(s.arm), gravity);
  const Eigen::VectorXd theta = with_field(links, [&] { return model.theta(s.arm); });
  if (!theta.allFinite()) links.fail("the arm's dynamic parameters overflow (mass, length, inertia or gravity too large)");
  if (auto pl = f.optional("plant")) {
    s.plant = parse_plant(*pl);
    with_field(pl->has("model") ? (*pl)["model"] : *pl, [&] { check_plant(s, model); });
  }
  s.controller = parse_controller(f["controller"], n, model.num_params(), kp, reach);
  if (auto o = f["controller"].optional("leader_observer")) s.observer = parse_leader_observer(*o);

  const field init = f["initial"];
  init.allow_keys({"q", "qd", "theta_hat"});
  const auto uid = static_cast<std::uint64_t>(id);
  s.q0 = parse_initial_vector(init["q"], n, stream_seed(seed, uid, 1));
  s.qd0 = parse_initial_vector(init["qd"], n, stream_seed(seed, uid, 2));
  const field th = init["theta_hat"];
  if (th.is_scalar() && th.node().Scalar() == "true_parameters") s.theta_hat0 = theta;
  else s.theta_hat0 = parse_initial_vector(th, model.num_params(), stream_seed(seed, uid, 3));
  auto missing = [](const field& m) {
    m.allow_keys({"policy", "max_age"});
    missing_data d;
    d.policy = static_cast<missing_policy>(m["policy"].as_choice({"hold", "age_limit", "drop"}));
    if (d.policy == missing_policy::age_limit) d.max_age = m["max_age"].as_duration();
    else if (m.has("max_age")) m["max_age"].fail("only with policy: age_limit");
    return d;
  };
  if (auto m = f.optional("missing_data")) s.missing = missing(*m);
  if (auto m = f.optional("missing_torque")) s.missing_torque = missing(*m);
  return s;
}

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
    } else if (cs.service == "logger") {
      c.fail("the logger must restart (give restart_after): nothing else records the run");
    }
    for (const crash_spec& o : out)
      if (o.service == cs.service) c["service"].fail_value("is already in faults.crashes (one crash per service)");
    out.push_back(cs);
    where.push_back(c);
  }
  // A restarted logger has only what it receives: a stream that is down when it rejoins
  // would have nothing to record (the value to hold was sent before it came back).
  if (const crash_spec* lg = crash_of(out, "logger"))
    for (std::size_t i = 0; i < out.size(); ++i)
      if (out[i].service != "logger" && out[i].service != "topology" && lg->restart_step && out[i].down().contains(*lg->restart_step)) {
        const std::size_t at = static_cast<std::size_t>(std::find_if(out.begin(), out.end(), [](const crash_spec& c) { return c.service == "logger"; }) - out.begin());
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

}  // namespace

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

namespace {

/// Rows with more than limits::max_neighbours entries a_ij > 0, refused at `f`.
void check_neighbours(const field& f, const Eigen::MatrixXd& adjacency) {
  for (Eigen::Index i = 0; i < adjacency.rows(); ++i) {
    const auto k = (adjacency.row(i).array() > 0.0).count();
    if (k > limits::max_neighbours)
      f.fail("follower " + std::to_string(i + 1) + " receives " + std::to_string(k) + " followers; at most " +
             std::to_string(limits::max_neighbours) + " (max_neighbours, the wire's neighbour list) are supported");
  }
}

/// The whole scenario from its document (sc.file and sc.text set). Throws scenario_error.
void parse_document(const YAML::Node& root, scenario& sc, std::optional<std::uint64_t> seed) {
  check_expansion(root, sc.text, sc.file);  // first: every later walk is then bounded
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

  if (auto gr = top.optional("gravity")) {
    sc.sim.gravity = gr->as_vector(2);
    if (!(sc.sim.gravity.norm() <= limits::max_gravity))
      gr->fail_value("must have a magnitude of at most " + num(limits::max_gravity) + " m/s^2");
  }
  sc.sim.leader = parse_leader(top["leader"]);

  const field g = top["graph"];
  g.allow_keys({"adjacency", "leader_weights", "H", "P", "changes"});
  const auto max_n = static_cast<std::size_t>(limits::max_followers);
  auto parse_graph = [&](const field& gf) {
    if (gf.has("H")) {
      if (gf.has("adjacency") || gf.has("leader_weights")) gf["H"].fail("give either H or adjacency + leader_weights, not both");
      const field h = gf["H"];
      const network_graph ng = with_field(h, [&] { return network_graph::from_H(h.as_matrix(max_n)); });
      check_neighbours(h, ng.adjacency());
      return ng;
    }
    const field a = gf["adjacency"];
    const Eigen::MatrixXd A = a.as_matrix(max_n);
    const field bf = gf["leader_weights"];
    if (bf.is_seq() && bf.size() > max_n)
      bf.fail("has " + std::to_string(bf.size()) + " entries, at most " + std::to_string(max_n) + " followers are allowed");
    const Eigen::VectorXd b = bf.as_vector();
    const network_graph ng = with_field(gf, [&] { return network_graph(A, b); });
    check_neighbours(a, ng.adjacency());
    return ng;
  };
  const network_graph graph = parse_graph(g);
  if (auto ch = g.optional("changes")) {
    if (!ch->is_seq() || ch->size() == 0)
      ch->fail_value("must be a non-empty list of {at, adjacency, leader_weights} or {at, H} (remove the key for none)");
    if (ch->size() > static_cast<std::size_t>(limits::max_graph_changes))
      ch->fail("at most " + std::to_string(limits::max_graph_changes) + " topology changes");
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
    else if (p->is_seq() && p->size() > 0 && p->at(0).is_seq()) sc.P = p->as_matrix(max_n);
    else if (p->is_seq()) sc.P = p->as_vector(N).asDiagonal();
    else p->fail_value("must be a number, a list of " + std::to_string(N) + " diagonal entries or a " + std::to_string(N) + "x" +
                       std::to_string(N) + " matrix");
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
    if (defaults) one = field(one.node(), one.path(), &sc.file, defaults->node());
    sc.sim.followers.push_back(parse_follower(one, sc.seed, sc.sim.gravity, sc.P(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)),
                                              static_cast<int>(i) + 1));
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

  // The leader observer's whole-scenario checks, reported where the key is written (the
  // first follower's controller.leader_observer, or follower_defaults'), or, if only some
  // followers have it, at the first follower without it.
  if (std::any_of(sc.sim.followers.begin(), sc.sim.followers.end(), [](const follower_setup& s) { return s.observer.has_value(); })) {
    const bool all = std::all_of(sc.sim.followers.begin(), sc.sim.followers.end(), [](const follower_setup& s) { return s.observer.has_value(); });
    std::size_t at = 0;
    while (at < sc.sim.followers.size() && sc.sim.followers[at].observer.has_value() != all) ++at;
    field one = fl.at(at);
    if (defaults) one = field(one.node(), one.path(), &sc.file, defaults->node());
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
}

}  // namespace

scenario parse_scenario(const std::string& text, const std::string& file, std::optional<std::uint64_t> seed) {
  scenario sc;
  sc.file = file;
  sc.text = text;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw scenario_error(location(file, e.mark) + ": YAML syntax error: nested deeper than " + std::to_string(e.depth()) + " levels");
  } catch (const YAML::Exception& e) {
    throw scenario_error(location(file, e.mark) + ": YAML syntax error: " + e.msg);
  }
  try {
    parse_document(root, sc, seed);
    sc.sim.make_plant = make_plant;  // every engine the scenario may name (builtin, MuJoCo)
    return sc;
  } catch (const YAML::Exception& e) {
    // A yaml-cpp lookup no field guarded: never let it out without a location.
    throw scenario_error(location(file, e.mark) + ": cannot be read (" + e.msg + ")");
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

scenario load_scenario(const std::string& path, std::optional<std::uint64_t> seed) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw scenario_error(path + ": cannot open scenario file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path, seed);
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
    const auto dash = c.service.find('-');
    const std::string kind = c.service.substr(0, dash);
    if (c.service == "leader") s.leader = c.down();
    if (kind != "plant" && kind != "follower") continue;  // the logger and the topology move no arm
    const auto i = static_cast<std::size_t>(std::stoi(c.service.substr(dash + 1)) - 1);
    (kind == "plant" ? s.plants : s.followers).at(i) = c.down();
  }
  return s;
}

}  // namespace armada
