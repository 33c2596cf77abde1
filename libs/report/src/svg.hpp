// Internal to armada_report: the SVG vocabulary every chart shares (coordinates in tenths,
// compact path data, styles, the legend, the frame of a plot: head, grid, styled lines,
// ticks and axis titles).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "armada/report/report.hpp"

namespace armada::report::svg {

inline constexpr double inf_v = std::numeric_limits<double>::infinity();
inline constexpr double char_w = 6.3;  // average glyph width at font-size 11 (layout estimate)
inline constexpr std::size_t max_full_markers = 40;  // per kind and plot; more become a rug at the top
inline constexpr std::string_view font = "system-ui,-apple-system,'Segoe UI',Roboto,'Helvetica Neue',Arial,sans-serif";

inline constexpr std::array<std::string_view, 8> okabe_ito{"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                                    "#E69F00", "#56B4E9", "#F0E442", "#000000"};
// Palette order for many lines: the yellow is hard to see on white, so it comes last.
inline constexpr std::array<std::string_view, 7> line_colors{"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                                      "#E69F00", "#56B4E9", "#000000"};
inline constexpr std::array<std::string_view, 3> dashes{"", "6 3", "2 2"};

/// A coordinate in tenths of a user unit (0 for non-finite, clamped to +-1e6).
std::int64_t q(double px);
/// Appends tenths `v` as a decimal ("12.3", "-4").
void put_tenths(std::string& s, std::int64_t v);
/// A coordinate as written: tenths.
std::string n1(double px);
/// Full precision for data-* attributes read by the hover script.
std::string num_attr(double v);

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

/// Layout estimate of a label's width (code points x char_w).
double text_width(std::string_view s);

struct resolved_style {
  std::string color, dash;
  double width = 1.3;
};
/// Line i's style: given, or the palette's (colours, then dashes).
resolved_style resolve(const std::vector<line_style>& styles, std::size_t i);
/// Only #rrggbb / #rgb / plain colour names reach the SVG (escaping would not make a bad value
/// valid, and the hover script copies it into a style).
std::string safe_color(const std::string& c);
std::string safe_dash(const std::string& d);

struct legend_item {
  std::string label;
  resolved_style style;
  bool marker_only = false;
};
/// Lays the legend out in rows between x0 and x1 starting at y; returns the SVG and the height.
std::pair<std::string, double> legend(const std::vector<legend_item>& items, double x0, double x1, double y);

/// "<svg ..." without its closing ">" (the caller adds data-* attributes).
std::string svg_open(double w, double h, const std::string& cls, const std::string& title);

/// Superscript exponent label "10^e" (or "m×10^e").
std::string log_label(int mant, int e);
double log_label_width(int mant, int e);

struct axis_map {
  double px0, px1, v0, v1;  // pixel range and value range (px0 ↔ v0)
  double operator()(double v) const { return px0 + (v - v0) / (v1 - v0) * (px1 - px0); }
};

/// The plot area of a chart: the whole size, the margins, and the maps from values to pixels.
struct plot_area {
  double W, H, ML, MT, PW, PH;
  axis_map X, Y;
};

/// The chart's head: <svg> with the axes' data-* attributes (plus `attrs`, e.g.
/// ` data-xl="..."`), its title and its legend.
std::string frame_head(const plot_area& a, const std::string& cls, const std::string& title, const std::string& attrs,
                       const std::string& legend_svg);
/// The grid: minor horizontal lines (if any), then the major ones at `ys` and `xs`.
std::string frame_grid(const plot_area& a, const std::vector<double>& xs, const std::vector<double>& ys,
                       const std::vector<double>& y_minor = {});
/// One data line: class "s", its label, its style, path data `d`.
std::string styled_path(const std::string& label, const resolved_style& st, std::string d);
/// Path data of a polyline whose points `to_px` maps to pixels (a segment starts at each of pl.starts).
template <class F>
std::string polyline_d(const polyline& pl, F&& to_px) {
  path_data d;
  std::size_t next = 0;
  for (std::size_t i = 0; i < pl.size(); ++i) {
    const auto [px, py] = to_px(pl.x[i], pl.y[i]);
    if (next < pl.starts.size() && pl.starts[next] == i) {
      d.move(px, py);
      ++next;
    } else {
      d.line(px, py);
    }
  }
  return d.take();
}
/// The chart's foot: "no finite samples" when there are none, the frame, (with
/// `tick_marks`) the tick marks, the tick labels (x: `xt` escaped; y: value and markup),
/// the axis titles, </svg>.
std::string frame_foot(const plot_area& a, bool have_points, const ticks& xt,
                       const std::vector<std::pair<double, std::string>>& ylabels, bool tick_marks,
                       const std::string& x_label, const std::string& y_label);

}  // namespace armada::report::svg
