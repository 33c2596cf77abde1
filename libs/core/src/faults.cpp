#include "armada/faults.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace armada {

namespace {

// Stream ids of the links' random streams (stream_seed(seed, kind_id, from << 32 | to)).
constexpr std::uint64_t neighbour_stream = 0xFA017'0001;
constexpr std::uint64_t leader_stream = 0xFA017'0002;
constexpr std::uint64_t joint_stream = 0xFA017'0003;
constexpr std::uint64_t torque_stream = 0xFA017'0004;
constexpr std::uint64_t estimate_stream = 0xFA017'0005;

/// Standard normal by Box–Muller from our own uniform draws (std::normal_distribution is
/// implementation-defined, so it would differ between standard libraries).
double standard_normal(rng& r) {
  const double u1 = r.uniform(0.0, 1.0);
  const double u2 = r.uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

}  // namespace

std::uint64_t link_seed(std::uint64_t seed, link_kind k, int from, int to) {
  std::uint64_t stream = neighbour_stream;
  switch (k) {
    case link_kind::neighbour: stream = neighbour_stream; break;
    case link_kind::leader: stream = leader_stream; break;
    case link_kind::joint: stream = joint_stream; break;
    case link_kind::torque: stream = torque_stream; break;
    case link_kind::estimate: stream = estimate_stream; break;
  }
  return stream_seed(seed, stream, (static_cast<std::uint64_t>(from) << 32) | static_cast<std::uint32_t>(to));
}

const char* to_string(link_kind k) {
  switch (k) {
    case link_kind::neighbour: return "end_effector";
    case link_kind::leader: return "leader";
    case link_kind::joint: return "joint";
    case link_kind::torque: return "torque";
    case link_kind::estimate: return "estimate";
  }
  return "?";
}

std::string link_name(link_kind k, int from, int to) {
  const std::string i = std::to_string(to);
  switch (k) {
    case link_kind::neighbour: return std::to_string(from) + "->" + i;
    case link_kind::leader: return "leader->" + i;
    case link_kind::joint: return "joint->" + i;
    case link_kind::torque: return "torque->" + i;
    case link_kind::estimate: return "estimate " + std::to_string(from) + "->" + i;
  }
  return "?";
}

const char* to_string(missing_policy p) {
  switch (p) {
    case missing_policy::hold: return "hold";
    case missing_policy::age_limit: return "age_limit";
    case missing_policy::drop: return "drop";
  }
  return "?";
}

bool link_fault::any() const {
  return delay.ns() != 0 || jitter != jitter_kind::none || loss > 0 || gilbert_elliott || !down.empty();
}

std::int64_t link_fault::max_delay_steps(sim_duration step) const {
  std::int64_t worst = delay.ns();
  if (jitter == jitter_kind::uniform) worst += jitter_amount.ns();
  if (jitter == jitter_kind::normal) worst += 4 * jitter_amount.ns();
  return (worst + step.ns() - 1) / step.ns();
}

bool link_selector::matches(link_kind k, int from_id, int to_id) const {
  switch (which) {
    case group::all: return true;
    case group::neighbours: return k == link_kind::neighbour;
    case group::leader: return k == link_kind::leader;
    case group::plant: return k == link_kind::joint || k == link_kind::torque;
    case group::joint: return k == link_kind::joint;
    case group::torque: return k == link_kind::torque;
    case group::estimates: return k == link_kind::estimate;
    case group::one:
      if (kind == link_kind::neighbour || kind == link_kind::leader)
        return (from == 0 ? k == link_kind::leader : k == link_kind::neighbour && from == from_id) && to == to_id;
      return k == kind && from == from_id && to == to_id;
  }
  return false;
}

link_fault fault_config::fault_of(link_kind kind, int from, int to) const {
  link_fault f;
  for (const fault_rule& r : rules)
    if (r.links.matches(kind, from, to)) f = r.fault;
  if (kind == link_kind::leader) f.down.insert(f.down.end(), leader_silent.begin(), leader_silent.end());
  return f;
}

bool fault_config::covers(link_kind kind, int from, int to) const {
  for (const fault_rule& r : rules)
    if (r.links.matches(kind, from, to)) return true;
  return kind == link_kind::leader && !leader_silent.empty();
}

link_filter::link_filter(const link_fault& f, std::uint64_t seed, sim_duration step) : f_(f), rng_(seed), step_(step) {}

std::optional<std::int64_t> link_filter::arrival_step(std::int64_t s) {
  ++stats_.sent;
  // Every sample draws the same numbers in the same order whatever happens to it, so one
  // fault kind never shifts another's random stream.
  const double u_loss = rng_.uniform01();
  const double u_state = rng_.uniform01();
  double jitter = 0;
  if (f_.jitter == jitter_kind::uniform) jitter = (2 * rng_.uniform01() - 1) * static_cast<double>(f_.jitter_amount.ns());
  if (f_.jitter == jitter_kind::normal)
    jitter = std::clamp(standard_normal(rng_), -4.0, 4.0) * static_cast<double>(f_.jitter_amount.ns());
  const sim_time t = sim_time::at_step(s, step_);
  for (const time_window& w : f_.down)
    if (w.contains(t)) {
      ++stats_.dropped;
      ++stats_.cut;
      return std::nullopt;
    }
  double p_loss = f_.loss;
  if (f_.gilbert_elliott) {
    bad_ = bad_ ? !(u_state < f_.p_bad_good) : u_state < f_.p_good_bad;
    p_loss = 1 - (1 - p_loss) * (1 - (bad_ ? f_.loss_bad : f_.loss_good));
  }
  if (u_loss < p_loss) {
    ++stats_.dropped;
    return std::nullopt;
  }
  const double delay_ns = std::max(0.0, static_cast<double>(f_.delay.ns()) + jitter);
  std::int64_t d = static_cast<std::int64_t>(std::llround(delay_ns / static_cast<double>(step_.ns())));
  std::int64_t arrival = s + d;
  if (!f_.reorder) arrival = std::max(arrival, last_arrival_);  // first in, first out
  last_arrival_ = arrival;
  d = arrival - s;
  stats_.delay_steps_total += d;
  stats_.delay_steps_max = std::max(stats_.delay_steps_max, d);
  return arrival;
}

follower_links::follower_links(int id, const fault_config& faults, const missing_data& missing, sim_duration step)
    : id_(id),
      faults_(&faults),
      missing_(missing),
      step_(step),
      leader_(faults, link_kind::leader, 0, id, step),
      joint_(faults, link_kind::joint, id, id, step),
      joint_faulty_(faults.covers(link_kind::joint, id, id)) {}

follower_links::nb_link& follower_links::neighbour_link(int j) {
  auto it = links_.find(j);
  if (it == links_.end()) it = links_.emplace(j, nb_link(*faults_, link_kind::neighbour, j, id_, step_)).first;
  return it->second;
}

follower_links::est_link& follower_links::estimate_link(int j) {
  auto it = estimates_.find(j);
  if (it == estimates_.end()) it = estimates_.emplace(j, est_link(*faults_, link_kind::estimate, j, id_, step_)).first;
  return it->second;
}

follower_links::outcome follower_links::offer_leader(std::int64_t s, const leader_sample& L) { return leader_.offer(s, L); }

follower_links::outcome follower_links::offer_neighbour(int j, std::int64_t s, const Eigen::Vector2d& x, const Eigen::Vector2d& xd) {
  return neighbour_link(j).offer(s, ee{x, xd});
}

follower_links::outcome follower_links::offer_joint(std::int64_t s, const joint_sample& js) {
  if (joint_faulty_) return joint_.offer(s, js);
  joint_offered_ = &js;  // (the caller keeps it until joint() of this step)
  return {0, false};
}

follower_links::outcome follower_links::offer_estimate(int j, std::int64_t s, const exo_vector& v) { return estimate_link(j).offer(s, v); }

const follower_links::leader_input& follower_links::leader(std::int64_t k) {
  if (k == leader_k_) return leader_in_;
  leader_k_ = k;
  leader_in_.present = leader_.at(k, missing_, step_) != nullptr;
  if (const leader_sample* L = leader_.inbox.latest()) leader_in_.sample = *L;
  return leader_in_;
}

follower_links::leader_input follower_links::inputs(std::int64_t k, std::span<const neighbour> nbs,
                                                   std::vector<neighbour_state>& out) {
  out.clear();
  for (const neighbour& nb : nbs)
    if (const ee* e = neighbour_link(nb.index + 1).at(k, missing_, step_)) out.push_back({nb.weight, e->x, e->xd});
  return leader(k);
}

const joint_sample* follower_links::joint(std::int64_t k) {
  if (!joint_faulty_) return std::exchange(joint_offered_, nullptr);
  if (k != joint_k_) {
    joint_k_ = k;
    joint_in_ = joint_.at(k, missing_, step_);
  }
  return joint_in_;
}

void follower_links::estimates(std::int64_t k, std::span<const neighbour> nbs, std::vector<neighbour_estimate>& out) {
  out.clear();
  for (const neighbour& nb : nbs)
    if (const exo_vector* v = estimate_link(nb.index + 1).at(k, missing_, step_)) out.push_back({nb.weight, *v});
}

std::vector<std::pair<std::string, link_stats>> follower_links::stats() const {
  std::vector<std::pair<std::string, link_stats>> s;
  s.emplace_back(link_name(link_kind::leader, 0, id_), leader_.filter.stats());
  for (const auto& [j, l] : links_) s.emplace_back(link_name(link_kind::neighbour, j, id_), l.filter.stats());
  // The joint link and the estimate links only where a rule names them.
  if (joint_faulty_) s.emplace_back(link_name(link_kind::joint, id_, id_), joint_.filter.stats());
  for (const auto& [j, l] : estimates_)
    if (faults_->covers(link_kind::estimate, j, id_)) s.emplace_back(link_name(link_kind::estimate, j, id_), l.filter.stats());
  return s;
}

plant_links::plant_links(int id, const fault_config& faults, const missing_data& missing, sim_duration step)
    : id_(id), missing_(missing), step_(step), torque_(faults, link_kind::torque, id, id, step) {}

std::vector<std::pair<std::string, link_stats>> plant_links::stats() const {
  return {{link_name(link_kind::torque, id_, id_), torque_.filter.stats()}};
}

}  // namespace armada
