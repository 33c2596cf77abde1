// The scenario's graph: the adjacency matrix and leader weights (or H), their changes over
// the run, and P.
#include "armada/graph.hpp"
#include "sections.hpp"

namespace armada::scenario_parse {
namespace {

/// Rows with more than limits::max_neighbours entries a_ij > 0, refused at `f`.
void check_neighbours(const field& f, const Eigen::MatrixXd& adjacency) {
  for (Eigen::Index i = 0; i < adjacency.rows(); ++i) {
    const auto k = (adjacency.row(i).array() > 0.0).count();
    if (k > limits::max_neighbours)
      f.fail("follower " + std::to_string(i + 1) + " receives " + std::to_string(k) + " followers; at most " +
             std::to_string(limits::max_neighbours) + " (max_neighbours, the wire's neighbour list) are supported");
  }
}

}  // namespace

Eigen::Index parse_graph_section(const field& g, scenario& sc) {
  g.allow_keys({"adjacency", "leader_weights", "H", "P", "changes"});
  const auto max_n = static_cast<std::size_t>(limits::max_followers);
  auto parse_graph = [&](const field& gf) {
    if (gf.has("H")) {
      if (gf.has("adjacency") || gf.has("leader_weights")) gf["H"].fail("give either H or adjacency + leader_weights, not both");
      const field h = gf["H"];
      const network_graph ng = with_field(h, [&] { return network_graph::from_H(h.as_matrix(max_n)); });
      check_neighbours(h, ng.adjacency());
      return ng;
    }
    const field a = gf["adjacency"];
    const Eigen::MatrixXd A = a.as_matrix(max_n);
    const field bf = gf["leader_weights"];
    if (bf.is_seq() && bf.size() > max_n)
      bf.fail("has " + std::to_string(bf.size()) + " entries, at most " + std::to_string(max_n) + " followers are allowed");
    const Eigen::VectorXd b = bf.as_vector();
    const network_graph ng = with_field(gf, [&] { return network_graph(A, b); });
    check_neighbours(a, ng.adjacency());
    return ng;
  };
  const network_graph graph = parse_graph(g);
  if (auto ch = g.optional("changes")) {
    if (!ch->is_seq() || ch->size() == 0)
      ch->fail_value("must be a non-empty list of {at, adjacency, leader_weights} or {at, H} (remove the key for none)");
    if (ch->size() > static_cast<std::size_t>(limits::max_graph_changes))
      ch->fail("at most " + std::to_string(limits::max_graph_changes) + " topology changes");
    sim_duration last = sim_duration::from_ns(0);
    for (std::size_t i = 0; i < ch->size(); ++i) {
      const field c = ch->at(i);
      c.allow_keys({"at", "adjacency", "leader_weights", "H"});
      graph_change gc;
      gc.at = c["at"].as_duration();
      if (gc.at <= last) c["at"].fail_value("changes must come in increasing time, after 0");
      if (gc.at % sc.sim.step != 0) c["at"].fail_value("must be a whole multiple of time.step");
      if (gc.at >= sc.sim.duration) c["at"].fail_value("must be before the end of the run");
      last = gc.at;
      const network_graph ng = parse_graph(c);
      if (ng.size() != graph.size())
        c.fail("has " + std::to_string(ng.size()) + " followers, the graph has " + std::to_string(graph.size()));
      gc.adjacency = ng.adjacency();
      gc.leader_weights = ng.leader_weights();
      sc.sim.graph_changes.push_back(std::move(gc));
    }
  }
  sc.sim.adjacency = graph.adjacency();
  sc.sim.leader_weights = graph.leader_weights();
  const auto N = static_cast<Eigen::Index>(graph.size());
  if (auto p = g.optional("P")) {
    sc.P_given = true;
    if (p->is_scalar()) sc.P = p->as_positive() * Eigen::MatrixXd::Identity(N, N);
    else if (p->is_seq() && p->size() > 0 && p->at(0).is_seq()) sc.P = p->as_matrix(max_n);
    else if (p->is_seq()) sc.P = p->as_vector(N).asDiagonal();
    else p->fail_value("must be a number, a list of " + std::to_string(N) + " diagonal entries or a " + std::to_string(N) + "x" +
                       std::to_string(N) + " matrix");
    if (sc.P.rows() != N || sc.P.cols() != N)
      p->fail_value("must be " + std::to_string(N) + "x" + std::to_string(N));
    if (!sc.P.isDiagonal(0.0))
      p->fail("must be diagonal: an off-diagonal P_ij would need follower j's error at follower i (not distributed)");
    if ((sc.P.diagonal().array() <= 0.0).any()) p->fail_value("diagonal entries must be > 0");
  } else {
    sc.P = graph.stabilising_P();
  }
  return N;
}

}  // namespace armada::scenario_parse
