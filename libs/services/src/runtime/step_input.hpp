#pragma once
/// One per-step input of a service: the samples of one sender by step, and how a step
/// uses them under the driver's policy (input_set): only the sample of that step
/// (lockstep) or the newest up to it (realtime). Registered with the service's input_set,
/// so that the driver can give it up when its sender is gone.
#include <functional>
#include <optional>

#include "armada/services/wire.hpp"
#include "runtime/inputs.hpp"

namespace armada::svc {

/// When its sender writes the sample a step uses: at that step (states, torques), or one
/// step ahead and at its join (a leader estimate v_j(k) is written at j's step k - 1).
enum class written { at_step, ahead };

template <class P>
class step_input {
public:
  /// `relevant(k)`: whether it is an input of step k at all (a follower's neighbour only
  /// while the topology lists it); unset: always. `lag`: step k uses the sample of step
  /// k - lag (a plant's step k integrates with the torque of step k - 1); every `k` below
  /// is the service's step. `peer` sends nothing while the crash schedule has it down, nor
  /// while `upstream` is down (a controller runs no law without its plant's state).
  step_input(input_set& set, std::string what, std::string peer, std::string upstream = {},
             std::function<bool(std::int64_t)> relevant = {}, int lag = 0, written when = written::at_step)
      : set_(&set), lag_(lag), when_(when), peer_down_(set.outage_of(peer)), upstream_down_(set.outage_of(upstream)) {
    auto is_input = [relevant](std::int64_t k) { return !relevant || relevant(k); };
    index_ = set.add(
        std::move(what), std::move(peer), std::move(upstream), [this, is_input](std::int64_t k) { return is_input(k) && missing(k); },
        [this] {
          const auto n = q_.newest_step();
          if (n && (!newest_ever_ || static_cast<std::int64_t>(*n) > *newest_ever_)) newest_ever_ = static_cast<std::int64_t>(*n);
          return n;
        },
        peer_down_ || upstream_down_ ? input_set::down_fn([this, is_input](std::int64_t k) { return is_input(k) && !expected(k); })
                                     : input_set::down_fn{},
        peer_down_ || upstream_down_ ? input_set::down_fn([this](std::int64_t k) { return rejoining(k); }) : input_set::down_fn{});
  }
  step_input(const step_input&) = delete;
  step_input& operator=(const step_input&) = delete;

  step_queue<P>& queue() { return q_; }
  const step_queue<P>& queue() const { return q_; }

  /// The sample step k uses: of step k - lag (exact policy) or the newest up to it; null if
  /// none.
  const P* get(std::int64_t k) {
    if (k < lag_) return nullptr;
    const auto uk = static_cast<std::uint64_t>(k - lag_);
    return set_->exact() ? q_.at(uk) : q_.at_or_before(uk);
  }
  /// The newest sample up to step k whatever the policy (what a lost stream is recorded as).
  const P* held(std::int64_t k) { return k < lag_ ? nullptr : q_.at_or_before(static_cast<std::uint64_t>(k - lag_)); }
  /// Whether the sample get()/held() returned is the one of step k (not an older one).
  bool fresh(std::int64_t k) const { return k >= lag_ && q_.oldest_step() == static_cast<std::uint64_t>(k - lag_); }
  /// The step of the sample get()/held() returned last (the oldest one queued).
  std::optional<std::uint64_t> front_step() const { return q_.oldest_step(); }
  /// Its sender is past step k (one writer per stream, reliable and in order: it
  /// restarted there, so step k will never come).
  bool skipped(std::int64_t k) const {
    return k >= lag_ && q_.newest_step() && *q_.newest_step() > static_cast<std::uint64_t>(k - lag_);
  }
  /// Whether the sample of step k (k - lag) is queued.
  bool has(std::int64_t k) const { return k >= lag_ && q_.has(static_cast<std::uint64_t>(k - lag_)); }
  /// Step k lacks this input's sample, and will get it (its sender sends it by the crash
  /// schedule and is not past k).
  bool missing(std::int64_t k) const { return k >= lag_ && expected(k) && !has(k) && !skipped(k); }
  bool lost(std::int64_t k) const { return set_->lost(index_, k); }
  /// Whether its sender writes the sample of step k, by the crash schedule.
  bool expected(std::int64_t k) const {
    if (k < lag_) return false;
    const std::int64_t s = k - lag_;
    if (when_ == written::ahead) return joins_at(peer_down_, s) || up_at(peer_down_, s - 1);
    return up_at(peer_down_, s) && up_at(upstream_down_, s);
  }
  /// Step k need not wait for it: its sample is there (as the policy reads it), its
  /// sender is past k, it is given up, or its sender is down by the crash schedule.
  bool settled(std::int64_t k) {
    return (set_->exact() ? has(k) : held(k) != nullptr) || skipped(k) || lost(k) || !expected(k);
  }

private:
  /// Its sender rejoined by the schedule at or before the sample step k uses, and nothing
  /// of its new incarnation has come yet.
  bool rejoining(std::int64_t k) const {
    const std::int64_t s = k - lag_;
    auto waiting_for = [&](const std::optional<outage>& o) {
      return o && o->until && s >= *o->until && (!newest_ever_ || *newest_ever_ < *o->until);
    };
    return waiting_for(peer_down_) || waiting_for(upstream_down_);
  }
  input_set* set_;
  int lag_;
  written when_;
  std::optional<std::int64_t> newest_ever_;  // the newest step ever queued
  std::optional<outage> peer_down_, upstream_down_;
  std::size_t index_ = 0;
  step_queue<P> q_;
};

}  // namespace armada::svc
