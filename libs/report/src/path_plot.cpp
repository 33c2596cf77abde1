// The path plot: paths in the plane with equal axis scaling, a robust view that clips a
// diverging path at the frame, start and end markers.
#include <algorithm>
#include <cmath>

#include "svg.hpp"

namespace armada::report {

using namespace svg;

namespace {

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
/// What a path plot shows: the data's extent (limited to the robust box when a path runs far
/// out), whether there are points, whether the view was limited, the non-finite points.
struct path_view {
  double xlo = inf_v, xhi = -inf_v, ylo = inf_v, yhi = -inf_v;
  bool have_points = false, clipped = false;
  std::size_t non_finite = 0;
};

/// The far fences (quartiles ± 3 IQR) of `v` (reordered).
std::pair<double, double> fences(std::vector<double>& v) {
  if (v.empty()) return {-inf_v, inf_v};
  const std::size_t n = v.size();
  const auto k1 = static_cast<std::ptrdiff_t>((n - 1) / 4), k3 = static_cast<std::ptrdiff_t>(3 * (n - 1) / 4);
  std::nth_element(v.begin(), v.begin() + k1, v.end());
  const double q1 = v[static_cast<std::size_t>(k1)];
  std::nth_element(v.begin(), v.begin() + k3, v.end());
  const double q3 = v[static_cast<std::size_t>(k3)];
  return {q1 - 3 * (q3 - q1), q3 + 3 * (q3 - q1)};
}

/// Full extent, and a robust one: the union over paths of each path's 2 %–98 % quantile box,
/// cut to the far fences of all points pooled, plus each path's start. A diverged follower
/// can be far larger than everything else; then the view is limited to the robust box and
/// lines are clipped at its edge.
path_view view_of(const path_plot& p) {
  path_view v;
  double rxlo = inf_v, rxhi = -inf_v, rylo = inf_v, ryhi = -inf_v;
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
        ++v.non_finite;
      }
    }
    all_x.insert(all_x.end(), xs.begin(), xs.end());
    all_y.insert(all_y.end(), ys.begin(), ys.end());
    pxs.push_back(std::move(xs));
    pys.push_back(std::move(ys));
  }
  const auto [fxlo, fxhi] = fences(all_x);
  const auto [fylo, fyhi] = fences(all_y);
  for (std::size_t k = 0; k < pxs.size(); ++k) {
    auto& xs = pxs[k];
    auto& ys = pys[k];
    if (xs.empty()) continue;
    const double start_x = xs.front(), start_y = ys.front();
    auto [qx0, qx1, fx0, fx1] = quantile_box(xs);
    auto [qy0, qy1, fy0, fy1] = quantile_box(ys);
    v.xlo = std::min(v.xlo, fx0);
    v.xhi = std::max(v.xhi, fx1);
    v.ylo = std::min(v.ylo, fy0);
    v.yhi = std::max(v.yhi, fy1);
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
  v.have_points = v.xhi >= v.xlo;
  if (!v.have_points) {
    v.xlo = 0;
    v.xhi = 1;
    v.ylo = 0;
    v.yhi = 1;
    return v;
  }
  const double rsize = std::max({rxhi - rxlo, ryhi - rylo, 1e-9 * std::max(std::fabs(rxlo), std::fabs(rylo))});
  if (v.xhi - v.xlo > 3 * rsize || v.yhi - v.ylo > 3 * rsize) {
    const double pad = 0.1 * rsize;
    v.xlo = std::max(v.xlo, rxlo - pad);
    v.xhi = std::min(v.xhi, rxhi + pad);
    v.ylo = std::max(v.ylo, rylo - pad);
    v.yhi = std::min(v.yhi, ryhi + pad);
    v.clipped = true;
  }
  return v;
}

/// Equal scaling: the axes' value ranges and ticks for a plot area of width W - ML - MR and
/// height PH that fits the data box (bx, by), the shorter side widened to fill the area; the
/// left margin ML fits the widest y label.
struct equal_axes {
  double ML = 56, ax0 = 0, ax1 = 1, ay0 = 0, ay1 = 1;
  ticks xt, yt;
  std::vector<std::string> ylab;
};

equal_axes equal_scale(const ticks& bx, const ticks& by, double W, double MR, double PH) {
  equal_axes e;
  for (int pass = 0; pass < 2; ++pass) {
    const double PW = W - e.ML - MR;
    double sc = std::min(PW / (bx.hi - bx.lo), PH / (by.hi - by.lo));
    if (!(sc > 0) || !std::isfinite(sc)) sc = 1;
    const double cx = bx.lo / 2 + bx.hi / 2, cy = by.lo / 2 + by.hi / 2;
    e.ax0 = cx - PW / (2 * sc);
    e.ax1 = cx + PW / (2 * sc);
    e.ay0 = cy - PH / (2 * sc);
    e.ay1 = cy + PH / (2 * sc);
    // One tick step for both axes (equal scaling deserves equal spacing).
    e.xt = nice_ticks(e.ax0, e.ax1, std::max(3, static_cast<int>(PW / 80)), false);
    e.yt.lo = e.ay0;
    e.yt.hi = e.ay1;
    e.yt.step = e.xt.step;
    e.yt.values.clear();
    for (double k = std::ceil(e.ay0 / e.xt.step - 1e-9); k * e.xt.step <= e.ay1 + e.xt.step * 1e-9 && e.yt.values.size() < 200;
         k += 1) {
      double v = k * e.xt.step;
      e.yt.values.push_back(std::fabs(v) < e.xt.step * 1e-9 ? 0.0 : v);
    }
    e.ylab = tick_labels(e.yt);
    double lw = 0;
    for (const auto& l : e.ylab) lw = std::max(lw, text_width(l));
    double need = std::max(46.0, 22 + lw + 8);
    if (std::fabs(need - e.ML) < 1) break;
    e.ML = need;
  }
  return e;
}

/// The paths (clipped at the frame where they leave it), their start and end markers, and
/// the labels of the paths that leave the view.
struct drawn_paths {
  std::string lines, markers;
  std::vector<std::string> leaving;
};

drawn_paths draw_paths(const path_plot& p, const plot_area& a) {
  drawn_paths out;
  for (std::size_t k = 0; k < p.paths.size(); ++k) {
    const auto& src = p.paths[k];
    const std::size_t n = std::min(src.t.size(), src.y.size());
    std::vector<double> px(n), py(n);
    std::size_t outside = 0;
    for (std::size_t i = 0; i < n; ++i) {
      bool ok = std::isfinite(src.t[i]) && std::isfinite(src.y[i]);
      px[i] = ok ? std::clamp(a.X(src.t[i]), -1e12, 1e12) : std::numeric_limits<double>::quiet_NaN();
      py[i] = ok ? std::clamp(a.Y(src.y[i]), -1e12, 1e12) : std::numeric_limits<double>::quiet_NaN();
      if (ok && (px[i] < a.ML - 0.5 || px[i] > a.ML + a.PW + 0.5 || py[i] < a.MT - 0.5 || py[i] > a.MT + a.PH + 0.5)) ++outside;
    }
    if (outside > 0) {
      clip_to_box(px, py, a.ML, a.ML + a.PW, a.MT, a.MT + a.PH);
      out.leaving.push_back(src.label);
    }
    polyline pl = simplify_path(px, py, 0.3, 8000);
    const resolved_style st = resolve(p.styles, k);
    const std::string col = safe_color(st.color);
    out.lines += styled_path(src.label, st, polyline_d(pl, [](double x, double y) { return std::pair{x, y}; }));
    if (pl.size() > 0) {
      out.markers += "<circle cx=\"" + n1(pl.x.front()) + "\" cy=\"" + n1(pl.y.front()) + "\" r=\"3.5\" fill=\"#fff\" stroke=\"" +
                     col + "\" stroke-width=\"1.5\"><title>" + html_escape(src.label) + " start</title></circle>";
      out.markers += "<circle cx=\"" + n1(pl.x.back()) + "\" cy=\"" + n1(pl.y.back()) + "\" r=\"3\" fill=\"" + col +
                     "\"><title>" + html_escape(src.label) + " end</title></circle>";
    }
  }
  return out;
}

}  // namespace

figure svg_path_plot(const path_plot& p) {
  figure fig;
  const double W = std::max(200, p.width);
  const double PH = std::max(80, p.plot_height);
  const double MR = 14;
  const path_view v = view_of(p);
  const equal_axes e = equal_scale(nice_ticks(v.xlo, v.xhi, 6, true), nice_ticks(v.ylo, v.yhi, 6, true), W, MR, PH);
  const double ML = e.ML, PW = W - ML - MR;

  std::vector<legend_item> items;
  for (std::size_t k = 0; k < p.paths.size(); ++k) items.push_back({p.paths[k].label, resolve(p.styles, k), false});
  auto [legend_svg, legend_h] = legend(items, ML, W - MR, 24);
  const double MT = 24 + legend_h + 4;
  const plot_area a{W, MT + PH + 38, ML, MT, PW, PH, {ML, ML + PW, e.ax0, e.ax1}, {MT + PH, MT, e.ay0, e.ay1}};

  std::string& s = fig.svg;
  s += frame_head(a, "plot xy", p.title,
                  " data-xl=\"" + html_escape(p.x_label) + "\" data-yl=\"" + html_escape(p.y_label) + "\" data-xy=\"1\"", legend_svg);
  s += frame_grid(a, e.xt.values, e.yt.values);
  const drawn_paths drawn = draw_paths(p, a);
  s += "<g fill=\"none\" stroke-linejoin=\"round\" stroke-linecap=\"round\">";
  s += drawn.lines;
  s += "</g>";
  s += drawn.markers;
  std::vector<std::pair<double, std::string>> ylabels;
  for (std::size_t i = 0; i < e.yt.values.size(); ++i) ylabels.emplace_back(e.yt.values[i], html_escape(e.ylab[i]));
  s += frame_foot(a, v.have_points, e.xt, ylabels, false, p.x_label, p.y_label);
  fig.note = "Equal axis scaling; \xE2\x97\x8B start, \xE2\x97\x8F end of what is in view.";
  if (v.clipped && !drawn.leaving.empty()) {
    std::string who;
    for (std::size_t i = 0; i < drawn.leaving.size(); ++i) who += (i ? ", " : "") + drawn.leaving[i];
    fig.note += " The view is limited to the bulk of the data; " + who + " leave" + (drawn.leaving.size() == 1 ? "s" : "") +
                " it and " + (drawn.leaving.size() == 1 ? "is" : "are") + " clipped at the frame.";
  }
  if (v.non_finite > 0) fig.note += " " + std::to_string(v.non_finite) + " non-finite point(s) left as gaps.";
  return fig;
}

}  // namespace armada::report
