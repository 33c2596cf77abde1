// The time plot: lines over time (linear or log10 y), event markers, a caption note.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "svg.hpp"

namespace armada::report {

using namespace svg;

namespace {

/// The y axis of a time plot: its range (axis units: log10 for a log plot), labels at
/// values (markup), grid lines, minor lines, and the widest label.
struct y_axis {
  double y0 = 0, y1 = 1;
  std::vector<std::pair<double, std::string>> labels;
  std::vector<double> grid, minor;
  double label_w = 0;
};

y_axis log_y_axis(double floor, double y_hi, bool have_points) {
  y_axis a;
  log_ticks lt = nice_log_ticks(floor, have_points ? std::pow(10.0, y_hi) : 1.0);
  a.y0 = lt.lo_exp;
  a.y1 = lt.hi_exp;
  for (int e : lt.major) {
    a.labels.emplace_back(e, log_label(1, e));
    a.label_w = std::max(a.label_w, log_label_width(1, e));
    a.grid.push_back(e);
  }
  const bool label_minor = lt.hi_exp - lt.lo_exp <= 2;
  for (double m : lt.minor) {
    double e = std::log10(m);
    a.minor.push_back(e);
    if (label_minor) {
      int mant = static_cast<int>(std::lround(m / std::pow(10.0, std::floor(e + 1e-9))));
      if (mant == 2 || mant == 5) {
        int ex = static_cast<int>(std::floor(e + 1e-9));
        a.labels.emplace_back(e, log_label(mant, ex));
        a.label_w = std::max(a.label_w, log_label_width(mant, ex));
      }
    }
  }
  return a;
}

y_axis linear_y_axis(double y_lo, double y_hi, bool have_points) {
  y_axis a;
  ticks yt = nice_ticks(have_points ? y_lo : 0, have_points ? y_hi : 1, 5, true);
  a.y0 = yt.lo;
  a.y1 = yt.hi;
  auto labels = tick_labels(yt);
  for (std::size_t i = 0; i < yt.values.size(); ++i) {
    a.labels.emplace_back(yt.values[i], html_escape(labels[i]));
    a.label_w = std::max(a.label_w, text_width(labels[i]));
    a.grid.push_back(yt.values[i]);
  }
  return a;
}

/// The plot's y values: log10 of the clamped values for a log plot (counting what was
/// clamped in `totals`), else counting the non-finite ones in `non_finite`.
std::vector<std::vector<double>> y_values(const time_plot& p, log_clamped& totals, std::size_t& non_finite) {
  std::vector<std::vector<double>> ys(p.lines.size());
  if (!p.log_y) {
    for (const auto& l : p.lines)
      for (double v : l.y)
        if (!std::isfinite(v)) ++non_finite;
    return ys;
  }
  std::vector<double> all;
  for (const auto& l : p.lines) all.insert(all.end(), l.y.begin(), l.y.end());
  totals.floor = log_floor(all);
  for (std::size_t k = 0; k < p.lines.size(); ++k) {
    log_clamped c = clamp_for_log(p.lines[k].y, totals.floor);
    totals.non_positive += c.non_positive;
    totals.below_floor += c.below_floor;
    totals.non_finite += c.non_finite;
    for (double& v : c.y) v = std::isfinite(v) ? std::log10(v) : v;
    ys[k] = std::move(c.y);
  }
  return ys;
}

/// Event markers: one path per kind, at most one marker per pixel column and kind. Kinds with
/// few markers get full-height lines; frequent kinds (e.g. deadline misses) a short rug along
/// the top edge, so that they do not hide the data.
std::string event_markers(const time_plot& p, const plot_area& a) {
  std::map<std::string, std::vector<double>> by_kind;
  std::map<std::string, std::set<std::int64_t>> cols;
  for (const auto& e : p.events) {
    if (!std::isfinite(e.t) || e.t < a.X.v0 || e.t > a.X.v1) continue;
    double px = a.X(e.t);
    if (!cols[e.kind].insert(static_cast<std::int64_t>(std::floor(px))).second) continue;
    by_kind[e.kind].push_back(px);
  }
  if (by_kind.empty()) return {};
  std::string s = "<g class=\"events\" stroke-width=\"1\">";
  for (const auto& [kind, xs] : by_kind) {
    const bool rug = xs.size() > max_full_markers;
    path_data pd;
    for (double px : xs) {
      pd.move(px, a.MT);
      pd.line(px, rug ? a.MT + 7 : a.MT + a.PH);
    }
    s += "<path d=\"" + pd.take() + "\" stroke=\"" + event_color(kind) + "\" opacity=\"" + (rug ? "0.9" : "0.5") +
         "\"><title>" + html_escape(kind) + " (" + std::to_string(xs.size()) + ")</title></path>";
  }
  s += "</g>";
  return s;
}

/// The caption note: what was clamped, left as gaps or ignored.
std::string time_plot_note(const time_plot& p, const log_clamped& totals, std::size_t non_finite, std::size_t cut) {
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
  return note;
}

}  // namespace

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
  log_clamped totals;
  totals.floor = 1e-3;
  const std::vector<std::vector<double>> ys = y_values(p, totals, non_finite);
  auto y_of = [&](std::size_t k) -> std::span<const double> {
    return p.log_y ? std::span<const double>(ys[k]) : std::span<const double>(p.lines[k].y);
  };

  // y range and ticks; the left margin depends on the widest label, the bucket count on the
  // plot width. Decimate at the width for a first margin guess, then lay out.
  const double PW_guess = W - 56 - MR;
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
  const y_axis ya = p.log_y ? log_y_axis(totals.floor, y_hi, have_points) : linear_y_axis(y_lo, y_hi, have_points);
  const double ML = std::max(46.0, 22 + ya.label_w + 8);
  const double PW = W - ML - MR;

  // Title, legend.
  std::vector<legend_item> items;
  for (std::size_t k = 0; k < p.lines.size(); ++k) items.push_back({p.lines[k].label, resolve(p.styles, k), false});
  auto [legend_svg, legend_h] = legend(items, ML, W - MR, 24);
  const double MT = 24 + legend_h + 4;
  const plot_area a{W, MT + PH + 38, ML, MT, PW, PH, {ML, ML + PW, x0, x1}, {MT + PH, MT, ya.y0, ya.y1}};

  std::string& s = fig.svg;
  s.reserve(4096 + 12 * budget * p.lines.size());
  s += frame_head(a, std::string("plot tp") + (p.log_y ? " log" : ""), p.title,
                  " data-xl=\"" + html_escape(p.x_label) + "\"" + (p.log_y ? " data-log=\"1\"" : ""), legend_svg);
  s += frame_grid(a, xt.values, ya.grid, ya.minor);
  s += event_markers(p, a);
  s += "<g fill=\"none\" stroke-linejoin=\"round\" stroke-linecap=\"round\">";
  for (std::size_t k = 0; k < lines.size(); ++k)
    s += styled_path(p.lines[k].label, resolve(p.styles, k),
                     polyline_d(lines[k], [&a](double x, double y) { return std::pair{a.X(x), a.Y(y)}; }));
  s += "</g>";
  s += frame_foot(a, have_points, xt, ya.labels, true, p.x_label, p.y_label);
  fig.note = time_plot_note(p, totals, non_finite, cut);
  return fig;
}

}  // namespace armada::report
