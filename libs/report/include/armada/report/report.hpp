#pragma once
// armada_report: one self-contained HTML page (inline CSS, inline SVG plots, a little optional
// inline JavaScript for a hover readout) from plain data. No external resources; the page shows
// every plot with JavaScript disabled. Standard library only.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace armada::report {

// ---------------------------------------------------------------------------------------------
// Input data
// ---------------------------------------------------------------------------------------------

struct series {
  std::string label;
  std::vector<double> t;  // seconds (or any x coordinate for path plots)
  std::vector<double> y;
};

/// kind e.g. "deadline_missed", "fault_injected", "liveliness_changed", "error", "info"
/// (any other string is accepted and gets its own colour).
struct event_mark {
  double t = 0;
  std::string service;
  std::string kind;
  std::string text;
};

struct follower_data {
  int id = 0;
  std::vector<double> t;                       // sample times [s]
  std::vector<double> x1, x2, xd1, xd2;        // actual and desired (leader) task-space position [m]
  std::vector<double> v1, v2, vd1, vd2;        // actual and desired task-space velocity [m/s]
  std::vector<double> e_norm;                  // |x_i - x_d| [m], plotted on a log scale
  std::vector<double> t_diag;                  // times of the diagnostics samples [s]
  std::vector<std::vector<double>> theta_hat;  // [component][sample], the law's parameters at t_diag
  std::string law;                             // its law's name ("paper", "pd", a plugin's; empty: not recorded)
  std::vector<std::string> parameter_names;    // theta_hat[k]'s names (empty: not recorded, taken as Theta_hat's)
  /// Whether the parameters are the paper's estimate Theta_hat (its names "theta_hat[k]",
  /// or none recorded, as before the names were sent).
  bool estimates_theta() const {
    for (std::size_t k = 0; k < parameter_names.size(); ++k)
      if (parameter_names[k] != "theta_hat[" + std::to_string(k) + "]") return false;
    return true;
  }
  std::vector<double> theta_error;             // |Theta_hat - Theta| / |Theta| at t_diag, where the true Theta is known (else empty)
  std::vector<std::vector<double>> tau;        // [joint][sample at t], torques [N m]
  std::vector<double> sigma_min;               // smallest singular value of J at t_sigma (or t)
  std::vector<double> t_sigma;                 // times of sigma_min [s]; empty: sigma_min is at t
};

struct report_data {
  std::string title;     // e.g. scenario name
  std::string subtitle;  // e.g. "lockstep over DDS, 60 s, seed 3, run 1234"
  std::vector<std::pair<std::string, std::string>> facts;  // key/value table at the top
  std::vector<double> leader_t, leader_x1, leader_x2;       // the leader's path
  std::vector<follower_data> followers;
  std::vector<event_mark> events;  // timeline + thin vertical markers on the time plots
  std::vector<std::string> notes;  // free text lines shown at the end (e.g. warnings)
};

/// Writes the whole page, in this order: title, facts, a per-follower summary table (final,
/// max and tail-RMS |e|, min σ_min, max |τ|, first non-finite sample); the end-effector paths
/// of all followers with the leader's in the (x1, x2) plane (equal axis scaling); the event
/// timeline, counts per service and kind, and the first 200 events by time; per follower six
/// time plots (position and velocity vs desired, |e| on log10, Θ̂, τ, σ_min(J)), each only if
/// it has data, with events as thin vertical markers; the notes. Vectors of unequal length are
/// cut to the shorter one (and a note says so). Never throws for odd data (NaN/Inf, empty
/// vectors, unsorted times); only the stream's own exceptions propagate.
void write_html(const report_data& d, std::ostream& out);
/// Same, into a file. Throws std::runtime_error naming the path if it cannot be written.
void write_html_file(const report_data& d, const std::string& path);

// ---------------------------------------------------------------------------------------------
// Building blocks (used by write_html; public for tests and for other pages)
// ---------------------------------------------------------------------------------------------

/// Escapes text for HTML/SVG text and attribute values: & < > " ' become entities; control
/// characters other than tab/LF/CR and invalid UTF-8 become U+FFFD.
std::string html_escape(std::string_view s);

/// A number for tables and captions: `significant` digits, "1.23e-05" style for very small or
/// large magnitudes, "—" (U+2014) for NaN/Inf.
std::string format_value(double v, int significant = 4);

/// Linear axis ticks: values k·step with step = 1, 2 or 5 × 10^n.
struct ticks {
  double lo = 0, hi = 1;       // axis range (expanded to multiples of step when asked)
  double step = 0.2;           // tick spacing
  std::vector<double> values;  // tick positions in [lo, hi], ascending; exact 0 where 0 is a tick
};
/// About `target` ticks for [lo, hi]. lo > hi is swapped; a degenerate range (lo == hi, or a
/// width below 1e-10 of the magnitude) is widened around its value; non-finite bounds fall
/// back to the finite one or to [0, 1]. With `expand`, lo/hi become the enclosing multiples of
/// step; otherwise the range is kept and only ticks inside it are listed.
ticks nice_ticks(double lo, double hi, int target = 6, bool expand = true);
/// Labels for the ticks of one axis, consistent across the axis: fixed notation with as many
/// decimals as the step needs, or "1.5e6" style when the magnitudes are ≥ 1e6 or the step
/// is below 1e-5. Never contains "nan"/"inf".
std::vector<std::string> tick_labels(const ticks& t);

/// Log10 axis over decades [10^lo_exp, 10^hi_exp].
struct log_ticks {
  int lo_exp = -3, hi_exp = 0;
  int step_exp = 1;                    // labelled decades are multiples of step_exp
  std::vector<int> major;              // exponents of the labelled decades
  std::vector<double> minor;           // 2..9 × 10^k gridlines (only for spans of ≤ 6 decades)
};
/// Decades enclosing [min_positive, max_value]; needs positive finite inputs (otherwise
/// [1e-3, 1]). Spans over 8 decades label every 2nd/5th/... decade.
log_ticks nice_log_ticks(double min_positive, double max_value);

/// Values prepared for a log axis.
struct log_clamped {
  std::vector<double> y;         // same length as the input; NaN marks a gap (non-finite input)
  double floor = 1e-3;           // the value non-positive (and too small) values are drawn at
  std::size_t non_positive = 0;  // finite values ≤ 0, drawn at floor
  std::size_t below_floor = 0;   // positive values < floor, drawn at floor
  std::size_t non_finite = 0;    // NaN/±Inf, left as gaps
};
/// The floor for a set of values: the decade at or below the smallest positive finite value,
/// but at most `max_decades` decades below the largest one; 1e-3 if nothing is positive.
double log_floor(std::span<const double> y, int max_decades = 12);
log_clamped clamp_for_log(std::span<const double> y, double floor);

/// A decimated polyline: points in order; `starts` holds the indices where a new segment
/// begins (always contains 0 if there is any point). Segments break at non-finite input.
struct polyline {
  std::vector<double> x, y;
  std::vector<std::size_t> starts;
  std::size_t size() const { return x.size(); }
};
/// Min/max decimation: [t_lo, t_hi] is cut into B = max_points / 2 equal buckets (one per pixel
/// column when max_points = 2 × plot width; sample i goes to floor((t_i − t_lo) · (B / (t_hi −
/// t_lo))), clamped to [0, B − 1]); each bucket contributes its finite minimum and
/// maximum sample (in time order, one point if they coincide), so spikes survive and the
/// output never has more than max_points points. Input with no more than max_points samples is
/// passed through. Samples outside the range go into the edge buckets; t is expected to be
/// non-decreasing (unsorted input is sorted first). Non-finite y or t break the line.
polyline decimate_minmax(std::span<const double> t, std::span<const double> y, std::size_t max_points,
                         double t_lo, double t_hi);
/// As above over the finite range of t.
polyline decimate_minmax(std::span<const double> t, std::span<const double> y, std::size_t max_points);
/// Douglas–Peucker simplification of an (x, y) path with the given tolerance (same units as
/// x and y); the tolerance is doubled until at most max_points points remain. Breaks at
/// non-finite points.
polyline simplify_path(std::span<const double> x, std::span<const double> y, double tolerance,
                       std::size_t max_points);

// ---------------------------------------------------------------------------------------------
// Plots
// ---------------------------------------------------------------------------------------------

/// Okabe–Ito colour-blind-safe palette (black last).
std::span<const std::string_view> palette();

struct line_style {
  std::string color;  // empty: palette by index
  std::string dash;   // SVG stroke-dasharray, empty for solid
  double width = 1.3;
};

struct time_plot {
  std::string title;
  std::string y_label;            // with unit, e.g. "position [m]"
  std::string x_label = "t [s]";
  std::vector<series> lines;
  std::vector<line_style> styles;  // optional, per line
  bool log_y = false;              // log10 y axis; values are clamped with clamp_for_log
  std::span<const event_mark> events;  // drawn as thin vertical markers (not owned: keep alive)
  int width = 640;                 // SVG user units
  int plot_height = 190;
};

/// One rendered figure: the <svg> element and a plain-text caption note (e.g. how many values
/// were clamped for the log axis; empty if nothing to say).
struct figure {
  std::string svg;
  std::string note;
};
figure svg_time_plot(const time_plot& p);

struct path_plot {
  std::string title;
  std::string x_label = "x1 [m]", y_label = "x2 [m]";
  std::vector<series> paths;  // series::t is the x coordinate
  std::vector<line_style> styles;
  int width = 640;
  int plot_height = 460;
};
/// (x, y) paths with equal axis scaling; a circle marks each path's start, a dot its end.
/// When the full extent is over 3× a robust one (each path's 2–98 % quantiles, cut to the
/// quartiles ± 3 IQR of all points, plus every start point) — a diverged follower — the view is
/// limited to the robust box, lines are clipped at the frame, and the note names the paths.
figure svg_path_plot(const path_plot& p);

/// Event timeline: one row per service, one tick per event coloured by kind, over [t_lo, t_hi]
/// (NaN: the events' own range).
figure svg_event_timeline(std::span<const event_mark> events, double t_lo, double t_hi, int width = 900);

/// Colour used for an event kind (fixed for the known kinds, palette otherwise).
std::string event_color(std::string_view kind);

// ---------------------------------------------------------------------------------------------
// Synthetic data (for the demo tool and tests)
// ---------------------------------------------------------------------------------------------

struct synthetic_options {
  int followers = 4;
  double duration = 60;     // [s]
  double rate = 1000;       // samples per second (duration·rate + 1 samples)
  double diag_rate = 100;   // Θ̂ samples per second
  std::uint64_t seed = 3;
  bool diverge_last = true; // last follower blows up at 0.6·duration and turns NaN after
  int events = 400;
};
/// Leader of the paper's eq. (21), followers converging (with noise, torque spikes, an exact
/// zero error sample) and hostile strings in titles and events. Deterministic for a seed.
report_data synthetic_report(const synthetic_options& o = {});

}  // namespace armada::report
