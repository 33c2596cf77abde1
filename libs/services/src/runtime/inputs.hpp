#pragma once
/// The inputs of a service that may stop coming (a crashed peer), and when a step goes on
/// without them. An input waits for its sample of each step; once a step has waited the
/// driver's `give_up_after`, or DDS reports the input's writer (or the service that writer
/// depends on) dead, the input counts as lost (an EVENT_INPUT_LOST) and steps go on
/// without it (the service's missing-data rule) until it sends a sample of a recent step
/// again (EVENT_INPUT_RESUMED). A stream that has never sent is waited for however long
/// it takes (a service that starts late is not dead). Without crashes nothing is ever
/// lost, and lockstep stays exact.
///
/// A scheduled crash (faults.crashes) is no loss: every service knows the schedule, so a
/// step need not wait for a peer that is down by it; such an input is "down by the
/// schedule" at that step (EVENT_INPUT_LOST and EVENT_INPUT_RESUMED say when, at the same
/// steps in every run) and never counts as lost, so the run stays exact.
///
/// The driver sets the policy: lockstep gives up after `time.lockstep_timeout` and an
/// input stays lost until it is back; realtime (for a service that runs on its data, the
/// logger) waits at most a few periods for a step and gives up for that step only.
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "armada/crashes.hpp"
#include "armada/services/service_io.hpp"

namespace armada::svc {

class input_set {
public:
  using clock = std::chrono::steady_clock;
  struct policy {
    clock::duration give_up_after = std::chrono::seconds(10);
    bool sticky = true;  ///< a lost input stays lost until it sends again (else: for the one step)
    /// A step uses only samples of that step (lockstep), else the newest up to it (realtime).
    bool exact = true;
  };
  /// `missing(k)`: the input has no sample of step k and its sender is not past step k
  /// (false when it is no input of step k, e.g. not a neighbour then). `newest()`: the
  /// newest step it has queued.
  using missing_fn = std::function<bool(std::int64_t)>;
  using newest_fn = std::function<std::optional<std::uint64_t>()>;
  /// `down(k)`: the input is one of step k, but its sender sends nothing for it by the
  /// crash schedule.
  using down_fn = std::function<bool(std::int64_t)>;

  /// `io`: the service's DDS side (its events, its peers' liveliness, the crash schedule).
  explicit input_set(service_io& io) : ctx_(&io) {}
  /// The crash schedule's outage of `service` (none for an empty name or no crash).
  std::optional<outage> outage_of(const std::string& service) const;
  void set_policy(policy p) { policy_ = p; }
  bool exact() const { return policy_.exact; }

  /// `what` names the stream in events, `peer` the service that writes it; `upstream`: a
  /// service the peer itself depends on (a controller whose plant died sends nothing).
  /// `rejoining(k)`: its peer (or upstream) rejoined by the crash schedule at or before
  /// step k and nothing of its new incarnation has come yet: a lost liveliness is the old
  /// incarnation's, so the input is waited for (up to give_up_after), not given up.
  std::size_t add(std::string what, std::string peer, std::string upstream, missing_fn missing, newest_fn newest, down_fn down = {},
                  down_fn rejoining = {});
  std::size_t size() const { return inputs_.size(); }

  /// Input i counts as lost at step k (its term is missing, the step need not wait).
  bool lost(std::size_t i, std::int64_t k) const {
    const input& in = inputs_[i];
    return in.lost || in.late_at == k;
  }
  bool any_lost(std::int64_t k) const;
  /// Step k is next: lost inputs that sent a sample newer than any before the loss, of
  /// step k - 1 or later, are back; inputs that go down or come back by the crash schedule
  /// at k say so.
  void seen(std::int64_t k);
  /// Step k has waited `stalled`: marks as lost the inputs missing at step k whose peer
  /// DDS reports dead, or all missing ones once `stalled` exceeds the policy's limit.
  /// True if any input was newly given up.
  bool give_up(std::int64_t k, clock::duration stalled);
  /// Whether give_up could give up anything now (a dead peer, or waited long enough):
  /// a cheap test for the step path.
  bool may_give_up(clock::duration stalled) const;
  /// The peers (by name, in input order, each once) whose inputs step k still misses and
  /// that are not given up: whom a stalled step waits for.
  std::vector<std::string> missing_peers(std::int64_t k) const;

  /// Inputs given up (not those down by the crash schedule) and back again.
  std::uint64_t lost_count() const { return lost_events_; }
  std::uint64_t resumed_count() const { return resumed_events_; }

private:
  struct input {
    std::string what, peer, upstream;
    missing_fn missing;
    newest_fn newest;
    down_fn down, rejoining;
    bool scheduled_down = false;  // down by the crash schedule at the last step seen
    bool lost = false;
    std::optional<std::int64_t> late_at;  // non-sticky policy: given up for this step only
    std::optional<std::uint64_t> newest_seen, newest_when_lost;
  };
  service_io* ctx_;
  policy policy_;
  std::vector<input> inputs_;
  std::size_t lost_now_ = 0;
  std::uint64_t lost_events_ = 0, resumed_events_ = 0;
};

}  // namespace armada::svc
