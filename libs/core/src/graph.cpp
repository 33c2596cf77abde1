#include "armada/graph.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <deque>
#include <sstream>

#include "armada/error.hpp"
#include "armada/rng.hpp"

namespace armada {

std::string format_ids(const std::vector<int>& ids) {
  std::ostringstream os;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    if (k > 0) os << (k + 1 == ids.size() ? " and " : ", ");
    os << ids[k] + 1;
  }
  return os.str();
}

std::vector<int> network_graph::unreachable(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  const int n = static_cast<int>(b.size());
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  std::deque<int> todo;
  for (int i = 0; i < n; ++i)
    if (b[i] > 0.0) { seen[static_cast<std::size_t>(i)] = true; todo.push_back(i); }
  while (!todo.empty()) {
    const int j = todo.front();
    todo.pop_front();
    for (int i = 0; i < n; ++i)
      if (!seen[static_cast<std::size_t>(i)] && a(i, j) > 0.0) { seen[static_cast<std::size_t>(i)] = true; todo.push_back(i); }
  }
  std::vector<int> out;
  for (int i = 0; i < n; ++i)
    if (!seen[static_cast<std::size_t>(i)]) out.push_back(i);
  return out;
}

network_graph::network_graph(Eigen::MatrixXd adjacency, Eigen::VectorXd leader_weights)
    : a_(std::move(adjacency)), b_(std::move(leader_weights)) {
  const auto n = b_.size();
  if (n < 1) throw input_error("graph: at least one follower is needed");
  if (a_.rows() != a_.cols())
    throw input_error("graph: adjacency must be square, got " + std::to_string(a_.rows()) + "x" + std::to_string(a_.cols()));
  if (a_.rows() != n)
    throw input_error("graph: adjacency is " + std::to_string(a_.rows()) + "x" + std::to_string(a_.cols()) +
                      " but there are " + std::to_string(n) + " leader weights");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(b_[i]) || b_[i] < 0.0)
      throw input_error("graph: leader weight b_" + std::to_string(i + 1) + " must be finite and >= 0, got " +
                        std::to_string(b_[i]));
    for (Eigen::Index j = 0; j < n; ++j) {
      const double v = a_(i, j);
      const std::string at = "graph: adjacency a_" + std::to_string(i + 1) + "," + std::to_string(j + 1);
      if (!std::isfinite(v) || v < 0.0) throw input_error(at + " must be finite and >= 0, got " + std::to_string(v));
      if (i == j && v != 0.0) throw input_error(at + " is on the diagonal and must be 0, got " + std::to_string(v));
    }
  }
  const auto lost = unreachable(a_, b_);
  if (!lost.empty())
    throw no_spanning_tree_error("graph: no directed spanning tree rooted at the leader; follower" +
                                     std::string(lost.size() > 1 ? "s " : " ") + format_ids(lost) + " cannot be reached from the leader",
                                 lost);
}

network_graph network_graph::from_H(const Eigen::MatrixXd& H) {
  if (H.rows() != H.cols())
    throw input_error("graph: H must be square, got " + std::to_string(H.rows()) + "x" + std::to_string(H.cols()));
  const auto n = H.rows();
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double row = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!std::isfinite(H(i, j))) throw input_error("graph: H entry (" + std::to_string(i + 1) + "," + std::to_string(j + 1) + ") is not finite");
      if (i != j) {
        if (H(i, j) > 0.0)
          throw input_error("graph: H off-diagonal entry (" + std::to_string(i + 1) + "," + std::to_string(j + 1) +
                            ") must be <= 0, got " + std::to_string(H(i, j)));
        a(i, j) = -H(i, j);
      }
      row += H(i, j);
    }
    // Row sums of L vanish, so the row sum of H is b_i; allow for rounding in the input.
    if (row < -1e-12)
      throw input_error("graph: H row " + std::to_string(i + 1) + " sums to " + std::to_string(row) +
                        " (the leader weight b_i), which must be >= 0");
    b[i] = std::fabs(row) < 1e-12 ? 0.0 : row;
  }
  return network_graph(std::move(a), std::move(b));
}

Eigen::MatrixXd network_graph::laplacian() const {
  Eigen::MatrixXd L = -a_;
  for (Eigen::Index i = 0; i < a_.rows(); ++i) L(i, i) = a_.row(i).sum();
  return L;
}

Eigen::MatrixXd network_graph::H() const {
  Eigen::MatrixXd h = laplacian();
  h.diagonal() += b_;
  return h;
}

std::vector<neighbour> network_graph::neighbours(int i) const {
  std::vector<neighbour> out;
  for (int j = 0; j < size(); ++j)
    if (a_(i, j) > 0.0) out.push_back({j, a_(i, j)});
  return out;
}

Eigen::MatrixXd network_graph::stabilising_P() const {
  const Eigen::MatrixXd h = H();
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(h);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(size());
  const Eigen::VectorXd xi = lu.solve(ones);
  const Eigen::VectorXd eta = lu.transpose().solve(ones);
  ARMADA_INVARIANT((xi.array() > 0.0).all() && (eta.array() > 0.0).all());
  return (eta.array() / xi.array()).matrix().asDiagonal();
}

Eigen::VectorXd network_graph::lyapunov_eigenvalues(const Eigen::MatrixXd& P) const {
  if (P.rows() != size() || P.cols() != size())
    throw input_error("graph: P must be " + std::to_string(size()) + "x" + std::to_string(size()));
  const Eigen::MatrixXd h = H();
  const Eigen::MatrixXd Q = P * h + h.transpose() * P;
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (Q + Q.transpose()), Eigen::EigenvaluesOnly).eigenvalues();
}

network_graph random_spanning_graph(rng& r, int n, double extra) {
  const auto N = static_cast<std::size_t>(n);
  std::vector<int> order(N);
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  for (std::size_t i = N - 1; i > 0; --i) std::swap(order[i], order[r.next() % (i + 1)]);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t k = 1; k < N; ++k) A(order[k], order[r.next() % k]) = r.uniform(0.2, 2);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i != j && r.uniform01() < extra) A(i, j) = r.uniform(0.2, 2);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  b[order[0]] = r.uniform(0.5, 2);
  return network_graph(A, b);
}

}  // namespace armada
