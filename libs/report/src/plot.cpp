// SVG plots: time plots (linear or log10 y), equal-aspect path plots, event timeline.
#include "armada/report/report.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>

namespace armada::report {

namespace {

constexpr double inf_v = std::numeric_limits<double>::infinity();
constexpr double char_w = 6.3;
constexpr std::size_t max_full_markers = 40;  // per kind and plot; more become a rug at the top  // average glyph width at font-size 11 (layout estimate)
constexpr std::string_view font = "system-ui,-apple-system,'Segoe UI',Roboto,'Helvetica Neue',Arial,sans-serif";

constexpr std::array<std::string_view, 8> okabe_ito{"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                                    "#E69F00", "#56B4E9", "#F0E442", "#000000"};
// Palette order for many lines: the yellow is hard to see on white, so it comes last.
constexpr std::array<std::string_view, 7> line_colors{"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                                      "#E69F00", "#56B4E9", "#000000"};
constexpr std::array<std::string_view, 3> dashes{"", "6 3", "2 2"};

// Coordinates are written in tenths of a user unit.
std::int64_t q(double px) {
  if (!std::isfinite(px)) return 0;
  return static_cast<std::int64_t>(std::llround(std::clamp(px, -1e6, 1e6) * 10.0));
}

void put_tenths(std::string& s, std::int64_t v) {
  if (v < 0) {
    s += '-';
    v = -v;
  }
  std::array<char, 24> buf{};
  auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v / 10);
  s.append(buf.data(), r.ptr);
  if (v % 10 != 0) {
    s += '.';
    s += static_cast<char>('0' + v % 10);
  }
}

std::string n1(double px) {
  std::string s;
  put_tenths(s, q(px));
  return s;
}

std::string num_attr(double v) {
  // Full precision for data-* attributes read by the hover script; always finite here.
  if (!std::isfinite(v)) v = 0;
  std::array<char, 40> buf{};
  auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

// Compact SVG path data: absolute M per segment, then relative l/h/v with repeated commands
// elided. Points identical (after rounding to 0.1) to the previous one are dropped.
class path_data {
 public:
  void move(double x, double y) {
    finish();
    cur_x_ = q(x);
    cur_y_ = q(y);
    d_ += 'M';
    put_tenths(d_, cur_x_);
    d_ += ' ';
    put_tenths(d_, cur_y_);
    last_ = 'M';
    points_in_segment_ = 1;
  }
  void line(double x, double y) {
    std::int64_t nx = q(x), ny = q(y);
    std::int64_t dx = nx - cur_x_, dy = ny - cur_y_;
    if (dx == 0 && dy == 0) return;
    if (dx == 0) cmd('v', dy);
    else if (dy == 0) cmd('h', dx);
    else {
      cmd('l', dx);
      value(dy);
    }
    cur_x_ = nx;
    cur_y_ = ny;
    ++points_in_segment_;
  }
  // A segment of one point would be invisible: make it a zero-length line (round caps draw a dot).
  void finish() {
    if (points_in_segment_ == 1) {
      d_ += "h0";
      last_ = 'h';
    }
    points_in_segment_ = 0;
  }
  std::string take() {
    finish();
    return std::move(d_);
  }
  bool empty() const { return d_.empty(); }

 private:
  void cmd(char c, std::int64_t v) {
    if (c != last_) {
      d_ += c;
      last_ = c;
      put_tenths(d_, v);
    } else {
      value(v);
    }
  }
  void value(std::int64_t v) {
    if (v >= 0) d_ += ' ';
    put_tenths(d_, v);
  }
  std::string d_;
  std::int64_t cur_x_ = 0, cur_y_ = 0;
  char last_ = 0;
  int points_in_segment_ = 0;
};

double text_width(std::string_view s) {
  // Count code points, not bytes.
  std::size_t n = 0;
  for (unsigned char c : s)
    if ((c & 0xC0u) != 0x80u) ++n;
  return static_cast<double>(n) * char_w;
}

struct resolved_style {
  std::string color, dash;
  double width = 1.3;
};

resolved_style resolve(const std::vector<line_style>& styles, std::size_t i) {
  resolved_style r;
  const line_style* s = i < styles.size() ? &styles[i] : nullptr;
  r.color = s && !s->color.empty() ? s->color : std::string(line_colors[i % line_colors.size()]);
  r.dash = s ? s->dash : std::string(dashes[(i / line_colors.size()) % dashes.size()]);
  r.width = s && s->width > 0 && std::isfinite(s->width) ? s->width : 1.3;
  return r;
}

// Only #rrggbb / #rgb / plain colour names reach the SVG (escaping would not make a bad value
// valid, and the hover script copies it into a style).
std::string safe_color(const std::string& c) {
  bool ok = !c.empty() && c.size() <= 24;
  for (char ch : c)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '#')) ok = false;
  return ok ? c : std::string("#000000");
}
std::string safe_dash(const std::string& d) {
  for (char ch : d)
    if (!(std::isdigit(static_cast<unsigned char>(ch)) || ch == ' ' || ch == '.' || ch == ',')) return {};
  return d;
}

struct legend_item {
  std::string label;
  resolved_style style;
  bool marker_only = false;
};

// Lays the legend out in rows between x0 and x1 starting at y; returns the SVG and the height.
std::pair<std::string, double> legend(const std::vector<legend_item>& items, double x0, double x1, double y) {
  std::string s;
  if (items.empty()) return {s, 0};
  const double row_h = 15;
  double x = x0, row = 0;
  s += "<g class=\"legend\">";
  for (const auto& it : items) {
    double w = 22 + text_width(it.label) + 14;
    if (x > x0 && x + w > x1) {
      x = x0;
      row += 1;
    }
    double cy = y + row * row_h + 7;
    std::string col = safe_color(it.style.color);
    if (it.marker_only) {
      s += "<rect x=\"" + n1(x + 4) + "\" y=\"" + n1(cy - 4) + "\" width=\"10\" height=\"8\" fill=\"" + col +
           "\" opacity=\"0.8\"/>";
    } else {
      s += "<path d=\"M" + n1(x) + " " + n1(cy) + "h18\" stroke=\"" + col + "\" stroke-width=\"" +
           n1(std::max(it.style.width, 1.5)) + "\"";
      if (!it.style.dash.empty()) s += " stroke-dasharray=\"" + safe_dash(it.style.dash) + "\"";
      s += "/>";
    }
    s += "<text x=\"" + n1(x + 22) + "\" y=\"" + n1(cy + 3.5) + "\">" + html_escape(it.label) + "</text>";
    x += w;
  }
  s += "</g>";
  return {s, (row + 1) * row_h + 4};
}

std::string svg_open(double w, double h, const std::string& cls, const std::string& title) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"" + cls + "\" viewBox=\"0 0 " + n1(w) + " " + n1(h) +
         "\" width=\"" + n1(w) + "\" height=\"" + n1(h) + "\" role=\"img\" aria-label=\"" + html_escape(title) +
         "\" font-family=\"" + std::string(font) + "\" font-size=\"11\" fill=\"#222\"";
}

// Superscript exponent label "10^e" (or "m×10^e").
std::string log_label(int mant, int e) {
  std::string s;
  if (e == 0 && mant == 1) return "1";
  if (e == 1 && mant == 1) return "10";
  if (mant != 1) s += std::to_string(mant) + "\xC3\x97";
  s += "10<tspan dy=\"-0.45em\" font-size=\"8\">" + std::to_string(e) + "</tspan>";
  return s;
}
double log_label_width(int mant, int e) {
  double w = 2 * char_w + static_cast<double>(std::to_string(e).size()) * 4.8;
  if (mant != 1) w += 2 * char_w;
  return w;
}

struct axis_map {
  double px0, px1, v0, v1;  // pixel range and value range (px0 ↔ v0)
  double operator()(double v) const { return px0 + (v - v0) / (v1 - v0) * (px1 - px0); }
};

// {q2%, q98%, min, max} of a non-empty vector (reordered).
std::array<double, 4> quantile_box(std::vector<double>& v) {
  const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
  const double lo_full = *mn, hi_full = *mx;
  const std::size_t n = v.size();
  const auto k0 = static_cast<std::size_t>(static_cast<double>(n - 1) * 0.02);
  const auto k1 = static_cast<std::size_t>(static_cast<double>(n - 1) * 0.98);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k0), v.end());
  const double q0 = v[k0];
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k1), v.end());
  const double q1 = v[k1];
  return {q0, q1, lo_full, hi_full};
}

// Liang–Barsky: clips the segment to the box; false if nothing is left.
bool clip_segment(double& x0, double& y0, double& x1, double& y1, double xmin, double xmax, double ymin, double ymax) {
  double t0 = 0, t1 = 1;
  const double dx = x1 - x0, dy = y1 - y0;
  const double ps[4] = {-dx, dx, -dy, dy};
  const double qs[4] = {x0 - xmin, xmax - x0, y0 - ymin, ymax - y0};
  for (int i = 0; i < 4; ++i) {
    if (ps[i] == 0) {
      if (qs[i] < 0) return false;
      continue;
    }
    const double r = qs[i] / ps[i];
    if (ps[i] < 0) {
      if (r > t1) return false;
      t0 = std::max(t0, r);
    } else {
      if (r < t0) return false;
      t1 = std::min(t1, r);
    }
  }
  const double ax = x0 + t0 * dx, ay = y0 + t0 * dy, bx = x0 + t1 * dx, by = y0 + t1 * dy;
  x0 = ax;
  y0 = ay;
  x1 = bx;
  y1 = by;
  return true;
}

// Replaces the polyline (NaN = break) by its parts inside the box, with points on the edges
// where it leaves and re-enters.
void clip_to_box(std::vector<double>& x, std::vector<double>& y, double xmin, double xmax, double ymin, double ymax) {
  constexpr double gap = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> ox, oy;
  ox.reserve(x.size());
  oy.reserve(y.size());
  auto inside = [&](double px, double py) { return px >= xmin && px <= xmax && py >= ymin && py <= ymax; };
  auto push = [&](double px, double py) {
    ox.push_back(px);
    oy.push_back(py);
  };
  for (std::size_t i = 0; i < x.size(); ++i) {
    const bool ok = std::isfinite(x[i]) && std::isfinite(y[i]);
    const bool prev_ok = i > 0 && std::isfinite(x[i - 1]) && std::isfinite(y[i - 1]);
    if (!ok) {
      push(gap, gap);
      continue;
    }
    if (!prev_ok) {
      if (inside(x[i], y[i])) push(x[i], y[i]);
      else push(gap, gap);
      continue;
    }
    double ax = x[i - 1], ay = y[i - 1], bx = x[i], by = y[i];
    if (!clip_segment(ax, ay, bx, by, xmin, xmax, ymin, ymax)) {
      push(gap, gap);
      continue;
    }
    if (ax != x[i - 1] || ay != y[i - 1]) {  // entered from outside
      push(gap, gap);
      push(ax, ay);
    }
    push(bx, by);
    if (bx != x[i] || by != y[i]) push(gap, gap);  // left the box
  }
  x = std::move(ox);
  y = std::move(oy);
}

}  // namespace

std::span<const std::string_view> palette() { return okabe_ito; }

std::string event_color(std::string_view kind) {
  if (kind == "fault_injected") return "#D55E00";
  if (kind == "error") return "#000000";
  if (kind == "deadline_missed") return "#E69F00";
  if (kind == "liveliness_changed") return "#CC79A7";
  if (kind == "info") return "#56B4E9";
  static constexpr std::array<std::string_view, 3> others{"#009E73", "#0072B2", "#999999"};
  std::uint32_t h = 2166136261u;
  for (unsigned char c : kind) h = (h ^ c) * 16777619u;
  return std::string(others[h % others.size()]);
}

// ---------------------------------------------------------------------------------------------
// Time plot
// ---------------------------------------------------------------------------------------------

figure svg_time_plot(const time_plot& p) {
  figure fig;
  const double W = std::max(200, p.width);
  const double PH = std::max(60, p.plot_height);
  const double MR = 14;

  // x range over all finite times of all lines.
  double t_lo = inf_v, t_hi = -inf_v;
  std::size_t non_finite = 0, cut = 0;
  for (const auto& l : p.lines) {
    const std::size_t n = std::min(l.t.size(), l.y.size());
    cut += std::max(l.t.size(), l.y.size()) - n;
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isfinite(l.t[i])) {
        t_lo = std::min(t_lo, l.t[i]);
        t_hi = std::max(t_hi, l.t[i]);
      }
    }
  }
  if (!(t_hi >= t_lo)) { t_lo = 0; t_hi = 1; }
  ticks xt = nice_ticks(t_lo, t_hi, 8, false);
  const double x0 = xt.lo, x1 = xt.hi;

  // Prepare y values (log: clamp and transform) and decimate at a provisional width; the final
  // plot width differs by at most a few percent, which only changes the bucket count.
  std::vector<std::vector<double>> ys(p.lines.size());
  log_clamped totals;
  double log_fl = 1e-3;
  if (p.log_y) {
    std::vector<double> all;
    for (const auto& l : p.lines) all.insert(all.end(), l.y.begin(), l.y.end());
    log_fl = log_floor(all);
    totals.floor = log_fl;
    for (std::size_t k = 0; k < p.lines.size(); ++k) {
      log_clamped c = clamp_for_log(p.lines[k].y, log_fl);
      totals.non_positive += c.non_positive;
      totals.below_floor += c.below_floor;
      totals.non_finite += c.non_finite;
      for (double& v : c.y) v = std::isfinite(v) ? std::log10(v) : v;
      ys[k] = std::move(c.y);
    }
  } else {
    for (std::size_t k = 0; k < p.lines.size(); ++k) {
      for (double v : p.lines[k].y)
        if (!std::isfinite(v)) ++non_finite;
    }
  }
  auto y_of = [&](std::size_t k) -> std::span<const double> {
    return p.log_y ? std::span<const double>(ys[k]) : std::span<const double>(p.lines[k].y);
  };

  // y range and ticks; the left margin depends on the widest label, the bucket count on the
  // plot width. Decimate at the width for a first margin guess, then lay out.
  double ML = 56;
  const double PW_guess = W - ML - MR;
  const std::size_t budget = 2 * static_cast<std::size_t>(std::max(10.0, std::floor(PW_guess)));
  std::vector<polyline> lines;
  lines.reserve(p.lines.size());
  double y_lo = inf_v, y_hi = -inf_v;
  for (std::size_t k = 0; k < p.lines.size(); ++k) {
    lines.push_back(decimate_minmax(p.lines[k].t, y_of(k), budget, x0, x1));
    for (double v : lines.back().y) {
      y_lo = std::min(y_lo, v);
      y_hi = std::max(y_hi, v);
    }
  }
  const bool have_points = y_hi >= y_lo;

  double y0, y1;
  std::vector<std::pair<double, std::string>> ylabels;  // value (axis units) → label markup
  std::vector<double> ygrid, yminor;
  double label_w = 0;
  if (p.log_y) {
    log_ticks lt = nice_log_ticks(log_fl, have_points ? std::pow(10.0, y_hi) : 1.0);
    y0 = lt.lo_exp;
    y1 = lt.hi_exp;
    for (int e : lt.major) {
      ylabels.emplace_back(e, log_label(1, e));
      label_w = std::max(label_w, log_label_width(1, e));
      ygrid.push_back(e);
    }
    const bool label_minor = lt.hi_exp - lt.lo_exp <= 2;
    for (double m : lt.minor) {
      double e = std::log10(m);
      yminor.push_back(e);
      if (label_minor) {
        int mant = static_cast<int>(std::lround(m / std::pow(10.0, std::floor(e + 1e-9))));
        if (mant == 2 || mant == 5) {
          int ex = static_cast<int>(std::floor(e + 1e-9));
          ylabels.emplace_back(e, log_label(mant, ex));
          label_w = std::max(label_w, log_label_width(mant, ex));
        }
      }
    }
  } else {
    ticks yt = nice_ticks(have_points ? y_lo : 0, have_points ? y_hi : 1, 5, true);
    y0 = yt.lo;
    y1 = yt.hi;
    auto labels = tick_labels(yt);
    for (std::size_t i = 0; i < yt.values.size(); ++i) {
      ylabels.emplace_back(yt.values[i], html_escape(labels[i]));
      label_w = std::max(label_w, text_width(labels[i]));
      ygrid.push_back(yt.values[i]);
    }
  }
  ML = std::max(46.0, 22 + label_w + 8);
  const double PW = W - ML - MR;

  // Title, legend.
  std::vector<legend_item> items;
  for (std::size_t k = 0; k < p.lines.size(); ++k) items.push_back({p.lines[k].label, resolve(p.styles, k), false});
  auto [legend_svg, legend_h] = legend(items, ML, W - MR, 24);
  const double MT = 24 + legend_h + 4;
  const double H = MT + PH + 38;
  const axis_map X{ML, ML + PW, x0, x1};
  const axis_map Y{MT + PH, MT, y0, y1};

  std::string& s = fig.svg;
  s.reserve(4096 + 12 * budget * p.lines.size());
  s += svg_open(W, H, std::string("plot tp") + (p.log_y ? " log" : ""), p.title);
  s += " data-x=\"" + num_attr(ML) + " " + num_attr(ML + PW) + " " + num_attr(x0) + " " + num_attr(x1) + "\"";
  s += " data-y=\"" + num_attr(MT) + " " + num_attr(MT + PH) + " " + num_attr(y0) + " " + num_attr(y1) + "\"";
  s += " data-xl=\"" + html_escape(p.x_label) + "\"";
  if (p.log_y) s += " data-log=\"1\"";
  s += ">";
  s += "<title>" + html_escape(p.title) + "</title>";
  s += "<text class=\"ttl\" x=\"8\" y=\"15\" font-size=\"13\" font-weight=\"600\">" + html_escape(p.title) + "</text>";
  s += legend_svg;

  // Grid.
  {
    path_data g, gm;
    for (double v : ygrid) {
      g.move(ML, Y(v));
      g.line(ML + PW, Y(v));
    }
    for (double v : xt.values) {
      g.move(X(v), MT);
      g.line(X(v), MT + PH);
    }
    for (double v : yminor) {
      gm.move(ML, Y(v));
      gm.line(ML + PW, Y(v));
    }
    if (!gm.empty()) s += "<path class=\"minor\" d=\"" + gm.take() + "\" stroke=\"#f0f0f0\" stroke-width=\"1\"/>";
    if (!g.empty()) s += "<path class=\"grid\" d=\"" + g.take() + "\" stroke=\"#dedede\" stroke-width=\"1\"/>";
  }

  // Event markers: one path per kind, at most one marker per pixel column and kind. Kinds with
  // few markers get full-height lines; frequent kinds (e.g. deadline misses) a short rug along
  // the top edge, so that they do not hide the data.
  {
    std::map<std::string, std::vector<double>> by_kind;
    std::map<std::string, std::set<std::int64_t>> cols;
    for (const auto& e : p.events) {
      if (!std::isfinite(e.t) || e.t < x0 || e.t > x1) continue;
      double px = X(e.t);
      if (!cols[e.kind].insert(static_cast<std::int64_t>(std::floor(px))).second) continue;
      by_kind[e.kind].push_back(px);
    }
    if (!by_kind.empty()) {
      s += "<g class=\"events\" stroke-width=\"1\">";
      for (const auto& [kind, xs] : by_kind) {
        const bool rug = xs.size() > max_full_markers;
        path_data pd;
        for (double px : xs) {
          pd.move(px, MT);
          pd.line(px, rug ? MT + 7 : MT + PH);
        }
        s += "<path d=\"" + pd.take() + "\" stroke=\"" + event_color(kind) + "\" opacity=\"" + (rug ? "0.9" : "0.5") +
             "\"><title>" + html_escape(kind) + " (" + std::to_string(xs.size()) + ")</title></path>";
      }
      s += "</g>";
    }
  }

  // Lines.
  s += "<g fill=\"none\" stroke-linejoin=\"round\" stroke-linecap=\"round\">";
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const polyline& pl = lines[k];
    path_data d;
    std::size_t next = 0;
    for (std::size_t i = 0; i < pl.size(); ++i) {
      double px = X(pl.x[i]), py = Y(pl.y[i]);
      if (next < pl.starts.size() && pl.starts[next] == i) {
        d.move(px, py);
        ++next;
      } else {
        d.line(px, py);
      }
    }
    const resolved_style st = resolve(p.styles, k);
    s += "<path class=\"s\" data-label=\"" + html_escape(p.lines[k].label) + "\" stroke=\"" + safe_color(st.color) +
         "\" stroke-width=\"" + n1(st.width) + "\"";
    if (!st.dash.empty()) s += " stroke-dasharray=\"" + safe_dash(st.dash) + "\"";
    s += " d=\"" + d.take() + "\"/>";
  }
  s += "</g>";
  if (!have_points)
    s += "<text x=\"" + n1(ML + PW / 2) + "\" y=\"" + n1(MT + PH / 2) +
         "\" text-anchor=\"middle\" fill=\"#888\">no finite samples</text>";

  // Frame, ticks, labels, axis titles.
  s += "<rect x=\"" + n1(ML) + "\" y=\"" + n1(MT) + "\" width=\"" + n1(PW) + "\" height=\"" + n1(PH) +
       "\" fill=\"none\" stroke=\"#777\" stroke-width=\"1\"/>";
  {
    path_data tk;
    for (double v : xt.values) {
      tk.move(X(v), MT + PH);
      tk.line(X(v), MT + PH + 4);
    }
    for (const auto& [v, lab] : ylabels) {
      tk.move(ML - 4, Y(v));
      tk.line(ML, Y(v));
    }
    s += "<path d=\"" + tk.take() + "\" stroke=\"#777\" stroke-width=\"1\"/>";
  }
  auto xl = tick_labels(xt);
  s += "<g text-anchor=\"middle\">";
  for (std::size_t i = 0; i < xt.values.size(); ++i)
    s += "<text x=\"" + n1(X(xt.values[i])) + "\" y=\"" + n1(MT + PH + 15) + "\">" + html_escape(xl[i]) + "</text>";
  s += "</g><g text-anchor=\"end\">";
  for (const auto& [v, lab] : ylabels)
    s += "<text x=\"" + n1(ML - 6) + "\" y=\"" + n1(Y(v) + 3.5) + "\">" + lab + "</text>";
  s += "</g>";
  s += "<text x=\"" + n1(ML + PW / 2) + "\" y=\"" + n1(MT + PH + 31) + "\" text-anchor=\"middle\">" +
       html_escape(p.x_label) + "</text>";
  s += "<text transform=\"translate(13 " + n1(MT + PH / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       html_escape(p.y_label) + "</text>";
  s += "</svg>";

  // Caption note.
  std::string note;
  auto add = [&](const std::string& x) {
    if (!note.empty()) note += " ";
    note += x;
  };
  if (p.log_y) {
    if (totals.non_positive > 0)
      add(std::to_string(totals.non_positive) + " sample(s) \xE2\x89\xA4 0 drawn at the axis floor " +
          format_value(totals.floor, 3) + ".");
    if (totals.below_floor > 0)
      add(std::to_string(totals.below_floor) + " sample(s) below " + format_value(totals.floor, 3) +
          " (more than 12 decades under the maximum) drawn at the floor.");
    if (totals.non_finite > 0) add(std::to_string(totals.non_finite) + " non-finite sample(s) left as gaps.");
  } else if (non_finite > 0) {
    add(std::to_string(non_finite) + " non-finite sample(s) left as gaps.");
  }
  if (cut > 0) add(std::to_string(cut) + " sample(s) without a matching time (or value) ignored.");
  fig.note = note;
  return fig;
}

// ---------------------------------------------------------------------------------------------
// Path plot (equal axis scaling)
// ---------------------------------------------------------------------------------------------

figure svg_path_plot(const path_plot& p) {
  figure fig;
  const double W = std::max(200, p.width);
  const double PH = std::max(80, p.plot_height);
  const double MR = 14;

  // Full extent, and a robust one: the union over paths of each path's 2 %–98 % quantile box,
  // cut to the far fences (quartiles ± 3 IQR) of all points pooled, plus each path's start. A
  // diverged follower can be far larger than everything else; then the view is limited to the
  // robust box and lines are clipped at its edge.
  double xlo = inf_v, xhi = -inf_v, ylo = inf_v, yhi = -inf_v;
  double rxlo = inf_v, rxhi = -inf_v, rylo = inf_v, ryhi = -inf_v;
  std::size_t non_finite = 0;
  std::vector<std::vector<double>> pxs, pys;
  std::vector<double> all_x, all_y;
  for (const auto& s : p.paths) {
    const std::size_t n = std::min(s.t.size(), s.y.size());
    std::vector<double> xs, ys;
    xs.reserve(n);
    ys.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isfinite(s.t[i]) && std::isfinite(s.y[i])) {
        xs.push_back(s.t[i]);
        ys.push_back(s.y[i]);
      } else {
        ++non_finite;
      }
    }
    all_x.insert(all_x.end(), xs.begin(), xs.end());
    all_y.insert(all_y.end(), ys.begin(), ys.end());
    pxs.push_back(std::move(xs));
    pys.push_back(std::move(ys));
  }
  auto fences = [](std::vector<double>& v) -> std::pair<double, double> {
    if (v.empty()) return {-inf_v, inf_v};
    const std::size_t n = v.size();
    const auto k1 = static_cast<std::ptrdiff_t>((n - 1) / 4), k3 = static_cast<std::ptrdiff_t>(3 * (n - 1) / 4);
    std::nth_element(v.begin(), v.begin() + k1, v.end());
    const double q1 = v[static_cast<std::size_t>(k1)];
    std::nth_element(v.begin(), v.begin() + k3, v.end());
    const double q3 = v[static_cast<std::size_t>(k3)];
    return {q1 - 3 * (q3 - q1), q3 + 3 * (q3 - q1)};
  };
  const auto [fxlo, fxhi] = fences(all_x);
  const auto [fylo, fyhi] = fences(all_y);
  for (std::size_t k = 0; k < pxs.size(); ++k) {
    auto& xs = pxs[k];
    auto& ys = pys[k];
    if (xs.empty()) continue;
    const double start_x = xs.front(), start_y = ys.front();
    auto [qx0, qx1, fx0, fx1] = quantile_box(xs);
    auto [qy0, qy1, fy0, fy1] = quantile_box(ys);
    xlo = std::min(xlo, fx0);
    xhi = std::max(xhi, fx1);
    ylo = std::min(ylo, fy0);
    yhi = std::max(yhi, fy1);
    qx0 = std::max(qx0, fxlo);
    qx1 = std::min(qx1, fxhi);
    qy0 = std::max(qy0, fylo);
    qy1 = std::min(qy1, fyhi);
    if (qx0 <= qx1 && qy0 <= qy1) {
      rxlo = std::min(rxlo, qx0);
      rxhi = std::max(rxhi, qx1);
      rylo = std::min(rylo, qy0);
      ryhi = std::max(ryhi, qy1);
    }
    // The start point always stays in view (divergence happens later, not at the start).
    rxlo = std::min(rxlo, start_x);
    rxhi = std::max(rxhi, start_x);
    rylo = std::min(rylo, start_y);
    ryhi = std::max(ryhi, start_y);
  }
  const bool have_points = xhi >= xlo;
  if (!have_points) { xlo = 0; xhi = 1; ylo = 0; yhi = 1; }
  bool clipped = false;
  if (have_points) {
    const double rsize = std::max({rxhi - rxlo, ryhi - rylo, 1e-9 * std::max(std::fabs(rxlo), std::fabs(rylo))});
    if (xhi - xlo > 3 * rsize || yhi - ylo > 3 * rsize) {
      const double pad = 0.1 * rsize;
      xlo = std::max(xlo, rxlo - pad);
      xhi = std::min(xhi, rxhi + pad);
      ylo = std::max(ylo, rylo - pad);
      yhi = std::min(yhi, ryhi + pad);
      clipped = true;
    }
  }
  ticks bx = nice_ticks(xlo, xhi, 6, true), by = nice_ticks(ylo, yhi, 6, true);

  // Equal scaling: fit the padded data box, then widen the shorter side to fill the area.
  double ML = 56, PW = 0, sc = 1, ax0 = 0, ax1 = 1, ay0 = 0, ay1 = 1;
  ticks xt, yt;
  std::vector<std::string> ylab;
  for (int pass = 0; pass < 2; ++pass) {
    PW = W - ML - MR;
    sc = std::min(PW / (bx.hi - bx.lo), PH / (by.hi - by.lo));
    if (!(sc > 0) || !std::isfinite(sc)) sc = 1;
    const double cx = bx.lo / 2 + bx.hi / 2, cy = by.lo / 2 + by.hi / 2;
    ax0 = cx - PW / (2 * sc);
    ax1 = cx + PW / (2 * sc);
    ay0 = cy - PH / (2 * sc);
    ay1 = cy + PH / (2 * sc);
    // One tick step for both axes (equal scaling deserves equal spacing).
    xt = nice_ticks(ax0, ax1, std::max(3, static_cast<int>(PW / 80)), false);
    yt.lo = ay0;
    yt.hi = ay1;
    yt.step = xt.step;
    yt.values.clear();
    for (double k = std::ceil(ay0 / xt.step - 1e-9); k * xt.step <= ay1 + xt.step * 1e-9 && yt.values.size() < 200; k += 1) {
      double v = k * xt.step;
      yt.values.push_back(std::fabs(v) < xt.step * 1e-9 ? 0.0 : v);
    }
    ylab = tick_labels(yt);
    double lw = 0;
    for (const auto& l : ylab) lw = std::max(lw, text_width(l));
    double need = std::max(46.0, 22 + lw + 8);
    if (std::fabs(need - ML) < 1) break;
    ML = need;
  }
  PW = W - ML - MR;

  std::vector<legend_item> items;
  for (std::size_t k = 0; k < p.paths.size(); ++k) items.push_back({p.paths[k].label, resolve(p.styles, k), false});
  auto [legend_svg, legend_h] = legend(items, ML, W - MR, 24);
  const double MT = 24 + legend_h + 4;
  const double H = MT + PH + 38;
  const axis_map X{ML, ML + PW, ax0, ax1};
  const axis_map Y{MT + PH, MT, ay0, ay1};

  std::string& s = fig.svg;
  s += svg_open(W, H, "plot xy", p.title);
  s += " data-x=\"" + num_attr(ML) + " " + num_attr(ML + PW) + " " + num_attr(ax0) + " " + num_attr(ax1) + "\"";
  s += " data-y=\"" + num_attr(MT) + " " + num_attr(MT + PH) + " " + num_attr(ay0) + " " + num_attr(ay1) + "\"";
  s += " data-xl=\"" + html_escape(p.x_label) + "\" data-yl=\"" + html_escape(p.y_label) + "\" data-xy=\"1\">";
  s += "<title>" + html_escape(p.title) + "</title>";
  s += "<text class=\"ttl\" x=\"8\" y=\"15\" font-size=\"13\" font-weight=\"600\">" + html_escape(p.title) + "</text>";
  s += legend_svg;
  {
    path_data g;
    for (double v : yt.values) {
      g.move(ML, Y(v));
      g.line(ML + PW, Y(v));
    }
    for (double v : xt.values) {
      g.move(X(v), MT);
      g.line(X(v), MT + PH);
    }
    if (!g.empty()) s += "<path class=\"grid\" d=\"" + g.take() + "\" stroke=\"#dedede\" stroke-width=\"1\"/>";
  }
  std::string markers;
  std::vector<std::string> leaving;
  s += "<g fill=\"none\" stroke-linejoin=\"round\" stroke-linecap=\"round\">";
  for (std::size_t k = 0; k < p.paths.size(); ++k) {
    const auto& src = p.paths[k];
    const std::size_t n = std::min(src.t.size(), src.y.size());
    std::vector<double> px(n), py(n);
    std::size_t outside = 0;
    for (std::size_t i = 0; i < n; ++i) {
      bool ok = std::isfinite(src.t[i]) && std::isfinite(src.y[i]);
      px[i] = ok ? std::clamp(X(src.t[i]), -1e12, 1e12) : std::numeric_limits<double>::quiet_NaN();
      py[i] = ok ? std::clamp(Y(src.y[i]), -1e12, 1e12) : std::numeric_limits<double>::quiet_NaN();
      if (ok && (px[i] < ML - 0.5 || px[i] > ML + PW + 0.5 || py[i] < MT - 0.5 || py[i] > MT + PH + 0.5)) ++outside;
    }
    if (outside > 0) {
      clip_to_box(px, py, ML, ML + PW, MT, MT + PH);
      leaving.push_back(src.label);
    }
    polyline pl = simplify_path(px, py, 0.3, 8000);
    path_data d;
    std::size_t next = 0;
    for (std::size_t i = 0; i < pl.size(); ++i) {
      if (next < pl.starts.size() && pl.starts[next] == i) {
        d.move(pl.x[i], pl.y[i]);
        ++next;
      } else {
        d.line(pl.x[i], pl.y[i]);
      }
    }
    const resolved_style st = resolve(p.styles, k);
    const std::string col = safe_color(st.color);
    s += "<path class=\"s\" data-label=\"" + html_escape(src.label) + "\" stroke=\"" + col + "\" stroke-width=\"" +
         n1(st.width) + "\"";
    if (!st.dash.empty()) s += " stroke-dasharray=\"" + safe_dash(st.dash) + "\"";
    s += " d=\"" + d.take() + "\"/>";
    if (pl.size() > 0) {
      markers += "<circle cx=\"" + n1(pl.x.front()) + "\" cy=\"" + n1(pl.y.front()) + "\" r=\"3.5\" fill=\"#fff\" stroke=\"" +
                 col + "\" stroke-width=\"1.5\"><title>" + html_escape(src.label) + " start</title></circle>";
      markers += "<circle cx=\"" + n1(pl.x.back()) + "\" cy=\"" + n1(pl.y.back()) + "\" r=\"3\" fill=\"" + col +
                 "\"><title>" + html_escape(src.label) + " end</title></circle>";
    }
  }
  s += "</g>";
  s += markers;
  if (!have_points)
    s += "<text x=\"" + n1(ML + PW / 2) + "\" y=\"" + n1(MT + PH / 2) +
         "\" text-anchor=\"middle\" fill=\"#888\">no finite samples</text>";
  s += "<rect x=\"" + n1(ML) + "\" y=\"" + n1(MT) + "\" width=\"" + n1(PW) + "\" height=\"" + n1(PH) +
       "\" fill=\"none\" stroke=\"#777\" stroke-width=\"1\"/>";
  auto xl = tick_labels(xt);
  s += "<g text-anchor=\"middle\">";
  for (std::size_t i = 0; i < xt.values.size(); ++i)
    s += "<text x=\"" + n1(X(xt.values[i])) + "\" y=\"" + n1(MT + PH + 15) + "\">" + html_escape(xl[i]) + "</text>";
  s += "</g><g text-anchor=\"end\">";
  for (std::size_t i = 0; i < yt.values.size(); ++i)
    s += "<text x=\"" + n1(ML - 6) + "\" y=\"" + n1(Y(yt.values[i]) + 3.5) + "\">" + html_escape(ylab[i]) + "</text>";
  s += "</g>";
  s += "<text x=\"" + n1(ML + PW / 2) + "\" y=\"" + n1(MT + PH + 31) + "\" text-anchor=\"middle\">" +
       html_escape(p.x_label) + "</text>";
  s += "<text transform=\"translate(13 " + n1(MT + PH / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       html_escape(p.y_label) + "</text>";
  s += "</svg>";
  fig.note = "Equal axis scaling; \xE2\x97\x8B start, \xE2\x97\x8F end of what is in view.";
  if (clipped && !leaving.empty()) {
    std::string who;
    for (std::size_t i = 0; i < leaving.size(); ++i) who += (i ? ", " : "") + leaving[i];
    fig.note += " The view is limited to the bulk of the data; " + who + " leave" + (leaving.size() == 1 ? "s" : "") +
                " it and " + (leaving.size() == 1 ? "is" : "are") + " clipped at the frame.";
  }
  if (non_finite > 0) fig.note += " " + std::to_string(non_finite) + " non-finite point(s) left as gaps.";
  return fig;
}

// ---------------------------------------------------------------------------------------------
// Event timeline
// ---------------------------------------------------------------------------------------------

namespace {

int kind_rank(const std::string& k) {
  static constexpr std::array<std::string_view, 5> known{"fault_injected", "error", "deadline_missed",
                                                         "liveliness_changed", "info"};
  for (std::size_t i = 0; i < known.size(); ++i)
    if (k == known[i]) return static_cast<int>(i);
  return static_cast<int>(known.size());
}

std::string shorten(const std::string& s, std::size_t max_cp) {
  std::size_t cps = 0, i = 0;
  for (; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0u) != 0x80u) {
      if (cps == max_cp) return s.substr(0, i) + "\xE2\x80\xA6";
      ++cps;
    }
  }
  return s;
}

}  // namespace

figure svg_event_timeline(std::span<const event_mark> events, double t_lo, double t_hi, int width) {
  figure fig;
  const double W = std::max(300, width);
  const double MR = 14, row_h = 18;

  std::set<std::string> services_set;
  std::map<std::string, std::size_t> kind_count;
  double e_lo = inf_v, e_hi = -inf_v;
  std::size_t untimed = 0;
  for (const auto& e : events) {
    services_set.insert(e.service);
    ++kind_count[e.kind];
    if (std::isfinite(e.t)) {
      e_lo = std::min(e_lo, e.t);
      e_hi = std::max(e_hi, e.t);
    } else {
      ++untimed;
    }
  }
  if (!std::isfinite(t_lo) || (std::isfinite(e_lo) && e_lo < t_lo)) t_lo = e_lo;
  if (!std::isfinite(t_hi) || (std::isfinite(e_hi) && e_hi > t_hi)) t_hi = e_hi;
  if (!std::isfinite(t_lo) || !std::isfinite(t_hi)) { t_lo = 0; t_hi = 1; }
  ticks xt = nice_ticks(t_lo, t_hi, 10, false);

  std::vector<std::string> services(services_set.begin(), services_set.end());
  std::vector<std::string> kinds;
  for (const auto& [k, c] : kind_count) kinds.push_back(k);
  std::stable_sort(kinds.begin(), kinds.end(), [](const std::string& a, const std::string& b) {
    return kind_rank(a) < kind_rank(b);
  });

  double lw = 0;
  std::vector<std::string> shown_names;
  for (const auto& s : services) {
    shown_names.push_back(shorten(s.empty() ? std::string("(no service)") : s, 26));
    lw = std::max(lw, text_width(shown_names.back()));
  }
  const double ML = std::max(60.0, lw + 16);
  const double PW = W - ML - MR;

  std::vector<legend_item> items;
  for (const auto& k : kinds)
    items.push_back({(k.empty() ? std::string("(no kind)") : k) + " (" + std::to_string(kind_count[k]) + ")",
                     {event_color(k), "", 1.5}, true});
  auto [legend_svg, legend_h] = legend(items, ML, W - MR, 24);
  const double MT = 24 + legend_h + 4;
  const double PH = std::max(1.0, static_cast<double>(services.size())) * row_h;
  const double H = MT + PH + 38;
  const axis_map X{ML, ML + PW, xt.lo, xt.hi};

  std::string& s = fig.svg;
  s += svg_open(W, H, "plot timeline", "Event timeline");
  s += " data-x=\"" + num_attr(ML) + " " + num_attr(ML + PW) + " " + num_attr(xt.lo) + " " + num_attr(xt.hi) + "\"";
  s += " data-y=\"" + num_attr(MT) + " " + num_attr(MT + PH) + " 0 1\" data-xl=\"t [s]\">";
  s += "<title>Event timeline</title>";
  s += "<text class=\"ttl\" x=\"8\" y=\"15\" font-size=\"13\" font-weight=\"600\">Event timeline (" +
       std::to_string(events.size()) + " events)</text>";
  s += legend_svg;
  {
    path_data g;
    for (double v : xt.values) {
      g.move(X(v), MT);
      g.line(X(v), MT + PH);
    }
    for (std::size_t r = 1; r < services.size(); ++r) {
      g.move(ML, MT + static_cast<double>(r) * row_h);
      g.line(ML + PW, MT + static_cast<double>(r) * row_h);
    }
    if (!g.empty()) s += "<path class=\"grid\" d=\"" + g.take() + "\" stroke=\"#e6e6e6\" stroke-width=\"1\"/>";
  }
  // Ticks per (service, kind); one per pixel column.
  std::map<std::string, std::size_t> row_of;
  for (std::size_t r = 0; r < services.size(); ++r) row_of[services[r]] = r;
  std::map<std::string, std::pair<path_data, std::set<std::int64_t>>> by_kind;
  for (const auto& e : events) {
    if (!std::isfinite(e.t)) continue;
    const double px = X(std::clamp(e.t, xt.lo, xt.hi));
    const double r = static_cast<double>(row_of[e.service]);
    auto& [pd, cols] = by_kind[e.kind];
    const std::int64_t key = static_cast<std::int64_t>(std::floor(px)) * 100000 + static_cast<std::int64_t>(r);
    if (!cols.insert(key).second) continue;
    pd.move(px, MT + r * row_h + 3);
    pd.line(px, MT + r * row_h + row_h - 3);
  }
  s += "<g stroke-width=\"1.5\">";
  for (const auto& k : kinds) {
    auto it = by_kind.find(k);
    if (it == by_kind.end()) continue;
    s += "<path d=\"" + it->second.first.take() + "\" stroke=\"" + event_color(k) + "\"><title>" + html_escape(k) +
         "</title></path>";
  }
  s += "</g>";
  s += "<rect x=\"" + n1(ML) + "\" y=\"" + n1(MT) + "\" width=\"" + n1(PW) + "\" height=\"" + n1(PH) +
       "\" fill=\"none\" stroke=\"#777\" stroke-width=\"1\"/>";
  s += "<g text-anchor=\"end\">";
  for (std::size_t r = 0; r < services.size(); ++r)
    s += "<text x=\"" + n1(ML - 6) + "\" y=\"" + n1(MT + static_cast<double>(r) * row_h + row_h / 2 + 3.5) + "\">" +
         html_escape(shown_names[r]) + "<title>" + html_escape(services[r]) + "</title></text>";
  s += "</g>";
  auto xl = tick_labels(xt);
  s += "<g text-anchor=\"middle\">";
  for (std::size_t i = 0; i < xt.values.size(); ++i)
    s += "<text x=\"" + n1(X(xt.values[i])) + "\" y=\"" + n1(MT + PH + 15) + "\">" + html_escape(xl[i]) + "</text>";
  s += "</g>";
  s += "<text x=\"" + n1(ML + PW / 2) + "\" y=\"" + n1(MT + PH + 31) + "\" text-anchor=\"middle\">t [s]</text>";
  s += "</svg>";
  if (untimed > 0) fig.note = std::to_string(untimed) + " event(s) without a finite time are listed but not drawn.";
  return fig;
}

}  // namespace armada::report
