// The topology service: publishes every follower's neighbour list and leader weight of
// every topology version (the scenario's graph from step 0, each graph change from its
// step), all at once and durable, so that every follower knows every version, and every
// neighbour it will ever need, before the first step.
#include "services.hpp"

namespace armada::svc {

namespace {

class topology final : public component {
  run_context& ctx_;  // its DDS side
public:
  explicit topology(run_context& ctx) : component(ctx), ctx_(ctx), w_(ctx, topics::neighbour_lists) {
    const simulation_config& sim = ctx.sc().sim;
    versions_.emplace_back(0, network_graph(sim.adjacency, sim.leader_weights));
    for (const graph_change& c : sim.graph_changes)
      versions_.emplace_back(static_cast<std::uint64_t>(c.at / sim.step), network_graph(c.adjacency, c.leader_weights));
  }

  std::optional<double> phase() const override { return std::nullopt; }
  std::int64_t last_step() const override { return -1; }  // no steps: it publishes once, at its start
  bool prepare() override { return true; }
  std::optional<std::int64_t> join(const join_point& at) override {
    publish();
    if (at.restart)
      ctx_.event(armada_EVENT_RESTARTED, fmt::format("topology restarted at step {}: neighbour lists published again", at.step), 0, 0.0,
                 static_cast<std::uint64_t>(std::max<std::int64_t>(0, at.step)));
    else  // every service announces itself (docs/protocol.md: how a run counts an external one as there)
      ctx_.event(armada_EVENT_STARTED, fmt::format("topology started ({} neighbour-list versions)", versions_.size()));
    return 0;
  }
  void drain() override {}
  bool ready(std::int64_t) override { return false; }
  void step(std::int64_t) override {}
  bool finish(steady_clock::duration) override { return true; }

private:
  void publish() {
    std::vector<std::uint32_t> ids;
    std::vector<double> weights;
    for (std::size_t v = 0; v < versions_.size(); ++v) {
      const auto& [from, g] = versions_[v];
      for (int i = 0; i < g.size(); ++i) {
        ids.clear();
        weights.clear();
        for (const auto& nb : g.neighbours(i)) {
          ids.push_back(static_cast<std::uint32_t>(nb.index + 1));
          weights.push_back(nb.weight);
        }
        armada_NeighbourList s{};
        s.header = ctx_.header(static_cast<std::int64_t>(from));
        s.id = static_cast<std::uint32_t>(i + 1);
        dds::borrow(s.neighbour_ids, std::span<const std::uint32_t>(ids));
        dds::borrow(s.neighbour_weights, std::span<const double>(weights));
        s.leader_weight = g.leader_weights()[i];
        s.topology_version = static_cast<std::uint32_t>(v + 1);
        s.from_step = from;
        s.version_count = static_cast<std::uint32_t>(versions_.size());
        w_.write(s);
      }
      ctx_.event(armada_EVENT_TOPOLOGY_CHANGED,
                 fmt::format("published neighbour lists of {} followers, version {} from step {}", g.size(), v + 1, from), 0,
                 static_cast<double>(v + 1), from);
    }
  }

  out_port<armada_NeighbourList> w_;
  std::vector<std::pair<std::uint64_t, network_graph>> versions_;
};

}  // namespace

std::unique_ptr<component> make_topology_service(run_context& ctx) { return std::make_unique<topology>(ctx); }

}  // namespace armada::svc
