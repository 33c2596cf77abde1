#include "svg.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <span>

namespace armada::report {

namespace svg {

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

double text_width(std::string_view s) {
  // Count code points, not bytes.
  std::size_t n = 0;
  for (unsigned char c : s)
    if ((c & 0xC0u) != 0x80u) ++n;
  return static_cast<double>(n) * char_w;
}

resolved_style resolve(const std::vector<line_style>& styles, std::size_t i) {
  resolved_style r;
  const line_style* s = i < styles.size() ? &styles[i] : nullptr;
  r.color = s && !s->color.empty() ? s->color : std::string(line_colors[i % line_colors.size()]);
  r.dash = s ? s->dash : std::string(dashes[(i / line_colors.size()) % dashes.size()]);
  r.width = s && s->width > 0 && std::isfinite(s->width) ? s->width : 1.3;
  return r;
}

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

std::string frame_head(const plot_area& a, const std::string& cls, const std::string& title, const std::string& attrs,
                       const std::string& legend_svg) {
  std::string s = svg_open(a.W, a.H, cls, title);
  s += " data-x=\"" + num_attr(a.ML) + " " + num_attr(a.ML + a.PW) + " " + num_attr(a.X.v0) + " " + num_attr(a.X.v1) + "\"";
  s += " data-y=\"" + num_attr(a.MT) + " " + num_attr(a.MT + a.PH) + " " + num_attr(a.Y.v0) + " " + num_attr(a.Y.v1) + "\"";
  s += attrs;
  s += ">";
  s += "<title>" + html_escape(title) + "</title>";
  s += "<text class=\"ttl\" x=\"8\" y=\"15\" font-size=\"13\" font-weight=\"600\">" + html_escape(title) + "</text>";
  s += legend_svg;
  return s;
}

std::string frame_grid(const plot_area& a, const std::vector<double>& xs, const std::vector<double>& ys,
                       const std::vector<double>& y_minor) {
  path_data g, gm;
  for (double v : ys) {
    g.move(a.ML, a.Y(v));
    g.line(a.ML + a.PW, a.Y(v));
  }
  for (double v : xs) {
    g.move(a.X(v), a.MT);
    g.line(a.X(v), a.MT + a.PH);
  }
  for (double v : y_minor) {
    gm.move(a.ML, a.Y(v));
    gm.line(a.ML + a.PW, a.Y(v));
  }
  std::string s;
  if (!gm.empty()) s += "<path class=\"minor\" d=\"" + gm.take() + "\" stroke=\"#f0f0f0\" stroke-width=\"1\"/>";
  if (!g.empty()) s += "<path class=\"grid\" d=\"" + g.take() + "\" stroke=\"#dedede\" stroke-width=\"1\"/>";
  return s;
}

std::string styled_path(const std::string& label, const resolved_style& st, std::string d) {
  std::string s = "<path class=\"s\" data-label=\"" + html_escape(label) + "\" stroke=\"" + safe_color(st.color) +
                  "\" stroke-width=\"" + n1(st.width) + "\"";
  if (!st.dash.empty()) s += " stroke-dasharray=\"" + safe_dash(st.dash) + "\"";
  s += " d=\"" + d + "\"/>";
  return s;
}

std::string frame_foot(const plot_area& a, bool have_points, const ticks& xt,
                       const std::vector<std::pair<double, std::string>>& ylabels, bool tick_marks,
                       const std::string& x_label, const std::string& y_label) {
  const double ML = a.ML, MT = a.MT, PW = a.PW, PH = a.PH;
  std::string s;
  if (!have_points)
    s += "<text x=\"" + n1(ML + PW / 2) + "\" y=\"" + n1(MT + PH / 2) +
         "\" text-anchor=\"middle\" fill=\"#888\">no finite samples</text>";
  s += "<rect x=\"" + n1(ML) + "\" y=\"" + n1(MT) + "\" width=\"" + n1(PW) + "\" height=\"" + n1(PH) +
       "\" fill=\"none\" stroke=\"#777\" stroke-width=\"1\"/>";
  if (tick_marks) {
    path_data tk;
    for (double v : xt.values) {
      tk.move(a.X(v), MT + PH);
      tk.line(a.X(v), MT + PH + 4);
    }
    for (const auto& [v, lab] : ylabels) {
      tk.move(ML - 4, a.Y(v));
      tk.line(ML, a.Y(v));
    }
    s += "<path d=\"" + tk.take() + "\" stroke=\"#777\" stroke-width=\"1\"/>";
  }
  const auto xl = tick_labels(xt);
  s += "<g text-anchor=\"middle\">";
  for (std::size_t i = 0; i < xt.values.size(); ++i)
    s += "<text x=\"" + n1(a.X(xt.values[i])) + "\" y=\"" + n1(MT + PH + 15) + "\">" + html_escape(xl[i]) + "</text>";
  s += "</g><g text-anchor=\"end\">";
  for (const auto& [v, lab] : ylabels)
    s += "<text x=\"" + n1(ML - 6) + "\" y=\"" + n1(a.Y(v) + 3.5) + "\">" + lab + "</text>";
  s += "</g>";
  s += "<text x=\"" + n1(ML + PW / 2) + "\" y=\"" + n1(MT + PH + 31) + "\" text-anchor=\"middle\">" +
       html_escape(x_label) + "</text>";
  s += "<text transform=\"translate(13 " + n1(MT + PH / 2) + ") rotate(-90)\" text-anchor=\"middle\">" +
       html_escape(y_label) + "</text>";
  s += "</svg>";
  return s;
}

}  // namespace svg

std::span<const std::string_view> palette() { return svg::okabe_ito; }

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

}  // namespace armada::report
