#pragma once
/// Communication faults on directed links, applied on the receiving side, in simulated
/// time, and the same in-process (`armada simulate`) and over DDS: what a follower sees of
/// its neighbours' end-effector states, of the leader's state, of its own plant's joint
/// state and of its neighbours' leader estimates at step k, and what a plant sees of its
/// controller's torque.
///
/// A link is (kind, from, to): a neighbour link j -> i (from = j, to = i, 1-based), the
/// leader link 0 -> i, plant i's joint-state link and torque link (from = to = i), or
/// follower j's leader-estimate link j -> i. Each link has its own random stream, seeded
/// from (seed, kind, from, to), and draws exactly once per sample sent, in step order, so
/// a run is the same bit for bit whatever the transport and the machine load.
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
#include "armada/observer.hpp"
#include "armada/limits.hpp"
#include "armada/rng.hpp"
#include "armada/sim_time.hpp"

namespace armada {

enum class link_kind {
  neighbour,  ///< j -> i: plant j's end-effector state to follower i
  leader,     ///< 0 -> i: the leader's state to follower i
  joint,      ///< i -> i: plant i's joint state to follower i
  torque,     ///< i -> i: follower i's torque to plant i
  estimate,   ///< j -> i: follower j's leader estimate to follower i (the leader observer)
};
const char* to_string(link_kind k);
/// A link's name in statistics and summaries: "leader->i", "j->i", "joint->i",
/// "torque->i", "estimate j->i".
std::string link_name(link_kind k, int from, int to);

/// Joint-space vectors of a link's samples, in fixed storage (no heap per sample).
using joint_vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, limits::max_joints, 1>;
/// Plant i's joint state of one step, as sent (JointState_i).
struct joint_sample {
  joint_vector q, qd;
  bool diverged = false;  ///< the plant stopped integrating
};
/// Follower i's torque of one step, as sent (TorqueCommand_i).
struct torque_sample {
  joint_vector tau;
  bool diverged = false;  ///< the controller diverged: do not integrate
};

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
  /// all: every link; plant: the joint and torque links; joint, torque, estimates: those.
  enum class group { all, neighbours, leader, one, plant, joint, torque, estimates } which = group::all;
  int from = 0, to = 0;  ///< for `one`: from = 0 is the leader (kind neighbour); joint, torque: from = to = i
  link_kind kind = link_kind::neighbour;  ///< for `one`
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
  /// Whether a rule names link (kind, from, to) (even with no effect, as a sweep's zero
  /// cell): the joint, torque and estimate links exist (and report) only then.
  [[nodiscard]] bool covers(link_kind kind, int from, int to) const;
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

/// What a link did with one offered sample.
struct link_outcome {
  std::optional<std::int64_t> delay_steps;  ///< delivered that many steps late; none: dropped
  bool cut = false;                         ///< dropped by a down window / leader silence
};

/// The seed of link (kind, from, to)'s random stream.
std::uint64_t link_seed(std::uint64_t seed, link_kind k, int from, int to);

/// One link with its fault model and its samples in flight (payload P).
template <class P>
struct faulty_link {
  faulty_link(const fault_config& faults, link_kind kind, int from, int to, sim_duration step)
      : filter(faults.fault_of(kind, from, to), link_seed(faults.seed, kind, from, to), step) {
    inbox.reserve(static_cast<std::size_t>(faults.fault_of(kind, from, to).max_delay_steps(step) + 2));
  }
  link_outcome offer(std::int64_t s, const P& p) {
    const std::uint64_t cut = filter.stats().cut;
    const auto a = filter.arrival_step(s);
    if (a) inbox.push(s, *a, p);
    return {a ? std::optional<std::int64_t>(*a - s) : std::nullopt, filter.stats().cut != cut};
  }
  /// The sample to use at step k under `m` (null: missing, counted). Call once per step.
  const P* at(std::int64_t k, const missing_data& m, sim_duration step) {
    const P* p = inbox.at(k, m, step);
    if (!p) ++filter.stats().missing_steps;
    return p;
  }
  link_filter filter;
  link_inbox<P> inbox;
};

/// The inputs of follower `id` through faulty links: offer every sample as it is sent (in
/// step order per link), then ask for the inputs of step k (each at most once per step).
class follower_links {
public:
  follower_links(int id, const fault_config& faults, const missing_data& missing, sim_duration step);
  using outcome = link_outcome;
  outcome offer_leader(std::int64_t s, const leader_sample& L);
  outcome offer_neighbour(int j, std::int64_t s, const Eigen::Vector2d& x, const Eigen::Vector2d& xd);
  outcome offer_joint(std::int64_t s, const joint_sample& js);
  outcome offer_estimate(int j, std::int64_t s, const exo_vector& v);
  struct leader_input {
    leader_sample sample;  ///< the sample to use (the newest that arrived; zero before any)
    bool present = false;  ///< false: missing under the policy, so its term drops out (b_i = 0)
  };
  /// Neighbour states to use at step k for neighbours `nbs` (0-based indices, weights),
  /// written to `out` (missing ones left out), and the leader's input.
  leader_input inputs(std::int64_t k, std::span<const neighbour> nbs, std::vector<neighbour_state>& out);
  /// The leader's input at step k (the same for the law and the observer at one step).
  const leader_input& leader(std::int64_t k);
  /// The joint state the law uses at step k (null: none under the policy).
  const joint_sample* joint(std::int64_t k);
  /// The neighbours' estimates to use at step k (missing ones left out).
  void estimates(std::int64_t k, std::span<const neighbour> nbs, std::vector<neighbour_estimate>& out);
  /// Per link: "leader->i", "j->i", "joint->i", "estimate j->i" and its counts.
  [[nodiscard]] std::vector<std::pair<std::string, link_stats>> stats() const;

private:
  struct ee {
    Eigen::Vector2d x, xd;
  };
  using nb_link = faulty_link<ee>;
  using est_link = faulty_link<exo_vector>;
  nb_link& neighbour_link(int j);
  est_link& estimate_link(int j);
  int id_;
  const fault_config* faults_;
  missing_data missing_;
  sim_duration step_;
  faulty_link<leader_sample> leader_;
  faulty_link<joint_sample> joint_;
  std::map<int, nb_link> links_;       // by 1-based neighbour id
  std::map<int, est_link> estimates_;  // by 1-based neighbour id
  std::int64_t leader_k_ = -1;         // the step leader() answered last
  leader_input leader_in_;
  bool joint_faulty_ = false;  // without a fault the joint state passes straight through
  std::int64_t joint_k_ = -1;
  const joint_sample* joint_in_ = nullptr;
  const joint_sample* joint_offered_ = nullptr;
};

/// What plant `id` sees of its controller's torque through the torque link: offer each
/// torque as it is sent, then ask for the one to apply over [t_k, t_k+1) at step k under the
/// plant's missing-torque policy (missing: zero torque, a drive's safe torque off).
class plant_links {
public:
  plant_links(int id, const fault_config& faults, const missing_data& missing, sim_duration step);
  link_outcome offer(std::int64_t s, const torque_sample& tau) { return torque_.offer(s, tau); }
  /// The torque to apply from step k on (null: none under the policy). Once per step.
  const torque_sample* at(std::int64_t k) { return torque_.at(k, missing_, step_); }
  [[nodiscard]] std::vector<std::pair<std::string, link_stats>> stats() const;

private:
  int id_;
  missing_data missing_;
  sim_duration step_;
  faulty_link<torque_sample> torque_;
};

}  // namespace armada
