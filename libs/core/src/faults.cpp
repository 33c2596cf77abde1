#include "armada/faults.hpp"

#include <algorithm>
#include <cmath>

namespace armada {

namespace {

// Stream ids of the links' random streams (stream_seed(seed, kind_id, from << 32 | to)).
constexpr std::uint64_t neighbour_stream = 0xFA017'0001;
constexpr std::uint64_t leader_stream = 0xFA017'0002;

std::uint64_t link_seed(std::uint64_t seed, link_kind k, int from, int to) {
  return stream_seed(seed, k == link_kind::neighbour ? neighbour_stream : leader_stream,
                     (static_cast<std::uint64_t>(from) << 32) | static_cast<std::uint32_t>(to));
}

/// Standard normal by Box–Muller from our own uniform draws (std::normal_distribution is
/// implementation-defined, so it would differ between standard libraries).
double standard_normal(rng& r) {
  const double u1 = r.uniform(0.0, 1.0);
  const double u2 = r.uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

}  // namespace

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
    case group::one:
      return (from == 0 ? k == link_kind::leader : k == link_kind::neighbour && from == from_id) && to == to_id;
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
      leader_filter_(faults.fault_of(link_kind::leader, 0, id), link_seed(faults.seed, link_kind::leader, 0, id), step) {
  leader_inbox_.reserve(static_cast<std::size_t>(faults.fault_of(link_kind::leader, 0, id).max_delay_steps(step) + 2));
}

follower_links::nb_link& follower_links::neighbour_link(int j) {
  auto it = links_.find(j);
  if (it == links_.end()) {
    const link_fault f = faults_->fault_of(link_kind::neighbour, j, id_);
    it = links_.emplace(j, nb_link{link_filter(f, link_seed(faults_->seed, link_kind::neighbour, j, id_), step_), {}}).first;
    it->second.inbox.reserve(static_cast<std::size_t>(f.max_delay_steps(step_) + 2));
  }
  return it->second;
}

follower_links::outcome follower_links::offer_leader(std::int64_t s, const leader_sample& L) {
  const std::uint64_t cut = leader_filter_.stats().cut;
  const auto a = leader_filter_.arrival_step(s);
  if (a) leader_inbox_.push(s, *a, L);
  return {a ? std::optional<std::int64_t>(*a - s) : std::nullopt, leader_filter_.stats().cut != cut};
}

follower_links::outcome follower_links::offer_neighbour(int j, std::int64_t s, const Eigen::Vector2d& x, const Eigen::Vector2d& xd) {
  nb_link& l = neighbour_link(j);
  const std::uint64_t cut = l.filter.stats().cut;
  const auto a = l.filter.arrival_step(s);
  if (a) l.inbox.push(s, *a, ee{x, xd});
  return {a ? std::optional<std::int64_t>(*a - s) : std::nullopt, l.filter.stats().cut != cut};
}

follower_links::leader_input follower_links::inputs(std::int64_t k, std::span<const neighbour> nbs,
                                                   std::vector<neighbour_state>& out) {
  out.clear();
  for (const neighbour& nb : nbs) {
    nb_link& l = neighbour_link(nb.index + 1);
    if (const ee* e = l.inbox.at(k, missing_, step_)) out.push_back({nb.weight, e->x, e->xd});
    else ++l.filter.stats().missing_steps;
  }
  leader_input in;
  in.present = leader_inbox_.at(k, missing_, step_) != nullptr;
  if (!in.present) ++leader_filter_.stats().missing_steps;
  if (const leader_sample* L = leader_inbox_.latest()) in.sample = *L;
  return in;
}

std::vector<std::pair<std::string, link_stats>> follower_links::stats() const {
  std::vector<std::pair<std::string, link_stats>> s;
  s.emplace_back("leader->" + std::to_string(id_), leader_filter_.stats());
  for (const auto& [j, l] : links_) s.emplace_back(std::to_string(j) + "->" + std::to_string(id_), l.filter.stats());
  return s;
}

}  // namespace armada
