#pragma once
/// Simulated time: an integer count of nanoseconds, deliberately not a std::chrono clock.
/// It has no now(): simulated time only advances when the simulation says so, and it
/// cannot be mixed up with wall time by accident (wall time appears only where services
/// pace or stamp).
#include <cmath>
#include <compare>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace armada {

/// A span of simulated time, in integer nanoseconds.
class sim_duration {
public:
  constexpr sim_duration() = default;
  static constexpr sim_duration from_ns(std::int64_t ns) { return sim_duration{ns}; }
  /// Rounds `s` seconds to the nearest nanosecond. Throws std::invalid_argument if `s` is
  /// not finite or does not fit.
  static sim_duration from_seconds(double s) {
    if (!std::isfinite(s) || std::fabs(s) > 9.2e9)
      throw std::invalid_argument("sim_duration: seconds value out of range: " + std::to_string(s));
    return sim_duration{static_cast<std::int64_t>(std::llround(s * 1e9))};
  }
  constexpr std::int64_t ns() const { return ns_; }
  constexpr double seconds() const { return static_cast<double>(ns_) / 1e9; }
  constexpr auto operator<=>(const sim_duration&) const = default;
  constexpr sim_duration operator+(sim_duration o) const { return sim_duration{ns_ + o.ns_}; }
  constexpr sim_duration operator-(sim_duration o) const { return sim_duration{ns_ - o.ns_}; }
  constexpr sim_duration operator*(std::int64_t k) const { return sim_duration{ns_ * k}; }
  constexpr std::int64_t operator/(sim_duration o) const { return ns_ / o.ns_; }
  constexpr std::int64_t operator%(sim_duration o) const { return ns_ % o.ns_; }

private:
  constexpr explicit sim_duration(std::int64_t ns) : ns_(ns) {}
  std::int64_t ns_ = 0;
};

/// A point in simulated time, measured from the start of the run.
class sim_time {
public:
  constexpr sim_time() = default;
  static sim_time now() = delete;  // there is no "now" in simulated time
  static constexpr sim_time from_ns(std::int64_t ns) { return sim_time{ns}; }
  /// The time of exchange step `k` with period `step`: exact in integer nanoseconds.
  static constexpr sim_time at_step(std::int64_t k, sim_duration step) { return sim_time{k * step.ns()}; }
  constexpr std::int64_t ns() const { return ns_; }
  constexpr double seconds() const { return static_cast<double>(ns_) / 1e9; }
  constexpr auto operator<=>(const sim_time&) const = default;
  constexpr sim_time operator+(sim_duration d) const { return sim_time{ns_ + d.ns()}; }
  constexpr sim_duration operator-(sim_time o) const { return sim_duration::from_ns(ns_ - o.ns_); }

private:
  constexpr explicit sim_time(std::int64_t ns) : ns_(ns) {}
  std::int64_t ns_ = 0;
};

}  // namespace armada
