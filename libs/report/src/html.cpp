// The HTML page: header, facts, per-follower summary, path plot, events, per-follower plots, notes.
#include "armada/report/report.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <ostream>
#include <set>
#include <stdexcept>

namespace armada::report {

namespace {

constexpr std::size_t max_event_rows = 200;

constexpr std::string_view css = R"CSS(
:root{color-scheme:light}
*{box-sizing:border-box}
body{margin:0;background:#f6f6f4;color:#222;font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif}
header,main,footer{max-width:1340px;margin:0 auto;padding:0 16px}
header{padding-top:14px}
h1{font-size:1.55rem;margin:0 0 2px}
.sub{color:#555;margin:0 0 8px}
nav{font-size:.9rem;margin:6px 0 0}
nav a{margin-right:12px;color:#0b5394;text-decoration:none;white-space:nowrap}
nav a:hover{text-decoration:underline}
section{background:#fff;border:1px solid #e1e1dc;border-radius:6px;padding:10px 14px 14px;margin:14px 0}
h2{font-size:1.15rem;margin:2px 0 10px}
h3{font-size:1rem;margin:14px 0 6px}
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(min(100%,560px),1fr));gap:14px 18px}
figure{margin:0;min-width:0}
figure svg{display:block;width:100%;height:auto}
figure.xy svg{max-width:760px}
figure.timeline svg{max-width:1100px}
figcaption{font-size:.8rem;color:#555;margin-top:2px}
table{border-collapse:collapse;font-size:.86rem;margin:4px 0}
th,td{border-bottom:1px solid #e6e6e6;padding:3px 9px;text-align:left;vertical-align:top}
th{background:#f2f2ef;font-weight:600}
td.n,th.n{text-align:right;font-variant-numeric:tabular-nums}
td.txt{max-width:60ch;overflow-wrap:anywhere}
.scroll{max-height:440px;overflow:auto;border:1px solid #e6e6e6;display:inline-block;max-width:100%}
.scroll table{margin:0}
.sw{display:inline-block;width:10px;height:10px;margin-right:5px;vertical-align:-1px;border-radius:2px}
.muted{color:#666}
.warn{color:#9c2a00}
ul.notes li{margin:2px 0}
.tip{position:fixed;display:none;pointer-events:none;z-index:10;background:rgba(255,255,255,.96);border:1px solid #999;border-radius:4px;padding:4px 8px;font-size:12px;line-height:1.35;box-shadow:0 2px 8px rgba(0,0,0,.18);white-space:nowrap}
footer{color:#777;font-size:.8rem;padding-bottom:20px}
@media print{body{background:#fff}section{break-inside:avoid;border:none}.tip{display:none!important}nav{display:none}}
)CSS";

// Hover readout: time (or x/y) under the pointer and each line's value there, read back from
// the drawn path data. Purely additive: without JavaScript every plot is already drawn.
constexpr std::string_view script = R"JS(
(function () {
  'use strict';
  var NS = 'http://www.w3.org/2000/svg';
  var tip = document.createElement('div');
  tip.className = 'tip';
  tip.setAttribute('aria-hidden', 'true');
  document.body.appendChild(tip);
  function fmt(v) {
    if (!isFinite(v)) return '\u2014';
    var a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(3);
    return String(Number(v.toPrecision(4)));
  }
  function parse(d) {
    var tok = d.match(/[MmLlHhVv]|-?\d+(?:\.\d+)?/g) || [];
    var xs = [], ys = [], cmd = '', x = 0, y = 0, i = 0;
    while (i < tok.length) {
      var k = tok[i];
      if (/^[A-Za-z]$/.test(k)) { cmd = k; i++; continue; }
      var a = parseFloat(k);
      if (cmd === 'M' || cmd === 'L') { x = a; y = parseFloat(tok[i + 1]); i += 2; if (cmd === 'M') cmd = 'L'; }
      else if (cmd === 'm' || cmd === 'l') { x += a; y += parseFloat(tok[i + 1]); i += 2; if (cmd === 'm') cmd = 'l'; }
      else if (cmd === 'h') { x += a; i++; }
      else if (cmd === 'H') { x = a; i++; }
      else if (cmd === 'v') { y += a; i++; }
      else if (cmd === 'V') { y = a; i++; }
      else { i++; continue; }
      xs.push(x); ys.push(y);
    }
    return { x: xs, y: ys };
  }
  function lower(xs, v) {
    var lo = 0, hi = xs.length;
    while (lo < hi) { var m = (lo + hi) >> 1; if (xs[m] < v) lo = m + 1; else hi = m; }
    return lo;
  }
  function nums(s) { return (s || '').split(' ').map(Number); }
  function split(label) {
    var m = /^(.*?)\s*\[(.*)\]$/.exec(label);
    return m ? { name: m[1], unit: ' ' + m[2] } : { name: label, unit: '' };
  }
  function row(color, text) {
    var r = document.createElement('div');
    if (color) {
      var sw = document.createElement('span');
      sw.className = 'sw';
      sw.style.background = color;
      r.appendChild(sw);
    }
    r.appendChild(document.createTextNode(text));
    tip.appendChild(r);
  }
  function setup(svg) {
    var X = nums(svg.getAttribute('data-x')), Y = nums(svg.getAttribute('data-y'));
    if (X.length !== 4 || Y.length !== 4 || X.some(isNaN) || Y.some(isNaN)) return;
    if (X[1] === X[0] || Y[1] === Y[0]) return;
    var log = svg.getAttribute('data-log') === '1', xy = svg.getAttribute('data-xy') === '1';
    var xl = split(svg.getAttribute('data-xl') || 'x'), yl = split(svg.getAttribute('data-yl') || 'y');
    var cur = document.createElementNS(NS, 'line');
    cur.setAttribute('y1', String(Y[0]));
    cur.setAttribute('y2', String(Y[1]));
    cur.setAttribute('stroke', '#333');
    cur.setAttribute('stroke-width', '0.8');
    cur.setAttribute('stroke-dasharray', '3 3');
    cur.setAttribute('pointer-events', 'none');
    cur.style.display = 'none';
    svg.appendChild(cur);
    var series = null;
    function load() {
      series = [];
      var ps = svg.querySelectorAll('path.s');
      for (var i = 0; i < ps.length; i++) {
        var p = parse(ps[i].getAttribute('d') || '');
        series.push({ label: ps[i].getAttribute('data-label') || '', color: ps[i].getAttribute('stroke') || '#000', x: p.x, y: p.y });
      }
    }
    function val(py) {
      var v = Y[3] + (py - Y[0]) / (Y[1] - Y[0]) * (Y[2] - Y[3]);
      return log ? Math.pow(10, v) : v;
    }
    function off() { cur.style.display = 'none'; tip.style.display = 'none'; }
    svg.addEventListener('mouseleave', off);
    svg.addEventListener('mousemove', function (ev) {
      var m = svg.getScreenCTM();
      if (!m) return;
      var pt = new DOMPoint(ev.clientX, ev.clientY).matrixTransform(m.inverse());
      if (pt.x < X[0] || pt.x > X[1] || pt.y < Y[0] || pt.y > Y[1]) { off(); return; }
      if (!series) load();
      var t = X[2] + (pt.x - X[0]) / (X[1] - X[0]) * (X[3] - X[2]);
      while (tip.firstChild) tip.removeChild(tip.firstChild);
      if (xy) {
        row('', xl.name + ' = ' + fmt(t) + xl.unit);
        row('', yl.name + ' = ' + fmt(val(pt.y)) + yl.unit);
      } else {
        cur.setAttribute('x1', String(pt.x));
        cur.setAttribute('x2', String(pt.x));
        cur.style.display = '';
        row('', xl.name + ' = ' + fmt(t) + xl.unit);
        for (var k = 0; k < series.length; k++) {
          var s = series[k], lo = Infinity, hi = -Infinity;
          for (var j = lower(s.x, pt.x - 0.6); j < s.x.length && s.x[j] <= pt.x + 0.6; j++) {
            lo = Math.min(lo, s.y[j]);
            hi = Math.max(hi, s.y[j]);
          }
          if (lo === Infinity) {
            var b = lower(s.x, pt.x), best = -1;
            if (b < s.x.length && s.x[b] - pt.x < 3) best = b;
            if (b > 0 && pt.x - s.x[b - 1] < 3 && (best < 0 || pt.x - s.x[b - 1] < s.x[best] - pt.x)) best = b - 1;
            if (best >= 0) { lo = s.y[best]; hi = lo; }
          }
          var txt = s.label + ': ';
          if (lo === Infinity) txt += '\u2014';
          else if (hi - lo < 0.5) txt += fmt(val((lo + hi) / 2));
          else txt += fmt(val(hi)) + ' \u2026 ' + fmt(val(lo));
          row(s.color, txt);
        }
      }
      tip.style.display = 'block';
      var w = tip.offsetWidth, h = tip.offsetHeight;
      var left = ev.clientX + 14, top = ev.clientY + 14;
      if (left + w > window.innerWidth - 4) left = ev.clientX - w - 14;
      if (top + h > window.innerHeight - 4) top = ev.clientY - h - 14;
      tip.style.left = Math.max(0, left) + 'px';
      tip.style.top = Math.max(0, top) + 'px';
    });
  }
  var svgs = document.querySelectorAll('svg[data-x]');
  for (var i = 0; i < svgs.length; i++) {
    try { setup(svgs[i]); } catch (e) { /* the static plot stays as it is */ }
  }
})();
)JS";

std::string sub_digits(std::size_t n) {
  static constexpr std::string_view digits[] = {"\xE2\x82\x80", "\xE2\x82\x81", "\xE2\x82\x82", "\xE2\x82\x83",
                                                "\xE2\x82\x84", "\xE2\x82\x85", "\xE2\x82\x86", "\xE2\x82\x87",
                                                "\xE2\x82\x88", "\xE2\x82\x89"};
  std::string s = std::to_string(n), out;
  for (char c : s) out += digits[c - '0'];
  return out;
}

struct page {
  std::string body;
  std::vector<std::string> auto_notes;
  std::size_t svg_count = 0;
  void fig(const figure& f, const std::string& cls = {}) {
    body += cls.empty() ? "<figure>" : "<figure class=\"" + cls + "\">";
    body += f.svg;
    if (!f.note.empty()) body += "<figcaption>" + html_escape(f.note) + "</figcaption>";
    body += "</figure>\n";
    ++svg_count;
  }
};

// Time range over finite values of several time vectors.
void widen(double& lo, double& hi, const std::vector<double>& t) {
  for (double v : t)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
}

struct follower_stats {
  std::size_t samples = 0;
  double final_e = std::numeric_limits<double>::quiet_NaN();
  double max_e = std::numeric_limits<double>::quiet_NaN();
  double rms_tail = std::numeric_limits<double>::quiet_NaN();
  double min_sigma = std::numeric_limits<double>::quiet_NaN();
  double max_tau = std::numeric_limits<double>::quiet_NaN();
  double first_non_finite = std::numeric_limits<double>::quiet_NaN();
};

follower_stats stats_of(const follower_data& f) {
  follower_stats s;
  s.samples = f.t.size();
  const std::size_t ne = std::min(f.t.size(), f.e_norm.size());
  double t0 = std::numeric_limits<double>::infinity(), t1 = -t0;
  widen(t0, t1, f.t);
  const double tail_from = t1 - 0.1 * (t1 - t0);
  double sum = 0;
  std::size_t cnt = 0;
  for (std::size_t i = 0; i < ne; ++i) {
    double e = f.e_norm[i];
    if (!std::isfinite(e)) continue;
    s.final_e = e;
    s.max_e = std::isfinite(s.max_e) ? std::max(s.max_e, e) : e;
    if (std::isfinite(f.t[i]) && f.t[i] >= tail_from) {
      sum += e * e;
      ++cnt;
    }
  }
  if (cnt > 0) s.rms_tail = std::sqrt(sum / static_cast<double>(cnt));
  for (double v : f.sigma_min)
    if (std::isfinite(v)) s.min_sigma = std::isfinite(s.min_sigma) ? std::min(s.min_sigma, v) : v;
  for (const auto& j : f.tau)
    for (double v : j)
      if (std::isfinite(v)) s.max_tau = std::isfinite(s.max_tau) ? std::max(s.max_tau, std::fabs(v)) : std::fabs(v);
  auto scan = [&](const std::vector<double>& v) {
    const std::size_t n = std::min(v.size(), f.t.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(v[i])) {
        if (!std::isfinite(s.first_non_finite) || f.t[i] < s.first_non_finite) s.first_non_finite = f.t[i];
        return;
      }
    }
  };
  for (const auto* v : {&f.x1, &f.x2, &f.v1, &f.v2, &f.e_norm, &f.sigma_min}) scan(*v);
  for (const auto& j : f.tau) scan(j);
  return s;
}

void check_lengths(const follower_data& f, std::vector<std::string>& notes) {
  auto chk = [&](const std::vector<double>& v, const char* name, std::size_t want, const char* tname) {
    if (!v.empty() && v.size() != want)
      notes.push_back("Follower " + std::to_string(f.id) + ": " + name + " has " + std::to_string(v.size()) +
                      " samples but " + tname + " has " + std::to_string(want) + "; the longer one is cut.");
  };
  const std::size_t n = f.t.size();
  chk(f.x1, "x1", n, "t");
  chk(f.x2, "x2", n, "t");
  chk(f.xd1, "xd1", n, "t");
  chk(f.xd2, "xd2", n, "t");
  chk(f.v1, "v1", n, "t");
  chk(f.v2, "v2", n, "t");
  chk(f.vd1, "vd1", n, "t");
  chk(f.vd2, "vd2", n, "t");
  chk(f.e_norm, "e_norm", n, "t");
  if (f.t_sigma.empty()) chk(f.sigma_min, "sigma_min", n, "t");
  else chk(f.sigma_min, "sigma_min", f.t_sigma.size(), "t_sigma");
  for (std::size_t j = 0; j < f.tau.size(); ++j) {
    std::string name = "tau[" + std::to_string(j) + "]";
    chk(f.tau[j], name.c_str(), n, "t");
  }
  for (std::size_t k = 0; k < f.theta_hat.size(); ++k) {
    std::string name = "theta_hat[" + std::to_string(k) + "]";
    chk(f.theta_hat[k], name.c_str(), f.t_diag.size(), "t_diag");
  }
  if (!f.theta_error.empty()) chk(f.theta_error, "theta_error", f.t_diag.size(), "t_diag");
}

series make(const std::string& label, const std::vector<double>& t, const std::vector<double>& y) {
  return series{label, t, y};
}

void follower_section(page& pg, const follower_data& f, const std::vector<event_mark>& events) {
  const std::string fid = std::to_string(f.id);
  const std::string who = "Follower " + fid;
  pg.body += "<section id=\"f" + html_escape(fid) + "\"><h2>" + html_escape(who) + "</h2>\n<div class=\"grid\">\n";
  auto base = [&](const std::string& what, const std::string& ylab) {
    time_plot p;
    p.title = who + " \xC2\xB7 " + what;
    p.y_label = ylab;
    p.events = events;
    return p;
  };
  bool any = false;
  auto emit = [&](time_plot& p) {
    std::erase_if(p.lines, [](const series& s) { return s.y.empty() || s.t.empty(); });
    if (p.lines.empty()) return;
    pg.fig(svg_time_plot(p));
    any = true;
  };
  // Colours: component 1 blue (actual solid, desired dashed sky), component 2 vermillion/orange.
  const std::vector<line_style> pair_styles{{"#0072B2", "", 1.4}, {"#56B4E9", "6 3", 1.6},
                                            {"#D55E00", "", 1.4}, {"#E69F00", "6 3", 1.6}};
  {
    time_plot p = base("position", "position [m]");
    p.lines = {make("x\xE2\x82\x81", f.t, f.x1), make("x\xE2\x82\x81 desired", f.t, f.xd1),
               make("x\xE2\x82\x82", f.t, f.x2), make("x\xE2\x82\x82 desired", f.t, f.xd2)};
    std::vector<line_style> st;
    for (std::size_t k = 0; k < p.lines.size(); ++k)
      if (!p.lines[k].y.empty() && !p.lines[k].t.empty()) st.push_back(pair_styles[k]);
    p.styles = st;
    emit(p);
  }
  {
    time_plot p = base("velocity", "velocity [m/s]");
    p.lines = {make("v\xE2\x82\x81", f.t, f.v1), make("v\xE2\x82\x81 desired", f.t, f.vd1),
               make("v\xE2\x82\x82", f.t, f.v2), make("v\xE2\x82\x82 desired", f.t, f.vd2)};
    std::vector<line_style> st;
    for (std::size_t k = 0; k < p.lines.size(); ++k)
      if (!p.lines[k].y.empty() && !p.lines[k].t.empty()) st.push_back(pair_styles[k]);
    p.styles = st;
    emit(p);
  }
  {
    time_plot p = base("tracking error", "|x\xE1\xB5\xA2 \xE2\x88\x92 x_d| [m]");
    p.log_y = true;
    p.lines = {make("|e|", f.t, f.e_norm)};
    p.styles = {{"#0072B2", "", 1.3}};
    emit(p);
  }
  if (f.estimates_theta()) {
    time_plot p = base("parameter estimates \xCE\x98\xCC\x82", "\xCE\x98\xCC\x82 (mixed units)");
    for (std::size_t k = 0; k < f.theta_hat.size(); ++k)
      p.lines.push_back(make("\xCE\x98\xCC\x82" + sub_digits(k + 1), f.t_diag, f.theta_hat[k]));
    emit(p);
  } else if (!f.theta_hat.empty()) {  // another law's own parameters, by their names
    time_plot p = base("estimated parameters (law " + f.law + ")", "parameters (the law's units)");
    for (std::size_t k = 0; k < f.theta_hat.size(); ++k)
      p.lines.push_back(make(k < f.parameter_names.size() ? f.parameter_names[k] : "parameter " + std::to_string(k + 1), f.t_diag,
                             f.theta_hat[k]));
    emit(p);
  }
  if (!f.theta_error.empty()) {  // where the true parameters are known (the recording's scenario)
    time_plot p = base("parameter error", "|\xCE\x98\xCC\x82 \xE2\x88\x92 \xCE\x98| / |\xCE\x98|");
    p.lines = {make("relative error", f.t_diag, f.theta_error)};
    p.styles = {{"#D55E00", "", 1.3}};
    emit(p);
  }
  {
    time_plot p = base("joint torques", "\xCF\x84 [N\xC2\xB7m]");
    for (std::size_t j = 0; j < f.tau.size(); ++j) p.lines.push_back(make("\xCF\x84" + sub_digits(j + 1), f.t, f.tau[j]));
    emit(p);
  }
  {
    time_plot p = base("smallest singular value of J", "\xCF\x83_min(J) [m]");
    p.lines = {make("\xCF\x83_min", f.t_sigma.empty() ? f.t : f.t_sigma, f.sigma_min)};
    p.styles = {{"#009E73", "", 1.3}};
    emit(p);
  }
  pg.body += "</div>\n";
  if (!any) pg.body += "<p class=\"muted\">No samples recorded for this follower.</p>\n";
  pg.body += "</section>\n";
}

// Same order as the timeline legend: faults and errors first.
int kind_rank(const std::string& k) {
  static constexpr std::string_view known[] = {"fault_injected", "error", "deadline_missed", "liveliness_changed", "info"};
  for (std::size_t i = 0; i < std::size(known); ++i)
    if (k == known[i]) return static_cast<int>(i);
  return static_cast<int>(std::size(known));
}

void events_section(page& pg, const report_data& d, double t_lo, double t_hi) {
  pg.body += "<section id=\"events\"><h2>Events</h2>\n";
  if (d.events.empty()) {
    pg.body += "<p class=\"muted\">No events recorded.</p></section>\n";
    return;
  }
  pg.fig(svg_event_timeline(d.events, t_lo, t_hi), "timeline");

  // Counts per service and kind.
  std::set<std::string> kinds_set;
  std::map<std::string, std::map<std::string, std::size_t>> counts;
  for (const auto& e : d.events) {
    kinds_set.insert(e.kind);
    ++counts[e.service][e.kind];
  }
  std::vector<std::string> kinds(kinds_set.begin(), kinds_set.end());
  std::stable_sort(kinds.begin(), kinds.end(), [](const std::string& a, const std::string& c) {
    return kind_rank(a) < kind_rank(c);
  });
  std::string& b = pg.body;
  b += "<h3>Counts</h3><div class=\"scroll\"><table><thead><tr><th>service</th>";
  for (const auto& k : kinds)
    b += "<th class=\"n\"><span class=\"sw\" style=\"background:" + event_color(k) + "\"></span>" + html_escape(k) + "</th>";
  b += "<th class=\"n\">total</th></tr></thead><tbody>\n";
  std::map<std::string, std::size_t> col_tot;
  for (const auto& [svc, byk] : counts) {
    b += "<tr><td>" + html_escape(svc) + "</td>";
    std::size_t tot = 0;
    for (const auto& k : kinds) {
      auto it = byk.find(k);
      std::size_t c = it == byk.end() ? 0 : it->second;
      tot += c;
      col_tot[k] += c;
      b += "<td class=\"n\">" + (c ? std::to_string(c) : std::string("<span class=\"muted\">0</span>")) + "</td>";
    }
    b += "<td class=\"n\">" + std::to_string(tot) + "</td></tr>\n";
  }
  b += "<tr><th>all</th>";
  for (const auto& k : kinds) b += "<th class=\"n\">" + std::to_string(col_tot[k]) + "</th>";
  b += "<th class=\"n\">" + std::to_string(d.events.size()) + "</th></tr></tbody></table></div>\n";

  // The first events by time.
  std::vector<std::size_t> order(d.events.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) {
    double ta = d.events[a].t, tc = d.events[c].t;
    bool fa = std::isfinite(ta), fc = std::isfinite(tc);
    if (fa != fc) return fa;
    return fa && ta < tc;
  });
  const std::size_t shown = std::min(order.size(), max_event_rows);
  b += "<h3>First " + std::to_string(shown) + " of " + std::to_string(order.size()) +
       " events by time</h3><div class=\"scroll\"><table><thead><tr><th class=\"n\">#</th><th class=\"n\">t [s]</th>"
       "<th>service</th><th>kind</th><th>text</th></tr></thead><tbody>\n";
  for (std::size_t r = 0; r < shown; ++r) {
    const auto& e = d.events[order[r]];
    b += "<tr><td class=\"n\">" + std::to_string(r + 1) + "</td><td class=\"n\">" + format_value(e.t, 6) + "</td><td>" +
         html_escape(e.service) + "</td><td><span class=\"sw\" style=\"background:" + event_color(e.kind) + "\"></span>" +
         html_escape(e.kind) + "</td><td class=\"txt\">" + html_escape(e.text) + "</td></tr>\n";
  }
  b += "</tbody></table></div>\n";
  if (order.size() > shown)
    b += "<p class=\"muted\">" + std::to_string(order.size() - shown) + " later events are counted above but not listed.</p>\n";
  b += "</section>\n";
}

std::string td_num(double v) { return "<td class=\"n\">" + format_value(v, 4) + "</td>"; }

}  // namespace

void write_html(const report_data& d, std::ostream& out) {
  page pg;
  std::string& b = pg.body;

  // Overall time range (for the event timeline).
  double t_lo = std::numeric_limits<double>::infinity(), t_hi = -t_lo;
  widen(t_lo, t_hi, d.leader_t);
  for (const auto& f : d.followers) {
    widen(t_lo, t_hi, f.t);
    widen(t_lo, t_hi, f.t_diag);
  }
  if (!(t_hi >= t_lo)) {
    t_lo = std::numeric_limits<double>::quiet_NaN();
    t_hi = t_lo;
  }

  const std::string title = d.title.empty() ? std::string("armada report") : d.title;
  b += "<header><h1>" + html_escape(title) + "</h1>\n";
  if (!d.subtitle.empty()) b += "<p class=\"sub\">" + html_escape(d.subtitle) + "</p>\n";
  b += "<nav><a href=\"#overview\">Overview</a><a href=\"#paths\">Paths</a><a href=\"#events\">Events</a>";
  for (const auto& f : d.followers) {
    const std::string id = std::to_string(f.id);
    b += "<a href=\"#f" + id + "\">Follower " + id + "</a>";
  }
  b += "<a href=\"#notes\">Notes</a></nav></header>\n<main>\n";

  // Overview: facts and per-follower summary.
  b += "<section id=\"overview\"><h2>Overview</h2>\n";
  if (!d.facts.empty()) {
    b += "<table class=\"facts\"><tbody>\n";
    for (const auto& [k, v] : d.facts) b += "<tr><th>" + html_escape(k) + "</th><td>" + html_escape(v) + "</td></tr>\n";
    b += "</tbody></table>\n";
  }
  if (!d.followers.empty()) {
    b += "<h3>Followers</h3><div class=\"scroll\"><table><thead><tr><th>follower</th><th class=\"n\">samples</th>"
         "<th class=\"n\">final |e| [m]</th><th class=\"n\">max |e| [m]</th><th class=\"n\">RMS |e|, last 10 % [m]</th>"
         "<th class=\"n\">min \xCF\x83_min(J)</th><th class=\"n\">max |\xCF\x84| [N\xC2\xB7m]</th>"
         "<th class=\"n\">first non-finite sample [s]</th></tr></thead><tbody>\n";
    for (const auto& f : d.followers) {
      follower_stats s = stats_of(f);
      const std::string id = std::to_string(f.id);
      b += "<tr><td><a href=\"#f" + id + "\">" + id + "</a></td><td class=\"n\">" + std::to_string(s.samples) + "</td>" +
           td_num(s.final_e) + td_num(s.max_e) + td_num(s.rms_tail) + td_num(s.min_sigma) + td_num(s.max_tau);
      if (std::isfinite(s.first_non_finite)) b += "<td class=\"n warn\">" + format_value(s.first_non_finite, 6) + "</td>";
      else b += "<td class=\"n muted\">none</td>";
      b += "</tr>\n";
      check_lengths(f, pg.auto_notes);
    }
    b += "</tbody></table></div>\n";
  }
  b += "<p class=\"muted\">Long series are drawn decimated to the minimum and maximum of every pixel column, "
       "so spikes stay visible. Vertical lines on the time plots mark events (colours as in the event "
       "timeline); a kind with more than 40 events in a plot is drawn as short ticks along its top edge "
       "instead. With JavaScript, hovering a plot shows the values under the pointer.</p>\n";
  b += "</section>\n";

  // End-effector paths.
  b += "<section id=\"paths\"><h2>End-effector paths</h2>\n";
  {
    path_plot pp;
    pp.title = "End-effector paths in the (x\xE2\x82\x81, x\xE2\x82\x82) plane";
    pp.x_label = "x\xE2\x82\x81 [m]";
    pp.y_label = "x\xE2\x82\x82 [m]";
    static constexpr std::string_view fcol[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9"};
    std::size_t k = 0;
    for (const auto& f : d.followers) {
      if (f.x1.empty() || f.x2.empty()) continue;
      pp.paths.push_back({"follower " + std::to_string(f.id), f.x1, f.x2});
      pp.styles.push_back({std::string(fcol[k % std::size(fcol)]), k >= std::size(fcol) ? "4 2" : "", 1.2});
      ++k;
    }
    // The leader last, so that its dashed line is drawn on top of the converged followers.
    if (!d.leader_x1.empty() && !d.leader_x2.empty()) {
      pp.paths.push_back({"leader", d.leader_x1, d.leader_x2});
      pp.styles.push_back({"#000000", "", 1.9});
    } else {
      for (const auto& f : d.followers)
        if (!f.xd1.empty() && !f.xd2.empty()) {
          pp.paths.push_back({"leader (desired of follower " + std::to_string(f.id) + ")", f.xd1, f.xd2});
          pp.styles.push_back({"#000000", "", 1.9});
          break;
        }
    }
    if (pp.paths.empty()) b += "<p class=\"muted\">No positions recorded.</p>\n";
    else pg.fig(svg_path_plot(pp), "xy");
  }
  b += "</section>\n";

  events_section(pg, d, t_lo, t_hi);
  for (const auto& f : d.followers) follower_section(pg, f, d.events);

  b += "<section id=\"notes\"><h2>Notes</h2>\n";
  if (d.notes.empty() && pg.auto_notes.empty()) b += "<p class=\"muted\">None.</p>\n";
  else {
    b += "<ul class=\"notes\">\n";
    for (const auto& n : d.notes) b += "<li>" + html_escape(n) + "</li>\n";
    for (const auto& n : pg.auto_notes) b += "<li class=\"muted\">" + html_escape(n) + "</li>\n";
    b += "</ul>\n";
  }
  b += "</section>\n</main>\n<footer>Written by armada_report; self-contained (inline CSS, SVG and script).</footer>\n";

  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
         "<link rel=\"icon\" href=\"data:,\">\n<title>"
      << html_escape(title) << "</title>\n<style>" << css << "</style>\n</head>\n<body>\n"
      << b << "<script>" << script << "</script>\n</body>\n</html>\n";
}

void write_html_file(const report_data& d, const std::string& path) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("armada_report: cannot open '" + path + "' for writing: " + std::strerror(errno));
  write_html(d, f);
  f.flush();
  if (!f) throw std::runtime_error("armada_report: writing '" + path + "' failed");
  f.close();
  if (f.fail()) throw std::runtime_error("armada_report: closing '" + path + "' failed");
}

}  // namespace armada::report
