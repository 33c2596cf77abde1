#pragma once
/// Communication faults on directed links, applied on the receiving side, in simulated
/// time, and the same in-process (`armada simulate`) and over DDS: what a follower sees of
/// its neighbours' end-effector states and of the leader's state at step k.
///
/// A link is (kind, from, to): a neighbour link j -> i (from = j, to = i, 1-based) or the
/// leader link 0 -> i. Each link has its own random stream, seeded from (seed, kind, from,
/// to), and draws exactly once per sample sent, in step order, so a run is the same bit for
/// bit whatever the transport and the machine load.
#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "armada/controller.hpp"
#include "armada/graph.hpp"
#include "armada/leader.hpp"
#include "armada/rng.hpp"
#include "armada/sim_time.hpp"

namespace armada {

enum class link_kind { neighbour, leader };

/// A window [from, to) of simulated time (of the sample's sending step).
struct time_window {
  sim_time from, to;
  bool contains(sim_time t) const { return from <= t && t < to; }
};

enum class jitter_kind { none, uniform, normal };

/// What one link does to the samples that travel on it.
struct link_fault {
  sim_duration delay = sim_duration::from_ns(0);   ///< constant part
  jitter_kind jitter = jitter_kind::none;
  sim_duration jitter_amount = sim_duration::from_ns(0);  ///< uniform: half-width; normal: sigma
  bool reorder = false;       ///< a later sample may overtake an earlier one
  double loss = 0.0;          ///< Bernoulli drop probability
  bool gilbert_elliott = false;
  double p_good_bad = 0.0, p_bad_good = 1.0;  ///< Gilbert–Elliott transitions per sample
  double loss_good = 0.0, loss_bad = 1.0;     ///< drop probability in each state
  std::vector<time_window> down;              ///< link cut (a partition) in these windows
  [[nodiscard]] bool any() const;
  /// Largest delay a sample can get [steps] (bounds the receiver's buffer).
  [[nodiscard]] std::int64_t max_delay_steps(sim_duration step) const;
};

/// Which links a rule applies to.
struct link_selector {
  enum class group { all, neighbours, leader, one } which = group::all;
  int from = 0, to = 0;  ///< for `one`: from = 0 is the leader
  [[nodiscard]] bool matches(link_kind k, int from_id, int to_id) const;
};

struct fault_rule {
  link_selector links;
  link_fault fault;
};

/// What a follower does when an input is missing (dropped, late or cut).
enum class missing_policy {
  hold,       ///< use the newest sample that arrived, however old
  age_limit,  ///< as hold, but a sample older than max_age counts as missing
  drop,       ///< use only a sample that arrived at this step; otherwise drop the term
};
struct missing_data {
  missing_policy policy = missing_policy::hold;
  sim_duration max_age = sim_duration::from_ns(0);  ///< age_limit only
};
const char* to_string(missing_policy p);

struct fault_config {
  std::uint64_t seed = 1;
  std::vector<fault_rule> rules;          ///< in order; a later rule replaces an earlier one for the links both match
  std::vector<time_window> leader_silent; ///< the leader's samples reach nobody in these windows
  [[nodiscard]] bool any() const { return !rules.empty() || !leader_silent.empty(); }
  /// The fault of link (kind, from, to) after every rule (leader silence included).
  [[nodiscard]] link_fault fault_of(link_kind kind, int from, int to) const;
};

/// Counts of one link.
struct link_stats {
  std::uint64_t sent = 0, dropped = 0, cut = 0;  ///< cut: dropped by a down window / silence
  std::int64_t delay_steps_total = 0, delay_steps_max = 0;
  std::uint64_t missing_steps = 0;  ///< steps at which the receiver had no usable sample
};

/// One directed link, receiving side: decides for each sample sent at step s whether it
/// arrives and at which step.
class link_filter {
public:
  link_filter(const link_fault& f, std::uint64_t seed, sim_duration step);
  /// Call once per sample, in increasing s. nullopt: dropped.
  std::optional<std::int64_t> arrival_step(std::int64_t s);
  [[nodiscard]] const link_stats& stats() const { return stats_; }
  link_stats& stats() { return stats_; }

private:
  link_fault f_;
  rng rng_;
  sim_duration step_;
  bool bad_ = false;
  std::int64_t last_arrival_ = 0;
  link_stats stats_;
};

/// A link's samples in flight and the newest one that arrived. P is the payload.
template <class P>
class link_inbox {
public:
  void reserve(std::size_t n) { pending_.reserve(n); }
  /// A sample sent at step s arrives at step `arrival`.
  void push(std::int64_t s, std::int64_t arrival, const P& p) {
    // Kept sorted by arrival (then send step): the receiver takes them in that order.
    auto it = pending_.end();
    while (it != pending_.begin() && (it - 1)->arrival > arrival) --it;
    pending_.insert(it, {s, arrival, p});
  }
  /// The sample to use at step k under `m`, or null if the input is missing.
  const P* at(std::int64_t k, const missing_data& m, sim_duration step) {
    bool fresh = false;
    std::size_t n = 0;
    for (; n < pending_.size() && pending_[n].arrival <= k; ++n) {
      latest_ = pending_[n];  // in arrival order: with reordering an older sample can come last
      fresh = true;
    }
    if (n > 0) pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
    if (!latest_) return nullptr;
    switch (m.policy) {
      case missing_policy::hold: return &latest_->payload;
      case missing_policy::age_limit:
        return (k - latest_->sent) * step.ns() <= m.max_age.ns() ? &latest_->payload : nullptr;
      case missing_policy::drop: return fresh ? &latest_->payload : nullptr;
    }
    return nullptr;
  }

  /// The newest sample that arrived, whatever the policy says of it (null if none yet).
  [[nodiscard]] const P* latest() const { return latest_ ? &latest_->payload : nullptr; }

private:
  struct entry {
    std::int64_t sent, arrival;
    P payload;
  };
  std::vector<entry> pending_;
  std::optional<entry> latest_;
};

/// The inputs of follower `id` through faulty links: offer every sample as it is sent (in
/// step order per link), then ask for the inputs of step k.
class follower_links {
public:
  follower_links(int id, const fault_config& faults, const missing_data& missing, sim_duration step);
  /// What the link did with one offered sample.
  struct outcome {
    std::optional<std::int64_t> delay_steps;  ///< delivered that many steps late; none: dropped
    bool cut = false;                         ///< dropped by a down window / leader silence
  };
  outcome offer_leader(std::int64_t s, const leader_sample& L);
  outcome offer_neighbour(int j, std::int64_t s, const Eigen::Vector2d& x, const Eigen::Vector2d& xd);
  struct leader_input {
    leader_sample sample;  ///< the sample to use (the newest that arrived; zero before any)
    bool present = false;  ///< false: missing under the policy, so its term drops out (b_i = 0)
  };
  /// Neighbour states to use at step k for neighbours `nbs` (0-based indices, weights),
  /// written to `out` (missing ones left out), and the leader's input.
  leader_input inputs(std::int64_t k, std::span<const neighbour> nbs, std::vector<neighbour_state>& out);
  /// Per link: "leader->i" / "j->i" and its counts.
  [[nodiscard]] std::vector<std::pair<std::string, link_stats>> stats() const;

private:
  struct ee {
    Eigen::Vector2d x, xd;
  };
  struct nb_link {
    link_filter filter;
    link_inbox<ee> inbox;
  };
  nb_link& neighbour_link(int j);
  int id_;
  const fault_config* faults_;
  missing_data missing_;
  sim_duration step_;
  link_filter leader_filter_;
  link_inbox<leader_sample> leader_inbox_;
  std::map<int, nb_link> links_;  // by 1-based neighbour id
};

}  // namespace armada
