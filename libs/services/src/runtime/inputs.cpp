#include "runtime/inputs.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace armada::svc {

std::size_t input_set::add(std::string what, std::string peer, std::string upstream, missing_fn missing, newest_fn newest,
                           down_fn down, down_fn rejoining) {
  input in;
  in.down = std::move(down);
  in.rejoining = std::move(rejoining);
  in.what = std::move(what);
  in.peer = std::move(peer);
  in.upstream = std::move(upstream);
  in.missing = std::move(missing);
  in.newest = std::move(newest);
  inputs_.push_back(std::move(in));
  return inputs_.size() - 1;
}

std::optional<outage> input_set::outage_of(const std::string& service) const {
  return service.empty() ? std::nullopt : ctx_->outage_of(service);
}

bool input_set::any_lost(std::int64_t k) const {
  if (lost_now_ > 0) return true;
  return std::any_of(inputs_.begin(), inputs_.end(), [k](const input& in) { return in.late_at == k; });
}

void input_set::seen(std::int64_t k) {
  for (input& in : inputs_) {
    // The crash schedule: the same steps in every run, never a loss.
    if (in.down && in.down(k) != in.scheduled_down) {
      in.scheduled_down = !in.scheduled_down;
      if (in.scheduled_down)
        ctx_->event(armada_EVENT_INPUT_LOST, fmt::format("{}: {} is down by the crash schedule from step {}", ctx_->name(), in.what, k), 0,
                    0.0, static_cast<std::uint64_t>(k), in.peer);
      else
        ctx_->event(armada_EVENT_INPUT_RESUMED, fmt::format("{}: {} is back at step {} (the crash schedule)", ctx_->name(), in.what, k),
                    0, static_cast<double>(k), static_cast<std::uint64_t>(k), in.peer);
    }
    const std::optional<std::uint64_t> newest = in.newest();
    if (newest) in.newest_seen = std::max(in.newest_seen.value_or(0), *newest);
    if (in.late_at && *in.late_at < k) in.late_at.reset();
    // Back: a sample newer than any before the loss, of step k - 1 or later.
    if (!in.lost || !newest || (in.newest_when_lost && *newest <= *in.newest_when_lost) ||
        static_cast<std::int64_t>(*newest) + 1 < k)
      continue;
    in.lost = false;
    --lost_now_;
    ++resumed_events_;
    ctx_->event(armada_EVENT_INPUT_RESUMED, fmt::format("{}: {} is back (its step {})", ctx_->name(), in.what, *newest), 0,
                static_cast<double>(*newest), static_cast<std::uint64_t>(k), in.peer);
  }
}

bool input_set::may_give_up(clock::duration stalled) const {
  if (stalled >= policy_.give_up_after) return true;
  for (const input& in : inputs_)
    if (!in.lost && (ctx_->peer_lost(in.peer) || (!in.upstream.empty() && ctx_->peer_lost(in.upstream)))) return true;
  return false;
}

std::vector<std::string> input_set::missing_peers(std::int64_t k) const {
  std::vector<std::string> who;
  for (const input& in : inputs_) {
    if (in.lost || in.late_at == k || !in.missing(k)) continue;
    const std::string& name = in.peer.empty() ? in.what : in.peer;
    if (std::find(who.begin(), who.end(), name) == who.end()) who.push_back(name);
  }
  return who;
}

bool input_set::give_up(std::int64_t k, clock::duration stalled) {
  bool changed = false;
  for (input& in : inputs_) {
    if (in.lost || in.late_at == k || !in.missing(k)) continue;
    const bool stale = in.rejoining && in.rejoining(k);  // what DDS says dead is the old incarnation
    const bool dead = !stale && ctx_->peer_lost(in.peer);
    const bool upstream_dead = !stale && !in.upstream.empty() && ctx_->peer_lost(in.upstream);
    // A stream that never sent is waited for (a service that starts late is not dead).
    if (!dead && !upstream_dead && (stalled < policy_.give_up_after || !in.newest_seen)) continue;
    changed = true;
    if (!policy_.sticky && !dead && !upstream_dead) {
      in.late_at = k;  // late for this step: it is recorded with what came before
      continue;
    }
    in.lost = true;
    in.newest_when_lost = in.newest_seen;
    ++lost_now_;
    ++lost_events_;
    const double waited = std::chrono::duration<double>(stalled).count();
    ctx_->event(armada_EVENT_INPUT_LOST,
                fmt::format("{}: {} counts as lost from step {} ({} after {:.3f} s)", ctx_->name(), in.what, k,
                            dead            ? "its writer lost liveliness"
                            : upstream_dead ? in.upstream + " lost liveliness"
                                            : "no sample",
                            waited),
                0, waited, static_cast<std::uint64_t>(k), in.peer);
  }
  return changed;
}

}  // namespace armada::svc
