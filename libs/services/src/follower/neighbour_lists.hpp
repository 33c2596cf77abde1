#pragma once
/// Follower i's neighbour lists, every topology version as the topology service published
/// them (durable): the neighbours (0-based indices, weights a_ij) and b_i from a step on.
/// Samples that do not fit (another sender, ids out of range, non-finite weights) are
/// refused and counted like every other sample.
#include <map>

#include "armada/graph.hpp"
#include "armada/services/wire.hpp"

namespace armada::svc {

class neighbour_lists {
public:
  struct version {
    std::uint64_t from_step = 0;
    std::vector<neighbour> nbs;
    double b = 0.0;
  };

  neighbour_lists(run_context& ctx, std::uint32_t id)
      : ctx_(&ctx), id_(id), n_(ctx.sc().sim.followers.size()),
        in_(ctx, topics::neighbour_lists, 0, "neighbours", 16) {
    in_.watch("neighbour lists", service_name(service_kind::topology), false);
  }

  /// Takes new lists; `subscribe(j)` for every neighbour j (1-based) a list names.
  template <class F>
  void drain(F&& subscribe) {
    if (complete()) return;  // every version is in: nothing more will come
    in_.drain([&](const armada_NeighbourList& s) -> std::optional<reject> {
      if (s.header.sender_id != topology_sender) return reject::unknown_sender;
      if (s.id != id_) return std::nullopt;
      version v{s.from_step, {}, s.leader_weight};
      const auto ids = dds::view(s.neighbour_ids);
      const auto weights = dds::view(s.neighbour_weights);
      if (ids.size() != weights.size()) return reject::wrong_dimension;
      for (std::size_t m = 0; m < ids.size(); ++m) {
        if (ids[m] < 1 || ids[m] > n_ || ids[m] == id_) return reject::unknown_sender;
        if (!(weights[m] >= 0) || !std::isfinite(weights[m])) return reject::not_finite;
        v.nbs.push_back({static_cast<int>(ids[m]) - 1, weights[m]});
      }
      if (!(s.leader_weight >= 0) || !std::isfinite(s.leader_weight)) return reject::not_finite;
      count_ = std::max(count_, s.version_count);
      for (const neighbour& nb : v.nbs) subscribe(static_cast<std::uint32_t>(nb.index + 1));
      if (versions_.emplace(s.topology_version, std::move(v)).second)
        ctx_->log().info("neighbour list version {} (from step {})", s.topology_version, s.from_step);
      return std::nullopt;
    });
  }
  /// Every version has come (the list of step 0 and as many as the topology announced).
  bool complete() const { return count_ > 0 && versions_.size() >= count_ && at(0); }
  /// The list in force at step k (null before any).
  const version* at(std::uint64_t k) const {
    const version* best = nullptr;
    for (const auto& [ver, v] : versions_)
      if (v.from_step <= k) best = &v;
    return best;
  }
  /// Whether the list of step k names follower j (1-based).
  bool lists(std::uint64_t k, std::uint32_t j) const {
    const version* v = at(k);
    if (!v) return false;
    for (const neighbour& nb : v->nbs)
      if (static_cast<std::uint32_t>(nb.index + 1) == j) return true;
    return false;
  }

private:
  run_context* ctx_;
  std::uint32_t id_;
  std::size_t n_;
  inbox<armada_NeighbourList> in_;
  std::map<std::uint32_t, version> versions_;  // by topology version
  std::uint32_t count_ = 0;
};

}  // namespace armada::svc
