// Tests for armada_report: ticks, log axis, decimation, escaping, and a full-size report.
#include "armada/report/report.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rep = armada::report;

namespace {

constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();
constexpr double inf_v = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

// Is step = m × 10^k with m ∈ {1, 2, 5}?
bool is_nice_step(double step) {
  if (!(step > 0) || !std::isfinite(step)) return false;
  double e = std::floor(std::log10(step) + 1e-9);
  double m = step / std::pow(10.0, e);
  return std::fabs(m - 1) < 1e-6 || std::fabs(m - 2) < 1e-6 || std::fabs(m - 5) < 1e-6;
}

void expect_valid_ticks(const rep::ticks& t, double lo, double hi, bool expand) {
  SCOPED_TRACE("range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  EXPECT_TRUE(std::isfinite(t.lo) && std::isfinite(t.hi));
  EXPECT_LT(t.lo, t.hi);
  EXPECT_TRUE(is_nice_step(t.step)) << t.step;
  ASSERT_GE(t.values.size(), 2u);
  EXPECT_LE(t.values.size(), 16u);
  for (std::size_t i = 0; i < t.values.size(); ++i) {
    double v = t.values[i];
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, t.lo - t.step * 1e-6);
    EXPECT_LE(v, t.hi + t.step * 1e-6);
    double k = v / t.step;
    EXPECT_NEAR(k, std::round(k), 1e-6) << "tick " << v << " is not a multiple of " << t.step;
    if (i > 0) {
      EXPECT_NEAR(v - t.values[i - 1], t.step, t.step * 1e-6);
    }
  }
  if (expand && std::isfinite(lo) && std::isfinite(hi) && lo != hi) {
    EXPECT_LE(t.lo, std::min(lo, hi));
    EXPECT_GE(t.hi, std::max(lo, hi));
  }
  auto labels = rep::tick_labels(t);
  ASSERT_EQ(labels.size(), t.values.size());
  std::set<std::string> distinct(labels.begin(), labels.end());
  EXPECT_EQ(distinct.size(), labels.size()) << "tick labels must be distinguishable";
  for (const auto& l : labels) {
    EXPECT_FALSE(l.empty());
    std::string low = l;
    std::transform(low.begin(), low.end(), low.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    EXPECT_EQ(low.find("nan"), std::string::npos) << l;
    EXPECT_EQ(low.find("inf"), std::string::npos) << l;
  }
}

// Finds "nan"/"inf"/"infinity" as a word (case-insensitive); returns the offset or npos.
std::size_t find_non_finite_token(const std::string& s) {
  auto alpha = [](char c) { return std::isalpha(static_cast<unsigned char>(c)) != 0; };
  std::string low(s.size(), ' ');
  std::transform(s.begin(), s.end(), low.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const std::string w : {"nan", "inf", "infinity"}) {
    for (std::size_t p = low.find(w); p != std::string::npos; p = low.find(w, p + 1)) {
      bool before = p > 0 && alpha(low[p - 1]);
      bool after = p + w.size() < low.size() && alpha(low[p + w.size()]);
      if (!before && !after) return p;
    }
  }
  return std::string::npos;
}

// A tiny XML well-formedness checker for one <svg>…</svg> fragment: balanced tags, quoted
// attributes without '<', no duplicate attributes, '&' only as a known entity.
bool valid_entity_at(const std::string& s, std::size_t p) {
  static const std::vector<std::string> named{"&amp;", "&lt;", "&gt;", "&quot;", "&#39;", "&apos;"};
  for (const auto& e : named)
    if (s.compare(p, e.size(), e) == 0) return true;
  if (s.compare(p, 2, "&#") == 0) {
    std::size_t q = p + 2;
    while (q < s.size() && std::isdigit(static_cast<unsigned char>(s[q]))) ++q;
    return q > p + 2 && q < s.size() && s[q] == ';';
  }
  return false;
}

std::string check_xml(const std::string& s) {
  std::vector<std::string> stack;
  std::size_t i = 0;
  auto name_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == ':' || c == '_' || c == '.'; };
  while (i < s.size()) {
    char c = s[i];
    if (c == '&') {
      if (!valid_entity_at(s, i)) return "bad entity in text at " + std::to_string(i);
      ++i;
      continue;
    }
    if (c == '>') return "stray '>' in text at " + std::to_string(i);
    if (c != '<') {
      ++i;
      continue;
    }
    if (s.compare(i, 4, "<!--") == 0) {
      auto e = s.find("-->", i);
      if (e == std::string::npos) return "unterminated comment";
      i = e + 3;
      continue;
    }
    if (i + 1 < s.size() && s[i + 1] == '/') {
      std::size_t j = i + 2;
      while (j < s.size() && name_char(s[j])) ++j;
      std::string name = s.substr(i + 2, j - i - 2);
      if (j >= s.size() || s[j] != '>') return "bad closing tag " + name;
      if (stack.empty() || stack.back() != name)
        return "closing </" + name + "> does not match <" + (stack.empty() ? std::string("(none)") : stack.back()) + ">";
      stack.pop_back();
      i = j + 1;
      continue;
    }
    std::size_t j = i + 1;
    if (j >= s.size() || !std::isalpha(static_cast<unsigned char>(s[j]))) return "bad tag start at " + std::to_string(i);
    while (j < s.size() && name_char(s[j])) ++j;
    std::string name = s.substr(i + 1, j - i - 1);
    std::set<std::string> attrs;
    bool self_closing = false;
    for (;;) {
      while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
      if (j >= s.size()) return "unterminated tag " + name;
      if (s[j] == '>') { ++j; break; }
      if (s.compare(j, 2, "/>") == 0) { self_closing = true; j += 2; break; }
      std::size_t a = j;
      while (j < s.size() && name_char(s[j])) ++j;
      if (j == a) return "bad attribute in <" + name + "> at " + std::to_string(j);
      std::string an = s.substr(a, j - a);
      if (!attrs.insert(an).second) return "duplicate attribute " + an + " in <" + name + ">";
      if (j >= s.size() || s[j] != '=') return "attribute " + an + " without value in <" + name + ">";
      ++j;
      if (j >= s.size() || s[j] != '"') return "unquoted attribute " + an + " in <" + name + ">";
      std::size_t e = s.find('"', j + 1);
      if (e == std::string::npos) return "unterminated attribute " + an;
      for (std::size_t k = j + 1; k < e; ++k) {
        if (s[k] == '<') return "'<' in attribute " + an;
        if (s[k] == '&' && !valid_entity_at(s, k)) return "bad entity in attribute " + an;
      }
      j = e + 1;
      if (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j])) && s[j] != '>' && s[j] != '/')
        return "no space after attribute " + an;
    }
    if (!self_closing) stack.push_back(name);
    i = j;
  }
  if (!stack.empty()) return "unclosed <" + stack.back() + ">";
  return {};
}

std::vector<std::string> svg_fragments(const std::string& html) {
  std::vector<std::string> out;
  for (std::size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) {
    std::size_t e = html.find("</svg>", p);
    if (e == std::string::npos) {
      out.push_back(html.substr(p));  // will fail the checker
      break;
    }
    out.push_back(html.substr(p, e + 6 - p));
  }
  return out;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

std::string render(const rep::report_data& d) {
  std::ostringstream os;
  rep::write_html(d, os);
  return os.str();
}

// Everything the page shows outside the inline script (whose code legitimately says Infinity).
std::string without_script(const std::string& html) {
  auto a = html.find("<script>");
  auto b = html.find("</script>");
  if (a == std::string::npos || b == std::string::npos) return html;
  return html.substr(0, a) + html.substr(b + 9);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Ticks
// ---------------------------------------------------------------------------------------------

TEST(NiceTicks, CommonRanges) {
  {
    auto t = rep::nice_ticks(0, 60, 6, true);
    expect_valid_ticks(t, 0, 60, true);
    EXPECT_DOUBLE_EQ(t.step, 10);
    EXPECT_DOUBLE_EQ(t.lo, 0);
    EXPECT_DOUBLE_EQ(t.hi, 60);
    EXPECT_EQ(rep::tick_labels(t), (std::vector<std::string>{"0", "10", "20", "30", "40", "50", "60"}));
  }
  {
    auto t = rep::nice_ticks(0, 1, 5, true);
    expect_valid_ticks(t, 0, 1, true);
    EXPECT_DOUBLE_EQ(t.step, 0.2);
    auto l = rep::tick_labels(t);
    EXPECT_EQ(l.front(), "0");
    EXPECT_EQ(l[1], "0.2");
    EXPECT_EQ(l.back(), "1.0");
  }
  for (auto [lo, hi] : std::vector<std::pair<double, double>>{{-3.7, 12.2}, {0.013, 0.0171}, {3.3, 5.1}, {-0.2, 0.2},
                                                               {2.9, 4.7}, {-1e-3, 7e-3}, {99.5, 100.5}}) {
    expect_valid_ticks(rep::nice_ticks(lo, hi, 6, true), lo, hi, true);
    expect_valid_ticks(rep::nice_ticks(lo, hi, 8, false), lo, hi, false);
  }
}

TEST(NiceTicks, ZeroIsExactAndNoMinusZero) {
  auto t = rep::nice_ticks(-0.3, 0.7, 5, true);
  expect_valid_ticks(t, -0.3, 0.7, true);
  bool has_zero = false;
  for (double v : t.values)
    if (v == 0) has_zero = true;
  EXPECT_TRUE(has_zero);
  for (const auto& l : rep::tick_labels(t)) EXPECT_NE(l, "-0.0");
}

TEST(NiceTicks, TinyHugeNegative) {
  expect_valid_ticks(rep::nice_ticks(1e-9, 3e-9, 6, true), 1e-9, 3e-9, true);
  expect_valid_ticks(rep::nice_ticks(2.5e-14, 2.7e-14, 6, true), 2.5e-14, 2.7e-14, true);
  expect_valid_ticks(rep::nice_ticks(0, 3e12, 6, true), 0, 3e12, true);
  expect_valid_ticks(rep::nice_ticks(-4e7, 1.2e7, 6, true), -4e7, 1.2e7, true);
  expect_valid_ticks(rep::nice_ticks(-1e300, 1e300, 6, true), -1e300, 1e300, true);
  expect_valid_ticks(rep::nice_ticks(-5, -1, 6, true), -5, -1, true);
  expect_valid_ticks(rep::nice_ticks(-1e-6, -9e-7, 6, true), -1e-6, -9e-7, true);
  // Scientific labels for large magnitudes, and they stay distinct for a narrow range.
  auto big = rep::tick_labels(rep::nice_ticks(0, 3e12, 6, true));
  EXPECT_EQ(big.back().find('e') != std::string::npos, true) << big.back();
  EXPECT_EQ(rep::tick_labels(rep::nice_ticks(1e-9, 3e-9, 4, true)).back(), "3e-9");
  // Large offset, small width: labels need many digits but must stay distinct.
  expect_valid_ticks(rep::nice_ticks(1000.001, 1000.002, 5, true), 1000.001, 1000.002, true);
}

TEST(NiceTicks, DegenerateAndOddInput) {
  for (double v : {5.0, 0.0, -2.5, 1e-12, 3e9}) {
    auto t = rep::nice_ticks(v, v, 6, true);
    expect_valid_ticks(t, v, v, true);
    EXPECT_LE(t.lo, v);
    EXPECT_GE(t.hi, v);
  }
  // Width far below the magnitude (float noise) is treated as a single value.
  auto noisy = rep::nice_ticks(0.3, 0.3 + 1e-17, 6, true);
  expect_valid_ticks(noisy, 0.3, 0.3, true);
  EXPECT_GT(noisy.hi - noisy.lo, 1e-3);
  // Reversed, non-finite.
  expect_valid_ticks(rep::nice_ticks(10, 0, 6, true), 0, 10, true);
  expect_valid_ticks(rep::nice_ticks(nan_v, 4, 6, true), 4, 4, true);
  expect_valid_ticks(rep::nice_ticks(nan_v, nan_v, 6, true), 0, 1, true);
  expect_valid_ticks(rep::nice_ticks(-inf_v, inf_v, 6, true), 0, 1, true);
  expect_valid_ticks(rep::nice_ticks(1, inf_v, 6, false), 1, 1, false);
}

// ---------------------------------------------------------------------------------------------
// Log axis
// ---------------------------------------------------------------------------------------------

TEST(LogAxis, DecadesCoverData) {
  auto lt = rep::nice_log_ticks(3e-5, 2.5);
  EXPECT_EQ(lt.lo_exp, -5);
  EXPECT_EQ(lt.hi_exp, 1);
  EXPECT_EQ(lt.step_exp, 1);
  EXPECT_EQ(lt.major.front(), -5);
  EXPECT_EQ(lt.major.back(), 1);
  EXPECT_FALSE(lt.minor.empty());

  auto wide = rep::nice_log_ticks(1e-12, 1e7);
  EXPECT_EQ(wide.lo_exp, -12);
  EXPECT_EQ(wide.hi_exp, 7);
  EXPECT_GT(wide.step_exp, 1);
  EXPECT_LE(wide.major.size(), 11u);
  for (int e : wide.major) EXPECT_EQ(e % wide.step_exp, 0);
  EXPECT_TRUE(wide.minor.empty());

  auto one = rep::nice_log_ticks(0.3, 0.3);  // single value: one decade around it
  EXPECT_EQ(one.lo_exp, -1);
  EXPECT_EQ(one.hi_exp, 0);

  auto bad = rep::nice_log_ticks(-1, nan_v);  // nothing usable: default decades
  EXPECT_LT(bad.lo_exp, bad.hi_exp);
}

TEST(LogAxis, ClampsZerosNegativesAndNonFinite) {
  const std::vector<double> y{0.0, -1.0, 2e-4, 0.5, nan_v, inf_v, -inf_v, 3.0, 0.0};
  const double fl = rep::log_floor(y);
  EXPECT_DOUBLE_EQ(fl, 1e-4);  // decade at or below the smallest positive value
  auto c = rep::clamp_for_log(y, fl);
  ASSERT_EQ(c.y.size(), y.size());
  EXPECT_EQ(c.non_positive, 3u);
  EXPECT_EQ(c.non_finite, 3u);
  EXPECT_EQ(c.below_floor, 0u);
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (std::isfinite(y[i])) {
      EXPECT_TRUE(std::isfinite(c.y[i]));
      EXPECT_GE(c.y[i], fl);
    } else {
      EXPECT_TRUE(std::isnan(c.y[i]));
    }
  }
  // The dynamic range is capped: a denormal-sized value does not stretch the axis to 1e-300.
  const std::vector<double> wide{1e-300, 1.0};
  EXPECT_DOUBLE_EQ(rep::log_floor(wide, 12), 1e-12);
  auto cw = rep::clamp_for_log(wide, 1e-12);
  EXPECT_EQ(cw.below_floor, 1u);
  // Nothing positive.
  const std::vector<double> none{0.0, -2.0, nan_v};
  EXPECT_GT(rep::log_floor(none), 0);
}

TEST(LogAxis, PlotWithZerosNegativesNaNIsValidAndSaysSo) {
  rep::time_plot p;
  p.title = "error";
  p.y_label = "|e| [m]";
  p.log_y = true;
  rep::series s{"|e|", {}, {}};
  for (int i = 0; i < 5000; ++i) {
    double t = i * 0.01;
    s.t.push_back(t);
    double v = std::exp(-t / 5);
    if (i % 97 == 0) v = 0;
    if (i % 131 == 0) v = -v;
    if (i % 211 == 0) v = nan_v;
    if (i == 4000) v = inf_v;
    s.y.push_back(v);
  }
  p.lines.push_back(s);
  auto f = rep::svg_time_plot(p);
  EXPECT_EQ(check_xml(f.svg), "");
  EXPECT_EQ(find_non_finite_token(f.svg), std::string::npos);
  EXPECT_NE(f.note.find("drawn at the axis floor"), std::string::npos) << f.note;
  EXPECT_NE(f.note.find("non-finite"), std::string::npos) << f.note;
  EXPECT_NE(f.svg.find("data-log=\"1\""), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Decimation
// ---------------------------------------------------------------------------------------------

namespace {

struct lcg {
  std::uint64_t s;
  double next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  }
};

// For every bucket, the min and max finite input samples appear in the output.
void expect_keeps_extremes(const std::vector<double>& t, const std::vector<double>& y, std::size_t max_points,
                           double lo, double hi, const rep::polyline& out) {
  const std::size_t buckets = max_points / 2;
  std::map<std::size_t, std::pair<double, double>> ext;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(y[i]) || !std::isfinite(t[i])) continue;
    double f = (t[i] - lo) * (static_cast<double>(buckets) / (hi - lo));  // the documented formula
    std::size_t b = f <= 0 ? 0 : std::min(buckets - 1, static_cast<std::size_t>(f));
    auto it = ext.find(b);
    if (it == ext.end()) ext[b] = {y[i], y[i]};
    else {
      it->second.first = std::min(it->second.first, y[i]);
      it->second.second = std::max(it->second.second, y[i]);
    }
  }
  std::map<std::size_t, std::pair<double, double>> got;
  for (std::size_t i = 0; i < out.size(); ++i) {
    double f = (out.x[i] - lo) * (static_cast<double>(buckets) / (hi - lo));
    std::size_t b = f <= 0 ? 0 : std::min(buckets - 1, static_cast<std::size_t>(f));
    auto it = got.find(b);
    if (it == got.end()) got[b] = {out.y[i], out.y[i]};
    else {
      it->second.first = std::min(it->second.first, out.y[i]);
      it->second.second = std::max(it->second.second, out.y[i]);
    }
  }
  ASSERT_EQ(got.size(), ext.size());
  for (const auto& [b, mm] : ext) {
    ASSERT_TRUE(got.count(b)) << "bucket " << b;
    EXPECT_EQ(got[b].first, mm.first) << "bucket " << b << " lost its minimum";
    EXPECT_EQ(got[b].second, mm.second) << "bucket " << b << " lost its maximum";
  }
}

}  // namespace

TEST(Decimate, KeepsMinMaxOfEveryBucketWithinBudget) {
  lcg r{42};
  const std::size_t n = 60001;
  std::vector<double> t(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i) * 1e-3;
    y[i] = std::sin(t[i]) + 0.01 * r.next();
  }
  y[12345] = 50;   // single-sample spikes
  y[40000] = -75;
  for (std::size_t budget : {1128u, 1000u, 999u, 64u, 2u}) {
    SCOPED_TRACE("budget " + std::to_string(budget));
    auto out = rep::decimate_minmax(t, y, budget, 0.0, 60.0);
    EXPECT_LE(out.size(), budget);
    EXPECT_GE(out.size(), std::min<std::size_t>(budget, 2 * (budget / 2)) / 2);
    ASSERT_EQ(out.starts.size(), 1u);
    EXPECT_EQ(out.starts[0], 0u);
    expect_keeps_extremes(t, y, budget, 0.0, 60.0, out);
    EXPECT_EQ(*std::max_element(out.y.begin(), out.y.end()), 50);
    EXPECT_EQ(*std::min_element(out.y.begin(), out.y.end()), -75);
    for (std::size_t i = 1; i < out.size(); ++i) EXPECT_LE(out.x[i - 1], out.x[i]);
  }
  // Budget 1: never more than one point.
  EXPECT_LE(rep::decimate_minmax(t, y, 1).size(), 1u);
  EXPECT_EQ(rep::decimate_minmax(t, y, 0).size(), 0u);
}

TEST(Decimate, SmallInputPassesThrough) {
  std::vector<double> t{0, 1, 2, 3}, y{1, 5, 2, 4};
  auto out = rep::decimate_minmax(t, y, 100);
  EXPECT_EQ(out.x, t);
  EXPECT_EQ(out.y, y);
}

TEST(Decimate, NonFiniteBreaksTheLine) {
  const std::size_t n = 20000;
  std::vector<double> t(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = static_cast<double>(i);
    y[i] = std::cos(static_cast<double>(i) * 0.001);
  }
  for (std::size_t i = 5000; i < 6000; ++i) y[i] = nan_v;  // a gap
  y[9000] = inf_v;                                          // a single bad sample
  for (std::size_t i = 15000; i < n; ++i) y[i] = nan_v;     // diverged until the end
  auto out = rep::decimate_minmax(t, y, 400);
  EXPECT_LE(out.size(), 400u);
  for (double v : out.y) EXPECT_TRUE(std::isfinite(v));
  for (double v : out.x) EXPECT_TRUE(std::isfinite(v));
  ASSERT_EQ(out.starts.size(), 3u);  // before the gap, between gap and inf, after inf
  EXPECT_EQ(out.starts[0], 0u);
  EXPECT_LT(out.x[out.starts[1] - 1], 5000);
  EXPECT_GE(out.x[out.starts[1]], 6000);
  EXPECT_LT(out.x[out.starts[2] - 1], 9000);
  EXPECT_GT(out.x[out.starts[2]], 9000);
  EXPECT_LT(out.x.back(), 15000);
  expect_keeps_extremes(t, y, 400, 0, static_cast<double>(n - 1), out);
  // Pass-through path breaks too.
  std::vector<double> ts{0, 1, 2, 3, 4}, ys{1, nan_v, 2, 3, nan_v};
  auto small = rep::decimate_minmax(ts, ys, 10);
  EXPECT_EQ(small.size(), 3u);
  EXPECT_EQ(small.starts, (std::vector<std::size_t>{0, 1}));
}

TEST(Decimate, UnsortedTimesAreSorted) {
  lcg r{7};
  std::vector<double> t(5000), y(5000);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = r.next() * 100;
    y[i] = r.next();
  }
  auto out = rep::decimate_minmax(t, y, 200, 0, 100);
  EXPECT_LE(out.size(), 200u);
  expect_keeps_extremes(t, y, 200, 0, 100, out);
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_LE(out.x[i - 1], out.x[i]);
}

TEST(SimplifyPath, RespectsBudgetAndBreaks) {
  std::vector<double> x, y;
  for (int i = 0; i < 60001; ++i) {
    double t = i * 1e-3;
    x.push_back(100 * std::cos(t));
    y.push_back(100 * std::sin(t));
  }
  x[30000] = nan_v;
  auto out = rep::simplify_path(x, y, 0.3, 2000);
  EXPECT_LE(out.size(), 2000u);
  EXPECT_EQ(out.starts.size(), 2u);
  EXPECT_EQ(out.x.front(), x.front());
  EXPECT_EQ(out.x.back(), x.back());
  auto tight = rep::simplify_path(x, y, 0.3, 50);
  EXPECT_LE(tight.size(), 50u);
}

// ---------------------------------------------------------------------------------------------
// Plots
// ---------------------------------------------------------------------------------------------

namespace {

std::vector<double> attr_numbers(const std::string& svg, const std::string& name) {
  std::vector<double> out;
  auto p = svg.find(" " + name + "=\"");
  if (p == std::string::npos) return out;
  p += name.size() + 3;
  std::istringstream is(svg.substr(p, svg.find('"', p) - p));
  for (double v; is >> v;) out.push_back(v);
  return out;
}

}  // namespace

TEST(TimePlot, SpikeSurvivesAndAxisCoversIt) {
  rep::time_plot p;
  p.title = "torque";
  p.y_label = "tau [N m]";
  rep::series s{"tau1", {}, {}};
  for (int i = 0; i <= 60000; ++i) {
    s.t.push_back(i * 1e-3);
    s.y.push_back(std::sin(i * 1e-3));
  }
  s.y[31234] = 400;
  p.lines.push_back(s);
  std::vector<rep::event_mark> events;
  for (int e = 0; e < 100; ++e) events.push_back({e * 0.6, "svc", "deadline_missed", "x"});  // a rug
  events.push_back({30.0, "svc", "fault_injected", "one"});                                  // a full line
  p.events = events;
  auto f = rep::svg_time_plot(p);
  EXPECT_EQ(check_xml(f.svg), "");
  auto y = attr_numbers(f.svg, "data-y");
  ASSERT_EQ(y.size(), 4u);
  EXPECT_GE(y[3], 400);  // the top of the axis includes the single-sample spike
  EXPECT_LE(y[2], -1);
  auto x = attr_numbers(f.svg, "data-x");
  ASSERT_EQ(x.size(), 4u);
  EXPECT_DOUBLE_EQ(x[2], 0);
  EXPECT_DOUBLE_EQ(x[3], 60);
  EXPECT_LT(f.svg.size(), 40u * 1024);  // 60 001 samples drawn from about 2 × plot-width points
  EXPECT_NE(f.svg.find("deadline_missed (100)"), std::string::npos);
  EXPECT_NE(f.svg.find("fault_injected (1)"), std::string::npos);
}

TEST(PathPlot, EqualScalingAndClippedDivergence) {
  rep::path_plot p;
  p.title = "paths";
  rep::series leader{"leader", {}, {}}, runaway{"runaway <4>", {}, {}};
  for (int i = 0; i <= 20000; ++i) {
    double t = i * 1e-3;
    leader.t.push_back(4.2 + 0.76 * std::sin(0.5 * t));
    leader.y.push_back(3.6 + 0.3 * std::cos(t));
    // Diverges for the last 4 % of its finite samples, then turns non-finite.
    runaway.t.push_back(4 + (t > 19 ? std::exp(6 * (t - 19)) - 1 : 0.1 * std::sin(t)));
    runaway.y.push_back(t > 19.8 ? nan_v : 3.5 - (t > 19 ? std::exp(4 * (t - 19)) - 1 : 0));
  }
  p.paths = {leader, runaway};
  auto f = rep::svg_path_plot(p);
  EXPECT_EQ(check_xml(f.svg), "");
  EXPECT_EQ(find_non_finite_token(f.svg), std::string::npos);
  auto x = attr_numbers(f.svg, "data-x"), y = attr_numbers(f.svg, "data-y");
  ASSERT_EQ(x.size(), 4u);
  ASSERT_EQ(y.size(), 4u);
  const double sx = (x[3] - x[2]) / (x[1] - x[0]), sy = (y[3] - y[2]) / (y[1] - y[0]);
  EXPECT_NEAR(sx, sy, 1e-9 * sx) << "metres per unit must be equal on both axes";
  EXPECT_LT(x[3] - x[2], 10) << "the view must not be stretched by the diverged path";
  EXPECT_NE(f.note.find("runaway <4> leaves it"), std::string::npos) << f.note;
  EXPECT_NE(f.note.find("non-finite"), std::string::npos) << f.note;
  EXPECT_NE(f.svg.find("runaway &lt;4&gt;"), std::string::npos);
}

TEST(Timeline, RowsAndCounts) {
  std::vector<rep::event_mark> ev;
  for (int i = 0; i < 5000; ++i)
    ev.push_back({i * 0.01, i % 3 ? "plant_1" : "follower_<2>", i % 7 ? "deadline_missed" : "liveliness_changed", "t"});
  ev.push_back({nan_v, "logger", "info", "untimed"});
  auto f = rep::svg_event_timeline(ev, 0, 60);
  EXPECT_EQ(check_xml(f.svg), "");
  EXPECT_NE(f.svg.find("deadline_missed (4285)"), std::string::npos);
  EXPECT_NE(f.svg.find("follower_&lt;2&gt;"), std::string::npos);
  EXPECT_NE(f.note.find("1 event(s) without a finite time"), std::string::npos);
  EXPECT_LT(f.svg.size(), 120u * 1024);  // one tick per pixel column, row and kind at most
}

// ---------------------------------------------------------------------------------------------
// Escaping
// ---------------------------------------------------------------------------------------------

TEST(Escape, HostileStrings) {
  EXPECT_EQ(rep::html_escape("a<b>&\"c\"'d'"), "a&lt;b&gt;&amp;&quot;c&quot;&#39;d&#39;");
  EXPECT_EQ(rep::html_escape("&amp;"), "&amp;amp;");
  const std::string hostile = "</svg><script>alert(1)</script>\"onload=\"x\" &#x3c; \x01\x7f ]]> <!--";
  std::string e = rep::html_escape(hostile);
  for (char c : {'<', '>', '"', '\''}) EXPECT_EQ(e.find(c), std::string::npos) << c;
  EXPECT_EQ(check_xml(e), "");
  EXPECT_EQ(e.find('\x01'), std::string::npos);
  EXPECT_EQ(e.find('\x7f'), std::string::npos);
  // Valid UTF-8 survives, invalid becomes U+FFFD.
  EXPECT_EQ(rep::html_escape("\xCE\x98\xCC\x82 \xCF\x84 \xE2\x80\x94"), "\xCE\x98\xCC\x82 \xCF\x84 \xE2\x80\x94");
  EXPECT_EQ(rep::html_escape("a\xFF" "b"), "a\xEF\xBF\xBD" "b");
  EXPECT_EQ(rep::html_escape("\xC0\xAF"), "\xEF\xBF\xBD\xEF\xBF\xBD");  // overlong '/'
  EXPECT_EQ(rep::html_escape("\xE2\x82"), "\xEF\xBF\xBD\xEF\xBF\xBD");  // truncated
  EXPECT_EQ(rep::html_escape("tab\tnl\n"), "tab\tnl\n");
}

TEST(Escape, InReport) {
  rep::report_data d;
  d.title = "<script>alert('t')</script> & \"x\"";
  d.subtitle = "</h1><b>";
  d.facts = {{"<k>", "<v> & \"q\""}};
  d.notes = {"<img src=x onerror=alert(1)>"};
  d.events = {{1.0, "svc<1>", "err\"or", "<script>alert('e')</script>"}, {2.0, "svc&2", "info", "'single'"}};
  rep::follower_data f;
  f.id = 1;
  f.t = {0, 1, 2};
  f.x1 = f.x2 = f.xd1 = f.xd2 = {1, 2, 3};
  f.e_norm = {0.1, 0.01, 0.001};
  d.followers.push_back(f);
  std::string html = render(d);
  EXPECT_EQ(count(html, "<script"), 1u);  // only the page's own
  EXPECT_EQ(html.find("alert('"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(&#39;e&#39;)&lt;/script&gt;"), std::string::npos);
  for (const auto& svg : svg_fragments(html)) EXPECT_EQ(check_xml(svg), "") << svg.substr(0, 200);
}

// ---------------------------------------------------------------------------------------------
// Full report
// ---------------------------------------------------------------------------------------------

TEST(Report, FullSizeSyntheticDataSet) {
  rep::synthetic_options o;  // 4 followers, 60 s at 1 kHz = 60 001 samples per series, seed 3
  const rep::report_data d = rep::synthetic_report(o);
  ASSERT_EQ(d.followers.size(), 4u);
  ASSERT_EQ(d.followers[0].t.size(), 60001u);
  const std::string html = render(d);
  std::cout << "[ report   ] 4 followers x 60001 samples: " << html.size() << " bytes\n";
  EXPECT_LT(html.size(), 3u * 1024 * 1024);
  EXPECT_GT(html.size(), 50u * 1024);

  // 6 time plots per follower + the path plot + the event timeline.
  const auto svgs = svg_fragments(html);
  EXPECT_EQ(svgs.size(), 4u * 6 + 2);
  EXPECT_EQ(count(html, "<svg"), 4u * 6 + 2);
  EXPECT_EQ(count(html, "</svg>"), 4u * 6 + 2);
  for (const auto& s : svgs) {
    EXPECT_EQ(check_xml(s), "") << s.substr(0, 300);
    EXPECT_EQ(find_non_finite_token(s), std::string::npos) << s.substr(0, 300);
    EXPECT_LT(s.size(), 400u * 1024);
  }
  // NaN/Inf in the data (the diverged follower) must not leak into the page text.
  const std::string visible = without_script(html);
  auto bad = find_non_finite_token(visible);
  EXPECT_EQ(bad, std::string::npos) << visible.substr(bad == std::string::npos ? 0 : (bad > 80 ? bad - 80 : 0), 160);
  // Hostile event texts are escaped; the page has exactly one script, at the end.
  EXPECT_EQ(count(html, "<script"), 1u);
  EXPECT_EQ(html.find("alert('x')"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(&#39;x&#39;)"), std::string::npos);
  // No external resources.
  EXPECT_EQ(html.find("http://"), html.find("http://www.w3.org/2000/svg"));
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<link rel=\"stylesheet\""), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  // Structure.
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  EXPECT_EQ(count(html, "<table"), count(html, "</table>"));
  EXPECT_EQ(count(html, "<section"), count(html, "</section>"));
  EXPECT_NE(html.find("First 200 of"), std::string::npos);
  EXPECT_NE(html.find("id=\"f4\""), std::string::npos);
}

TEST(Report, ManyEventsStayBounded) {
  rep::synthetic_options o;
  o.duration = 10;
  o.events = 60000;  // e.g. a deadline miss every millisecond
  const std::string html = render(rep::synthetic_report(o));
  EXPECT_LT(html.size(), 2u * 1024 * 1024);
  EXPECT_NE(html.find("First 200 of 60002 events by time"), std::string::npos);
  EXPECT_EQ(count(html, "<svg"), 4u * 6 + 2);
  for (const auto& s : svg_fragments(html)) EXPECT_EQ(check_xml(s), "");
}

TEST(Report, DeterministicForASeed) {
  rep::synthetic_options o;
  o.duration = 5;
  o.events = 50;
  EXPECT_EQ(render(rep::synthetic_report(o)), render(rep::synthetic_report(o)));
}

TEST(Report, NaNInputProducesNoNaNText) {
  rep::report_data d;
  d.title = "all values non-finite";
  rep::follower_data f;
  f.id = 7;
  for (int i = 0; i < 3000; ++i) {
    f.t.push_back(i * 0.01);
    f.x1.push_back(nan_v);
    f.x2.push_back(i % 2 ? inf_v : -inf_v);
    f.e_norm.push_back(nan_v);
    f.sigma_min.push_back(i < 1500 ? 0.5 : nan_v);
  }
  f.tau = {f.x1, f.x2};
  f.t_diag = {0, nan_v, 2};
  f.theta_hat = {{nan_v, 1, inf_v}};
  d.followers.push_back(f);
  d.leader_x1 = {nan_v, 1};
  d.leader_x2 = {2, nan_v};
  d.events = {{nan_v, "s", "error", "untimed"}, {inf_v, "s", "info", "infinite"}, {1.0, "s", "info", "ok"}};
  d.facts = {{"k", rep::format_value(nan_v)}};
  const std::string html = render(d);
  const std::string visible = without_script(html);
  auto bad = find_non_finite_token(visible);
  EXPECT_EQ(bad, std::string::npos) << visible.substr(bad == std::string::npos ? 0 : (bad > 80 ? bad - 80 : 0), 160);
  for (const auto& s : svg_fragments(html)) EXPECT_EQ(check_xml(s), "") << s.substr(0, 300);
  EXPECT_NE(html.find("no finite samples"), std::string::npos);
}

// The parameter error |Theta_hat - Theta| / |Theta| is plotted only where it is known (the
// replay fills it from the recording's scenario for an arm its links describe).
TEST(Report, ParameterErrorIsPlottedOnlyWhereKnown) {
  rep::report_data d;
  d.title = "parameter error";
  for (int id : {1, 2}) {
    rep::follower_data f;
    f.id = id;
    for (int i = 0; i < 50; ++i) {
      f.t.push_back(i * 0.1);
      f.e_norm.push_back(1.0 / (1 + i));
      f.t_diag.push_back(i * 0.1);
    }
    f.theta_hat = {f.e_norm};
    if (id == 1) f.theta_error = f.e_norm;
    d.followers.push_back(f);
  }
  const std::string html = render(d);
  EXPECT_NE(html.find("aria-label=\"Follower 1 \xC2\xB7 parameter error\""), std::string::npos);
  EXPECT_EQ(html.find("aria-label=\"Follower 2 \xC2\xB7 parameter error\""), std::string::npos);
  for (const auto& svg : svg_fragments(html)) EXPECT_EQ(check_xml(svg), "") << svg.substr(0, 300);
}

TEST(Report, EmptyAndMismatchedData) {
  rep::report_data empty;
  std::string html = render(empty);
  EXPECT_EQ(count(html, "<svg"), 0u);
  EXPECT_NE(html.find("No events recorded."), std::string::npos);

  rep::report_data d;
  rep::follower_data f;
  f.id = 2;
  f.t = {0, 1, 2, 3};
  f.x1 = {1, 2};  // shorter than t
  f.x2 = {1, 2, 3, 4, 5};
  d.followers.push_back(f);
  html = render(d);
  EXPECT_NE(html.find("x1 has 2 samples but t has 4"), std::string::npos);
  for (const auto& s : svg_fragments(html)) EXPECT_EQ(check_xml(s), "");
  // Only the position plot and the path plot have data.
  EXPECT_EQ(count(html, "<svg"), 2u);
}

TEST(Report, WriteFileErrorsNameThePath) {
  rep::report_data d;
  const std::string bad = "/nonexistent-dir-armada/sub/report.html";
  try {
    rep::write_html_file(d, bad);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  const auto tmp = std::filesystem::temp_directory_path() / "armada_report_test.html";
  rep::write_html_file(d, tmp.string());
  EXPECT_GT(std::filesystem::file_size(tmp), 1000u);
  std::filesystem::remove(tmp);
}

TEST(Format, Values) {
  EXPECT_EQ(rep::format_value(0), "0");
  EXPECT_EQ(rep::format_value(1.23456), "1.235");
  EXPECT_EQ(rep::format_value(3.75e-05), "3.75e-5");
  EXPECT_EQ(rep::format_value(2e7, 3), "2e7");
  EXPECT_EQ(rep::format_value(nan_v), "\xE2\x80\x94");
  EXPECT_EQ(rep::format_value(-inf_v), "\xE2\x80\x94");
}
