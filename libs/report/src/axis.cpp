// Escaping, number formatting, tick generation and decimation.
#include "armada/report/report.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <numeric>

namespace armada::report {

namespace {

constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();
constexpr double max_abs = 1e300;  // bounds are clamped here so that hi - lo stays finite

std::string chars(double v, std::chars_format f, int precision) {
  std::array<char, 64> buf{};
  auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, f, precision);
  return std::string(buf.data(), r.ptr);
}

// "1.50e+06" -> "1.5e6", "-5e-05" -> "-5e-5", "2.000e+00" -> "2".
std::string tidy_scientific(const std::string& s) {
  auto e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mant = s.substr(0, e);
  std::string ex = s.substr(e + 1);
  if (mant.find('.') != std::string::npos) {
    while (!mant.empty() && mant.back() == '0') mant.pop_back();
    if (!mant.empty() && mant.back() == '.') mant.pop_back();
  }
  bool neg = !ex.empty() && ex.front() == '-';
  if (!ex.empty() && (ex.front() == '-' || ex.front() == '+')) ex.erase(0, 1);
  while (ex.size() > 1 && ex.front() == '0') ex.erase(0, 1);
  if (ex == "0") return mant;
  return mant + "e" + (neg ? "-" : "") + ex;
}

// Decimal exponent of a nice step (1, 2 or 5 × 10^k), robust against log10 rounding.
int step_exponent(double step) { return static_cast<int>(std::floor(std::log10(step) + 1e-9)); }

// 1, 2, 5 or 10 × 10^k nearest to x (x > 0).
double nice_step(double x) {
  double e = std::floor(std::log10(x));
  double p = std::pow(10.0, e);
  double f = x / p;
  double n = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  return n * p;
}

double clamp_bound(double v) { return std::clamp(v, -max_abs, max_abs); }

}  // namespace

std::string html_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size() + s.size() / 8);
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  static constexpr std::string_view replacement = "\xEF\xBF\xBD";
  for (std::size_t i = 0; i < n;) {
    unsigned char c = p[i];
    if (c < 0x80) {
      switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&#39;"; break;
        default:
          if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F) out += replacement;
          else out += static_cast<char>(c);
      }
      ++i;
      continue;
    }
    // Validate one UTF-8 sequence (no overlongs, no surrogates, ≤ U+10FFFF).
    std::size_t len = 0;
    std::uint32_t cp = 0;
    if (c >= 0xC2 && c <= 0xDF) { len = 2; cp = c & 0x1Fu; }
    else if (c >= 0xE0 && c <= 0xEF) { len = 3; cp = c & 0x0Fu; }
    else if (c >= 0xF0 && c <= 0xF4) { len = 4; cp = c & 0x07u; }
    bool ok = len != 0 && i + len <= n;
    for (std::size_t k = 1; ok && k < len; ++k) {
      if ((p[i + k] & 0xC0u) != 0x80u) ok = false;
      else cp = (cp << 6) | (p[i + k] & 0x3Fu);
    }
    if (ok) {
      if ((len == 3 && (cp < 0x800 || (cp >= 0xD800 && cp <= 0xDFFF))) || (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)))
        ok = false;
      // C1 controls (U+0080..U+009F) are not allowed in HTML text either.
      if (len == 2 && cp < 0xA0) ok = false;
    }
    if (ok) {
      out.append(s.substr(i, len));
      i += len;
    } else {
      out += replacement;
      ++i;
    }
  }
  return out;
}

std::string format_value(double v, int significant) {
  if (!std::isfinite(v)) return "\xE2\x80\x94";
  significant = std::clamp(significant, 1, 17);
  if (v == 0) return "0";
  double a = std::fabs(v);
  if (a >= 1e6 || a < 1e-3) return tidy_scientific(chars(v, std::chars_format::scientific, significant - 1));
  std::string s = chars(v, std::chars_format::general, significant);
  if (s.find('e') != std::string::npos) return tidy_scientific(s);
  return s;
}

ticks nice_ticks(double lo, double hi, int target, bool expand) {
  target = std::clamp(target, 2, 50);
  if (!std::isfinite(lo) && !std::isfinite(hi)) { lo = 0; hi = 1; }
  else if (!std::isfinite(lo)) lo = hi;
  else if (!std::isfinite(hi)) hi = lo;
  lo = clamp_bound(lo);
  hi = clamp_bound(hi);
  if (lo > hi) std::swap(lo, hi);
  double mag = std::max(std::fabs(lo), std::fabs(hi));
  if (hi - lo <= mag * 1e-10 || hi - lo < 1e-300) {
    double c = lo / 2 + hi / 2;
    double d = c == 0 ? 1.0 : std::max(std::fabs(c) * 0.05, 1e-300);
    lo = clamp_bound(c - d);
    hi = clamp_bound(c + d);
  }
  ticks t;
  double step = nice_step((hi - lo) / target);
  if (!(step > 0) || !std::isfinite(step)) step = 1;
  double klo = expand ? std::floor(lo / step + 1e-9) : std::ceil(lo / step - 1e-9);
  double khi = expand ? std::ceil(hi / step - 1e-9) : std::floor(hi / step + 1e-9);
  t.step = step;
  // min/max: k·step may miss the bound by an ulp (0.013 / 0.001 · 0.001 > 0.013).
  t.lo = expand ? std::min(klo * step, lo) : lo;
  t.hi = expand ? std::max(khi * step, hi) : hi;
  if (t.hi <= t.lo) t.hi = t.lo + step;
  for (double k = klo; k <= khi && t.values.size() < 200; k += 1) {
    double v = k * step;
    if (std::fabs(v) < step * 1e-9) v = 0;
    if (!expand) v = std::clamp(v, t.lo, t.hi);
    t.values.push_back(v);
  }
  return t;
}

std::vector<std::string> tick_labels(const ticks& t) {
  std::vector<std::string> out;
  out.reserve(t.values.size());
  double mag = 0;
  for (double v : t.values) mag = std::max(mag, std::fabs(v));
  const int es = step_exponent(t.step);
  const bool sci = mag >= 1e6 || es < -5;
  for (double v : t.values) {
    if (!std::isfinite(v)) { out.emplace_back(); continue; }
    if (v == 0) { out.emplace_back("0"); continue; }
    if (sci) {
      int e = static_cast<int>(std::floor(std::log10(std::fabs(v)) + 1e-12));
      int digits = std::clamp(e - es, 0, 16);
      out.push_back(tidy_scientific(chars(v, std::chars_format::scientific, digits)));
    } else {
      out.push_back(chars(v, std::chars_format::fixed, std::clamp(-es, 0, 17)));
      if (out.back() == "-0") out.back() = "0";
    }
  }
  return out;
}

log_ticks nice_log_ticks(double min_positive, double max_value) {
  log_ticks lt;
  if (!(min_positive > 0) || !std::isfinite(min_positive) || !std::isfinite(max_value) || !(max_value > 0)) {
    min_positive = 1e-3;
    max_value = 1;
  }
  if (max_value < min_positive) std::swap(min_positive, max_value);
  double a = std::log10(min_positive), b = std::log10(max_value);
  lt.lo_exp = static_cast<int>(std::floor(a + 1e-9));
  lt.hi_exp = static_cast<int>(std::ceil(b - 1e-9));
  if (lt.hi_exp <= lt.lo_exp) lt.hi_exp = lt.lo_exp + 1;
  const int span = lt.hi_exp - lt.lo_exp;
  if (span > 8) {
    static constexpr std::array<int, 7> steps{2, 3, 5, 10, 20, 50, 100};
    lt.step_exp = steps.back();
    for (int s : steps)
      if (span / s <= 7) { lt.step_exp = s; break; }
  }
  for (int e = lt.lo_exp; e <= lt.hi_exp; ++e) {
    if (e % lt.step_exp == 0) lt.major.push_back(e);
  }
  if (lt.major.empty()) lt.major.push_back(lt.lo_exp);
  if (span <= 6) {
    for (int e = lt.lo_exp; e < lt.hi_exp; ++e)
      for (int m = 2; m <= 9; ++m) lt.minor.push_back(m * std::pow(10.0, e));
  }
  return lt;
}

double log_floor(std::span<const double> y, int max_decades) {
  double mn = std::numeric_limits<double>::infinity(), mx = 0;
  for (double v : y) {
    if (std::isfinite(v) && v > 0) {
      mn = std::min(mn, v);
      mx = std::max(mx, v);
    }
  }
  if (!(mx > 0)) return 1e-3;
  int lo = static_cast<int>(std::floor(std::log10(mn) + 1e-9));
  int hi = static_cast<int>(std::ceil(std::log10(mx) - 1e-9));
  lo = std::max(lo, hi - std::max(1, max_decades));
  return std::pow(10.0, lo);
}

log_clamped clamp_for_log(std::span<const double> y, double floor) {
  log_clamped r;
  if (!(floor > 0) || !std::isfinite(floor)) floor = 1e-3;
  r.floor = floor;
  r.y.reserve(y.size());
  for (double v : y) {
    if (!std::isfinite(v)) {
      ++r.non_finite;
      r.y.push_back(nan_v);
    } else if (v <= 0) {
      ++r.non_positive;
      r.y.push_back(floor);
    } else if (v < floor) {
      ++r.below_floor;
      r.y.push_back(floor);
    } else {
      r.y.push_back(v);
    }
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// Decimation
// ---------------------------------------------------------------------------------------------

namespace {

struct point_sink {
  polyline& out;
  bool any = false;
  std::size_t last_nonfinite = 0;  // non-finite count before the last emitted point

  void emit(double x, double y, std::size_t nonfinite_before) {
    if (!any || nonfinite_before != last_nonfinite) out.starts.push_back(out.x.size());
    out.x.push_back(x);
    out.y.push_back(y);
    any = true;
    last_nonfinite = nonfinite_before;
  }
};

}  // namespace

polyline decimate_minmax(std::span<const double> t, std::span<const double> y, std::size_t max_points,
                         double t_lo, double t_hi) {
  polyline out;
  const std::size_t n = std::min(t.size(), y.size());
  if (n == 0 || max_points == 0) return out;

  // Visit samples in time order (a permutation only if t is not already sorted).
  std::vector<std::size_t> order;
  bool sorted = true;
  {
    double prev = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(t[i])) continue;
      if (t[i] < prev) { sorted = false; break; }
      prev = t[i];
    }
  }
  if (!sorted) {
    order.resize(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    // Non-finite times keep their place relative to neighbours by sorting them last-in-bucket:
    // they are treated as breaks anyway.
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      double ta = std::isfinite(t[a]) ? t[a] : std::numeric_limits<double>::infinity();
      double tb = std::isfinite(t[b]) ? t[b] : std::numeric_limits<double>::infinity();
      return ta < tb;
    });
  }
  auto idx = [&](std::size_t k) { return sorted ? k : order[k]; };

  point_sink sink{out};
  std::size_t nonfinite = 0;

  if (n <= max_points) {
    for (std::size_t k = 0; k < n; ++k) {
      std::size_t i = idx(k);
      if (!std::isfinite(t[i]) || !std::isfinite(y[i])) { ++nonfinite; continue; }
      sink.emit(t[i], y[i], nonfinite);
    }
    return out;
  }

  const std::size_t buckets = std::max<std::size_t>(1, max_points / 2);
  const std::size_t per_bucket = max_points >= 2 ? 2 : 1;
  const double width = t_hi - t_lo;
  const bool usable = std::isfinite(width) && width > 0;
  const double scale = usable ? static_cast<double>(buckets) / width : 0;

  struct extreme {
    std::size_t i = 0, order_pos = 0, nonfinite_before = 0;
    bool set = false;
  };
  extreme mn, mx;
  std::size_t current = std::numeric_limits<std::size_t>::max();

  auto flush = [&] {
    if (!mn.set) return;
    if (per_bucket == 1 || mn.i == mx.i) {
      const extreme& e = per_bucket == 1 ? mx : mn;
      sink.emit(t[e.i], y[e.i], e.nonfinite_before);
    } else {
      const extreme& a = mn.order_pos < mx.order_pos ? mn : mx;
      const extreme& b = mn.order_pos < mx.order_pos ? mx : mn;
      sink.emit(t[a.i], y[a.i], a.nonfinite_before);
      sink.emit(t[b.i], y[b.i], b.nonfinite_before);
    }
    mn = {};
    mx = {};
  };

  for (std::size_t k = 0; k < n; ++k) {
    std::size_t i = idx(k);
    if (!std::isfinite(t[i])) { ++nonfinite; continue; }
    std::size_t b = 0;
    if (usable) {
      double f = (t[i] - t_lo) * scale;
      if (f >= static_cast<double>(buckets)) b = buckets - 1;
      else if (f > 0) b = static_cast<std::size_t>(f);
    }
    if (b != current) {
      flush();
      current = b;
    }
    if (!std::isfinite(y[i])) { ++nonfinite; continue; }
    if (!mn.set || y[i] < y[mn.i]) mn = {i, k, nonfinite, true};
    if (!mx.set || y[i] > y[mx.i]) mx = {i, k, nonfinite, true};
  }
  flush();
  return out;
}

polyline decimate_minmax(std::span<const double> t, std::span<const double> y, std::size_t max_points) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const std::size_t n = std::min(t.size(), y.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(t[i])) {
      lo = std::min(lo, t[i]);
      hi = std::max(hi, t[i]);
    }
  }
  if (!(hi >= lo)) { lo = 0; hi = 0; }
  return decimate_minmax(t, y, max_points, lo, hi);
}

namespace {

// Iterative Douglas–Peucker on [first, last] of (x, y); marks kept points.
void douglas_peucker(std::span<const double> x, std::span<const double> y, std::size_t first, std::size_t last,
                     double tol2, std::vector<char>& keep) {
  keep[first] = keep[last] = 1;
  std::vector<std::pair<std::size_t, std::size_t>> stack{{first, last}};
  while (!stack.empty()) {
    auto [a, b] = stack.back();
    stack.pop_back();
    if (b <= a + 1) continue;
    const double ax = x[a], ay = y[a], dx = x[b] - ax, dy = y[b] - ay;
    const double len2 = dx * dx + dy * dy;
    double best = -1;
    std::size_t best_i = a;
    for (std::size_t i = a + 1; i < b; ++i) {
      double px = x[i] - ax, py = y[i] - ay, d2;
      if (len2 > 0) {
        double c = px * dy - py * dx;
        double u = (px * dx + py * dy) / len2;
        if (u < 0) d2 = px * px + py * py;
        else if (u > 1) { double qx = x[i] - x[b], qy = y[i] - y[b]; d2 = qx * qx + qy * qy; }
        else d2 = c * c / len2;
      } else {
        d2 = px * px + py * py;
      }
      if (d2 > best) { best = d2; best_i = i; }
    }
    if (best > tol2) {
      keep[best_i] = 1;
      stack.emplace_back(a, best_i);
      stack.emplace_back(best_i, b);
    }
  }
}

}  // namespace

polyline simplify_path(std::span<const double> x, std::span<const double> y, double tolerance,
                       std::size_t max_points) {
  const std::size_t n = std::min(x.size(), y.size());
  polyline out;
  if (n == 0 || max_points == 0) return out;
  // Finite runs.
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  for (std::size_t i = 0; i < n;) {
    while (i < n && !(std::isfinite(x[i]) && std::isfinite(y[i]))) ++i;
    if (i >= n) break;
    std::size_t j = i;
    while (j + 1 < n && std::isfinite(x[j + 1]) && std::isfinite(y[j + 1])) ++j;
    runs.emplace_back(i, j);
    i = j + 1;
  }
  if (!(tolerance > 0) || !std::isfinite(tolerance)) tolerance = 0;
  std::vector<char> keep(n, 0);
  for (int round = 0; round < 60; ++round) {
    std::fill(keep.begin(), keep.end(), 0);
    std::size_t kept = 0;
    for (auto [a, b] : runs) douglas_peucker(x, y, a, b, tolerance * tolerance, keep);
    for (char k : keep) kept += static_cast<std::size_t>(k);
    if (kept <= max_points) break;
    if (round == 59) break;
    tolerance = tolerance > 0 ? tolerance * 2 : 1e-12;
    if (!std::isfinite(tolerance)) break;
  }
  std::size_t total = 0;
  for (auto [a, b] : runs) {
    bool first = true;
    for (std::size_t i = a; i <= b; ++i) {
      if (!keep[i]) continue;
      if (total >= max_points) break;  // only reachable for absurd inputs (more runs than budget)
      if (first) out.starts.push_back(out.x.size());
      first = false;
      out.x.push_back(x[i]);
      out.y.push_back(y[i]);
      ++total;
    }
  }
  return out;
}

}  // namespace armada::report
