#include "armada/substep_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "armada/error.hpp"

namespace armada {

double substep_check::max_dx() const {
  double m = 0.0;
  for (const substep_deviation& f : followers) m = std::max(m, f.max_dx);
  return m;
}

namespace {

/// Each simulator's views after its step k (a stepwise pair of runs, nothing stored).
struct views_of : step_observer {
  std::span<const follower_view> views;
  void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override { views = f; }
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
std::string ms(sim_duration d) { return num(d.seconds() * 1e3) + " ms"; }

}  // namespace

substep_check check_substep(const simulation_config& cfg, std::optional<sim_duration> horizon) {
  if (cfg.substep.ns() % 4 != 0)
    throw input_error("time.substep " + ms(cfg.substep) + ": a quarter of it is not a whole number of nanoseconds (the check needs one)");
  return compare_substeps(cfg, sim_duration::from_ns(cfg.substep.ns() / 4), horizon);
}

substep_check compare_substeps(const simulation_config& cfg, sim_duration reference, std::optional<sim_duration> horizon) {
  simulation_config coarse = cfg, fine = cfg;
  fine.substep = reference;
  validate_timing(fine.step, fine.substep, fine.duration);
  const sim_duration h = horizon ? std::min(*horizon, cfg.duration) : cfg.duration;
  coarse.duration = fine.duration = sim_duration::from_ns(std::max<std::int64_t>(cfg.step.ns(), h.ns() / cfg.step.ns() * cfg.step.ns()));
  simulator a(coarse), b(fine);
  substep_check out{cfg.substep, fine.substep, coarse.duration, {}};
  for (const follower_setup& f : cfg.followers) out.followers.push_back({f.id, 0.0, 0.0, std::nullopt});
  views_of va, vb;
  while (true) {
    const bool more_a = a.advance(&va), more_b = b.advance(&vb);
    for (std::size_t i = 0; i < out.followers.size(); ++i) {
      substep_deviation& d = out.followers[i];
      if (d.diverged) continue;
      const follower_view& x = va.views[i];
      const follower_view& y = vb.views[i];
      if (x.diverged || y.diverged) {
        d.diverged = x.diverged ? x.diverged : y.diverged;
        continue;
      }
      d.max_dx = std::max(d.max_dx, (*x.x - *y.x).norm());
      d.max_dq = std::max(d.max_dq, (*x.q - *y.q).cwiseAbs().maxCoeff());
    }
    if (!more_a || !more_b) break;
  }
  return out;
}

std::vector<sim_duration> substep_candidates(sim_duration step, sim_duration smallest) {
  std::vector<sim_duration> out;
  for (std::int64_t m = 1; m <= step.ns(); ++m) {
    if (step.ns() % m != 0 || (step.ns() / m) % 4 != 0) continue;
    const sim_duration s = sim_duration::from_ns(step.ns() / m);
    if (s < smallest) break;
    out.push_back(s);
  }
  return out;
}

substep_choice choose_substep(const simulation_config& cfg, double tolerance, sim_duration horizon, sim_duration smallest) {
  if (!(tolerance > 0) || !std::isfinite(tolerance)) throw input_error("time.tolerance must be a positive number of metres");
  substep_choice out;
  const std::vector<sim_duration> candidates = substep_candidates(cfg.step, smallest);
  for (const sim_duration s : candidates) {
    simulation_config c = cfg;
    c.substep = s;
    out.tried.push_back(check_substep(c, horizon));
    const substep_check& k = out.tried.back();
    const bool diverged = std::any_of(k.followers.begin(), k.followers.end(), [](const substep_deviation& d) { return d.diverged.has_value(); });
    if (!diverged && k.max_dx() <= tolerance) {
      out.substep = s;
      return out;
    }
    // RK4's deviation falls as s^4: once it no longer halves from one candidate to the next
    // it is rounding, and no smaller sub-step will meet the tolerance.
    if (!diverged && out.tried.size() >= 2 && k.max_dx() > out.tried[out.tried.size() - 2].max_dx() / 2)
      throw input_error("time.substep: auto: the estimated end-effector deviation stops falling at " + num(k.max_dx()) + " m (sub-step " +
                        ms(s) + ": rounding), above time.tolerance " + num(tolerance) + " m (give a larger time.tolerance)");
  }
  throw input_error("time.substep: auto: no sub-step down to " + ms(candidates.empty() ? smallest : candidates.back()) +
                    " keeps the estimated end-effector deviation below time.tolerance " + num(tolerance) +
                    " m over the trial horizon (give time.substep explicitly, or a larger time.tolerance)");
}

}  // namespace armada
