#pragma once
/// Scheduled crashes in exchange steps, as the dynamics see them (scenario
/// `faults.crashes`). A crash of a service at step k_kill with a restart at step k_r means:
/// the service runs its steps up to k_kill - 1, writes nothing of steps k_kill .. k_r - 1,
/// and joins again at k_r as a fresh start (a plant from its initial state, a follower from
/// its initial Theta_hat). `armada simulate` runs the same schedule as the DDS services, so
/// that a lockstep crash run is byte-identical to it (docs/faults.md).
///
/// What each side does while a service is down, step by step (the simulator and the
/// services follow exactly this):
///   - leader down at k: no leader sample of step k; each follower's missing-data policy
///     decides (hold the newest, age limit, drop the term).
///   - plant i down at k: no joint or end-effector state of step k; follower i runs no law
///     at k (no torque, no adaptation) but its leader observer goes on; neighbours miss
///     x_i(k). At k_r the plant is back at its initial state.
///   - follower i down at k: no torque of step k (plant i integrates [t_k, t_k+1) with zero
///     torque, as a drive's safe torque off), no leader estimate for step k + 1. At k_r it
///     starts again from its initial Theta_hat, links and estimate.
/// Recording: a stream that is down is recorded with its newest earlier sample (held).
#include <cstdint>
#include <optional>
#include <vector>

namespace armada {

/// Steps [from, until) during which a service is down; no `until`: for good.
struct outage {
  std::int64_t from = 0;
  std::optional<std::int64_t> until;
  [[nodiscard]] bool contains(std::int64_t k) const { return k >= from && (!until || k < *until); }
  /// k is the step at which it joins again.
  [[nodiscard]] bool rejoins_at(std::int64_t k) const { return until && k == *until; }
};

/// Whether a service with this outage (none: never down) is up at step k.
inline bool up_at(const std::optional<outage>& o, std::int64_t k) { return !o || !o->contains(k); }
/// Whether it starts (k == 0) or rejoins at step k.
inline bool joins_at(const std::optional<outage>& o, std::int64_t k) { return k == 0 || (o && o->rejoins_at(k)); }

/// The outages of the services whose crashes change the dynamics (the logger's and the
/// topology service's do not: the lists are all known from the start).
struct crash_schedule {
  std::optional<outage> leader;
  std::vector<std::optional<outage>> plants, followers;  ///< by 0-based follower index (empty: none)

  [[nodiscard]] bool any() const {
    auto some = [](const std::vector<std::optional<outage>>& v) {
      for (const auto& o : v)
        if (o) return true;
      return false;
    };
    return leader.has_value() || some(plants) || some(followers);
  }
  [[nodiscard]] const std::optional<outage>& plant(std::size_t i) const { return at(plants, i); }
  [[nodiscard]] const std::optional<outage>& follower(std::size_t i) const { return at(followers, i); }

private:
  static const std::optional<outage>& at(const std::vector<std::optional<outage>>& v, std::size_t i) {
    static const std::optional<outage> none;
    return i < v.size() ? v[i] : none;
  }
};

}  // namespace armada
