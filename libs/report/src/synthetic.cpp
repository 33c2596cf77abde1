// Deterministic synthetic report data (demo tool and tests).
#include "armada/report/report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace armada::report {

namespace {

// splitmix64: portable, so the same seed gives the same data everywhere.
struct rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }   // [0, 1)
  double symmetric(double a) { return (2 * uniform() - 1) * a; }               // (-a, a)
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
};

/// Follower k of `followers`: an error that decays as a spiral (the last one diverging if
/// asked), torques with spikes, Θ̂ settling; draws from `r` in a fixed order.
follower_data synthetic_follower(int k, int followers, const synthetic_options& o, rng& r, const report_data& d,
                                 const std::vector<double>& vd1, const std::vector<double>& vd2, double duration,
                                 double diag_rate, std::size_t nd) {
  constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double>& t = d.leader_t;
  const std::size_t n = t.size();
  follower_data f;
  f.id = k;
  f.t = t;
  f.xd1 = d.leader_x1;
  f.xd2 = d.leader_x2;
  f.vd1 = vd1;
  f.vd2 = vd2;
  f.x1.resize(n);
  f.x2.resize(n);
  f.v1.resize(n);
  f.v2.resize(n);
  f.e_norm.resize(n);
  f.sigma_min.resize(n);
  f.tau.assign(3, std::vector<double>(n));
  const double a = r.symmetric(1.5), b = r.symmetric(1.5);
  const double lam = 0.25 + 0.12 * k, om = 1.1 + 0.35 * k;
  const bool diverges = o.diverge_last && k == followers && followers > 1;
  const double t_div = 0.6 * duration, t_nan = t_div + std::min(4.0, 0.1 * duration);
  for (std::size_t i = 0; i < n; ++i) {
    const double ti = t[i];
    double env = std::exp(-lam * ti);
    double denv = -lam * env;
    if (diverges && ti > t_div) {
      // Grows from its value at t_div to about 30 m when the values turn non-finite.
      const double env_div = std::exp(-lam * t_div);
      const double g = std::log(30.0 / env_div) / (t_nan - t_div);
      env = env_div * std::exp(g * (ti - t_div));
      denv = g * env;
    }
    const double c = std::cos(om * ti), s = std::sin(om * ti);
    const double e1 = env * (a * c - b * s), e2 = env * (a * s + b * c);
    const double de1 = denv * (a * c - b * s) + env * om * (-a * s - b * c);
    const double de2 = denv * (a * s + b * c) + env * om * (a * c - b * s);
    const double noise = 2e-5;
    f.x1[i] = d.leader_x1[i] + e1 + r.symmetric(noise);
    f.x2[i] = d.leader_x2[i] + e2 + r.symmetric(noise);
    f.v1[i] = vd1[i] + de1 + r.symmetric(10 * noise);
    f.v2[i] = vd2[i] + de2 + r.symmetric(10 * noise);
    f.e_norm[i] = std::hypot(f.x1[i] - d.leader_x1[i], f.x2[i] - d.leader_x2[i]);
    f.sigma_min[i] = 0.9 + 0.55 * std::sin(0.21 * ti + k) + 0.2 * std::sin(1.7 * ti);
    f.sigma_min[i] = std::max(f.sigma_min[i], 0.02);
    for (std::size_t j = 0; j < 3; ++j) {
      const double jj = static_cast<double>(j + 1);
      f.tau[j][i] = 25 * std::sin(0.5 * ti + jj) / jj + 60 * env * std::cos(2.3 * ti * jj) + r.symmetric(0.5);
      if (diverges && ti > t_div) f.tau[j][i] *= 1 + env * env * 1e4;  // torques up to ~1e7 N m
    }
    if (diverges && ti >= t_nan) {
      for (auto* v : {&f.x1[i], &f.x2[i], &f.v1[i], &f.v2[i], &f.e_norm[i], &f.sigma_min[i]}) *v = nan_v;
      for (auto& j : f.tau) j[i] = ti < t_nan + 0.5 ? std::numeric_limits<double>::infinity() : nan_v;
    }
  }
  // Single-sample torque spikes (must survive decimation) and an exact zero error sample.
  for (int sp = 0; sp < 3; ++sp) {
    std::size_t i = r.below(n / 2) + n / 4;
    f.tau[static_cast<std::size_t>(sp)][i] += (sp % 2 == 0 ? 1 : -1) * 400.0;
  }
  if (n > 10) f.e_norm[n / 10] = 0;

  f.t_diag.resize(nd);
  f.theta_hat.assign(12, std::vector<double>(nd));
  for (std::size_t c = 0; c < 12; ++c) {
    const double target = 0.5 + 3.0 * r.uniform() * (c < 9 ? 1.0 : 2.0);
    const double start = r.symmetric(std::numbers::pi);
    const double rate_c = 0.05 + 0.1 * r.uniform();
    for (std::size_t i = 0; i < nd; ++i) {
      const double ti = static_cast<double>(i) / diag_rate;
      f.t_diag[i] = ti;
      double v = target + (start - target) * std::exp(-rate_c * ti) + 0.05 * std::sin(0.7 * ti + static_cast<double>(c));
      if (diverges && ti > t_div) v += std::exp(2.0 * (ti - t_div)) - 1;
      if (diverges && ti >= t_nan) v = nan_v;
      f.theta_hat[c][i] = v;
    }
  }
  return f;
}

/// The events: the start, `o.events - 1` drawn (deadline misses mostly, liveliness changes,
/// faults, errors with markup to escape), a divergence, one without a time.
void synthetic_events(const synthetic_options& o, rng& r, double duration, int followers, report_data& d) {
  const std::vector<std::string> services{"leader", "topology", "logger", "plant_1", "plant_2", "plant_3",
                                          "plant_4", "follower_1", "follower_2", "follower_3", "follower_4"};
  d.events.push_back({0.0, "leader", "info", "run started"});
  for (int e = 1; e < o.events; ++e) {
    const double u = r.uniform();
    event_mark m;
    m.t = r.uniform() * duration;
    if (u < 0.8) {
      m.service = services[3 + r.below(8)];
      m.kind = "deadline_missed";
      m.text = "state deadline 2 ms missed (total " + std::to_string(e) + ")";
    } else if (u < 0.92) {
      m.service = services[r.below(services.size())];
      m.kind = "liveliness_changed";
      m.text = "alive_count 1 -> 0 <writer lost>";
    } else if (u < 0.97) {
      m.service = "fault-injector";
      m.kind = "fault_injected";
      m.text = "drop 30 % of <state> samples & delay \"50 ms\" on 'follower_2'";
    } else {
      m.service = services[7 + r.below(4)];
      m.kind = "error";
      m.text = "<script>alert('x')</script> & </svg> \"quoted\" \x01 control";
    }
    d.events.push_back(std::move(m));
  }
  if (o.diverge_last && followers > 1) {
    const double t_div = 0.6 * duration;
    d.events.push_back({t_div + std::min(4.0, 0.1 * duration), "follower_" + std::to_string(followers), "error",
                        "follower diverged: non-finite torque"});
  }
  d.events.push_back({std::numeric_limits<double>::quiet_NaN(), "logger", "info", "event without a time"});

}

}  // namespace

report_data synthetic_report(const synthetic_options& o) {
  const double duration = std::isfinite(o.duration) && o.duration > 0 ? o.duration : 1.0;
  const double rate = std::isfinite(o.rate) && o.rate > 0 ? o.rate : 100.0;
  const double diag_rate = std::isfinite(o.diag_rate) && o.diag_rate > 0 ? o.diag_rate : 10.0;
  const auto n = static_cast<std::size_t>(std::llround(duration * rate)) + 1;
  const auto nd = static_cast<std::size_t>(std::llround(duration * diag_rate)) + 1;
  const int followers = std::clamp(o.followers, 0, 64);
  rng r{o.seed * 0x2545F4914F6CDD1Dull + 1};

  report_data d;
  d.title = "paper-example-4.1 <synthetic> & \"demo\"";
  d.subtitle = "synthetic data for the report layout \xE2\x80\x94 " + format_value(duration, 4) + " s at " +
               format_value(rate, 4) + " Hz, seed " + std::to_string(o.seed);
  d.facts = {{"mode", "synthetic (no simulation)"},
             {"steps", std::to_string(n - 1)},
             {"wall time", "1.234 s"},
             {"real-time factor", format_value(duration / 1.234, 4)},
             {"samples recorded / lost", std::to_string(n * static_cast<std::size_t>(followers)) + " / 0"},
             {"odd <key> & 'quotes'", "<b>not bold</b> & \"fine\""}};

  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i) / rate;
  d.leader_t = t;
  d.leader_x1.resize(n);
  d.leader_x2.resize(n);
  std::vector<double> vd1(n), vd2(n);
  for (std::size_t i = 0; i < n; ++i) {
    d.leader_x1[i] = 4.2 + 0.76 * std::sin(0.5 * t[i]);
    d.leader_x2[i] = 3.6 + 0.3 * std::cos(t[i]);
    vd1[i] = 0.38 * std::cos(0.5 * t[i]);
    vd2[i] = -0.3 * std::sin(t[i]);
  }

  for (int k = 1; k <= followers; ++k) d.followers.push_back(synthetic_follower(k, followers, o, r, d, vd1, vd2, duration, diag_rate, nd));

  synthetic_events(o, r, duration, followers, d);

  d.notes = {"Synthetic demo data <not a simulation>: shapes are made up & only exercise the layout."};
  if (o.diverge_last && followers > 1)
    d.notes.push_back("Follower " + std::to_string(followers) + " is made to diverge (values turn non-finite) to show gaps.");
  return d;
}

}  // namespace armada::report
