#include "armada/statistics.hpp"

#include <algorithm>
#include <cmath>

namespace armada {

tracking_statistics::tracking_statistics(sim_time end, sim_duration step, sim_duration window)
    : end_(end), step_(step), window_start_(sim_time::from_ns(end.ns() - window.ns())) {}

void tracking_statistics::add(sim_time t, double e_norm, double max_abs_tau, double sigma_min, bool singular) {
  last_t_ = t;
  last_e_ = e_norm;
  ++measured_;
  for (std::size_t b = 0; b < bounds.size(); ++b)
    if (!(e_norm < bounds[b])) last_above_[b] = t;  // NaN counts as above
  if (t > window_start_) {
    tail_sum_sq_ += e_norm * e_norm;
    ++tail_count_;
  }
  max_tau_ = std::max(max_tau_, max_abs_tau);
  min_sigma_ = std::min(min_sigma_, sigma_min);
  singular_steps_ += singular ? 1 : 0;
}

void tracking_statistics::mark_diverged(sim_time t) {
  if (!diverged_) diverged_ = t;
}

std::optional<double> tracking_statistics::t_below(std::size_t b) const {
  if (!last_t_ || diverged_) return std::nullopt;
  if (!last_above_[b]) return 0.0;
  if (*last_above_[b] >= *last_t_) return std::nullopt;
  return (*last_above_[b] + step_).seconds();
}

double tracking_statistics::rms_tail() const {
  return tail_count_ > 0 ? std::sqrt(tail_sum_sq_ / static_cast<double>(tail_count_)) : 0.0;
}

}  // namespace armada
