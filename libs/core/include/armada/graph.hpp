#pragma once
/// Communication graph of N followers and one leader (index 0 in the paper).
///
/// a_ij > 0 means follower i receives follower j's state (edge j -> i); b_i > 0 means
/// follower i receives the leader's state. H = L + B with L the Laplacian of A
/// (l_ii = sum_k a_ik, l_ij = -a_ij) and B = diag(b). Follower indices are 0-based here;
/// messages and user-facing text use 1-based ids.
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "armada/error.hpp"

namespace armada {

/// network_graph's refusal of a graph without a directed spanning tree rooted at the
/// leader; carries what was computed, so that `validate` can print it.
class no_spanning_tree_error : public input_error {
public:
  no_spanning_tree_error(const std::string& what, std::vector<int> unreachable)
      : input_error(what), unreachable_(std::move(unreachable)) {}
  /// 0-based indices of the followers the leader cannot reach (never empty).
  const std::vector<int>& unreachable() const { return unreachable_; }

private:
  std::vector<int> unreachable_;
};

struct neighbour {
  int index;      ///< 0-based follower index of the sender
  double weight;  ///< a_ij > 0
};

class network_graph {
public:
  /// Validates and stores the graph. Throws input_error if A is not square N x N, b has
  /// not N entries, any value is not finite or negative, A has a non-zero diagonal, or
  /// some follower cannot be reached from the leader along directed edges (the message
  /// names every unreachable follower by its 1-based id; no_spanning_tree_error).
  network_graph(Eigen::MatrixXd adjacency, Eigen::VectorXd leader_weights);
  /// Builds the graph from H = L + B. Throws input_error if H is not of that form.
  static network_graph from_H(const Eigen::MatrixXd& H);

  int size() const { return static_cast<int>(b_.size()); }
  const Eigen::MatrixXd& adjacency() const { return a_; }
  const Eigen::VectorXd& leader_weights() const { return b_; }
  Eigen::MatrixXd laplacian() const;
  Eigen::MatrixXd H() const;
  /// Followers that follower i listens to, in increasing index order.
  std::vector<neighbour> neighbours(int i) const;

  /// A positive diagonal P with P H + H^T P > 0, built from xi = H^-1 1 and
  /// eta = H^-T 1 as P = diag(eta_i / xi_i) (H is a non-singular M-matrix when the leader
  /// reaches every follower).
  Eigen::MatrixXd stabilising_P() const;
  /// Eigenvalues (ascending) of P H + H^T P.
  Eigen::VectorXd lyapunov_eigenvalues(const Eigen::MatrixXd& P) const;

  /// Returns the 0-based indices of followers not reachable from the leader.
  static std::vector<int> unreachable(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& leader_weights);

private:
  Eigen::MatrixXd a_;
  Eigen::VectorXd b_;
};

class rng;
/// A random graph of n followers with a directed spanning tree rooted at the leader: a
/// random tree (each follower, in a random order, hears one earlier follower; only the
/// first hears the leader), plus each other directed edge with probability `extra`.
/// Weights are uniform in [0.2, 2].
network_graph random_spanning_graph(rng& r, int n, double extra);

/// "1, 3 and 4"-style listing of 1-based ids for error messages.
std::string format_ids(const std::vector<int>& zero_based);

}  // namespace armada
