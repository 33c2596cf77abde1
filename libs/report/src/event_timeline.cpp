// The event timeline: one row per service, a marker per event, coloured by kind.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "svg.hpp"

namespace armada::report {

using namespace svg;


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

