#pragma once
/// Per-follower tracking figures over a run, fed once per exchange step. A follower that
/// diverged is fed no more steps: its figures cover the steps before its divergence, and
/// measured_steps() says how many (0: none, so there is no figure at all).
#include <array>
#include <cstdint>
#include <optional>

#include "armada/sim_time.hpp"

namespace armada {

class tracking_statistics {
public:
  static constexpr std::array<double, 3> bounds{0.1, 0.01, 0.001};  ///< [m]

  /// `end`: the time of the last step; `window`: the tail over which RMS is taken.
  tracking_statistics(sim_time end, sim_duration step, sim_duration window);

  /// One exchange step at time t: |x_i - x_d|, max_k |tau_k|, sigma_min(J).
  void add(sim_time t, double e_norm, double max_abs_tau, double sigma_min, bool singular);
  void mark_diverged(sim_time t);

  /// Time after which |e| stayed below bounds[b] until the end; empty if it was above
  /// at the last step (or nothing was added).
  std::optional<double> t_below(std::size_t b) const;
  /// RMS of |e| over the samples with t > end - window (0 if there were none).
  double rms_tail() const;
  /// Samples that went into rms_tail().
  std::int64_t tail_steps() const { return tail_count_; }
  /// Steps added (0: none, and the figures below mean nothing).
  std::int64_t measured_steps() const { return measured_; }
  double max_abs_tau() const { return max_tau_; }
  double min_sigma() const { return min_sigma_; }
  std::int64_t singular_steps() const { return singular_steps_; }
  std::optional<sim_time> diverged() const { return diverged_; }
  double last_e_norm() const { return last_e_; }

private:
  sim_time end_;
  sim_duration step_;
  sim_time window_start_;
  std::array<std::optional<sim_time>, 3> last_above_{};
  std::optional<sim_time> last_t_;
  double tail_sum_sq_ = 0.0;
  std::int64_t tail_count_ = 0;
  double max_tau_ = 0.0;
  double min_sigma_ = 1e300;
  double last_e_ = 0.0;
  std::int64_t singular_steps_ = 0;
  std::int64_t measured_ = 0;
  std::optional<sim_time> diverged_;
};

}  // namespace armada
