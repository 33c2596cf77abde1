// Internal to armada_scenario: a YAML node with the path that reached it (every parse
// error says FILE:LINE:COL: path: problem), shared by every section's parser and by the
// deployment keys (hosts.cpp).
#pragma once

#include <Eigen/Dense>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "armada/error.hpp"
#include "armada/limits.hpp"
#include "armada/scenario.hpp"
#include "armada/sim_time.hpp"

namespace armada::scenario_parse {

/// Where a node is in the file: "FILE:LINE:COL" (the mark of a node yaml-cpp did not read
/// from the text, e.g. the empty document's root, is taken as 1:1).
std::string location(const std::string& file, const YAML::Mark& m);

/// A number as the messages print it: shortest form that reads back the same.
std::string num(double v);

/// A command-line override (`--set PATH=VALUE`) put into the document: its value's node, so
/// that a message about a value inside it names the override, not a place in the file.
struct applied_override {
  YAML::Node value;
  std::string text;  ///< "PATH=VALUE"
};
using override_list = std::vector<applied_override>;

/// True if `n` is `root` or a node within it (bounded: override values are small).
bool within(const YAML::Node& root, const YAML::Node& n);

/// A YAML node with the path that reached it, for error messages. A follower's node
/// carries follower_defaults' node of the same path (`defaults`): keys missing from the
/// node are looked up there, maps present in both merge recursively (the follower's keys
/// win). Nothing is copied: every value keeps the mark of the text it was read from.
class field {
public:
  field(YAML::Node node, std::string path, const std::string* file, std::optional<YAML::Node> defaults = std::nullopt,
        const override_list* sets = nullptr)
      : n_(std::move(node)), d_(std::move(defaults)), path_(std::move(path)), file_(file), sets_(sets) {}

  [[noreturn]] void fail(const std::string& problem) const { throw scenario_error(located(problem)); }
  /// fail() for a graph without a spanning tree: the error also carries what was computed.
  [[noreturn]] void fail_unreachable(const std::string& problem, const std::vector<int>& unreachable) const {
    scenario_error e(located(problem));
    e.no_spanning_tree = scenario_error::unreachable_followers{path_, unreachable};
    throw e;
  }
  [[noreturn]] void fail_value(const std::string& problem) const { fail(problem + " (got '" + text() + "')"); }

  std::string located(const std::string& problem) const {
    const std::string where = (path_.empty() ? "(top level)" : path_) + ": " + problem;
    if (sets_)
      for (const applied_override& o : *sets_)
        if (within(o.value, n_) || at_or_below(o.text.substr(0, o.text.find('=')))) return "--set " + o.text + ": " + where;
    return location(*file_, n_.Mark()) + ": " + where;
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
  const override_list* sets() const { return sets_; }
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
  bool has(const char* key) const { return has_own(key) || (d_ && (*d_)[key].IsDefined()); }
  /// Written in this node itself (not only in follower_defaults).
  bool has_own(const char* key) const { return n_.IsMap() && n_[key].IsDefined(); }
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
    return field(n_[i], path_ + "[" + std::to_string(i) + "]", file_, std::nullopt, sets_);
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
  /// The same for choices known at run time (the plant engines a program has).
  std::size_t as_choice(const std::vector<std::string>& choices) const {
    const std::string s = as_string();
    std::string list;
    for (std::size_t i = 0; i < choices.size(); ++i) {
      if (s == choices[i]) return i;
      list += (list.empty() ? "" : ", ") + choices[i];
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
  /// This field's path is `p` or within it ("a.b" is within "a", "a[1]" too).
  bool at_or_below(const std::string& p) const {
    return path_.compare(0, p.size(), p) == 0 && (path_.size() == p.size() || path_[p.size()] == '.' || path_[p.size()] == '[');
  }
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  /// The node of `key` (the caller checked has(key)), paired with the defaults' node of
  /// the same key when both are maps.
  field child(const char* key) const {
    const YAML::Node own = n_.IsMap() ? n_[key] : YAML::Node(YAML::NodeType::Undefined);
    if (!own.IsDefined()) return field((*d_)[key], join(key), file_, std::nullopt, sets_);
    if (d_ && own.IsMap()) {
      const YAML::Node def = (*d_)[key];
      if (def.IsDefined() && def.IsMap()) return field(own, join(key), file_, def, sets_);
    }
    return field(own, join(key), file_, std::nullopt, sets_);
  }
  void check_keys(const YAML::Node& map, std::initializer_list<const char*> allowed) const {
    std::set<std::string> seen;
    for (const auto& kv : map) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : field(kv.first, "", file_).text();
      field k(kv.first, join(key), file_, std::nullopt, sets_);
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
  const override_list* sets_ = nullptr;
};

/// Refuses a document whose walk would visit more nodes than the budget: aliases are
/// followed (an alias of an alias of ... is how a small file becomes an exponential
/// tree), and follower_defaults counts once more for every follower (it is merged under
/// each). Iterative, so a self-referential alias cannot exhaust the stack; stops as soon
/// as the budget is spent, so it costs at most the budget's visits.
void check_expansion(const YAML::Node& root, const std::string& text, const std::string& file);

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

}  // namespace armada::scenario_parse
