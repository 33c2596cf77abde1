// Graph math: H = L + B, spanning trees, P with P H + H^T P > 0.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "armada/error.hpp"
#include "armada/graph.hpp"
#include "armada/rng.hpp"

namespace armada {
namespace {

Eigen::MatrixXd paper_H() {
  Eigen::MatrixXd H(4, 4);
  H << 1, 0, 0, 0, 0, 2, 0, -1, 0, -1, 1, 0, -1, 0, -1, 2;
  return H;
}

TEST(Graph, PaperHDecomposesIntoErrataEdges) {
  const auto g = network_graph::from_H(paper_H());
  EXPECT_EQ(g.leader_weights(), Eigen::Vector4d(1, 1, 0, 0));
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4);
  A(1, 3) = 1;  // 2 <- 4
  A(2, 1) = 1;  // 3 <- 2
  A(3, 0) = 1;  // 4 <- 1
  A(3, 2) = 1;  // 4 <- 3
  EXPECT_EQ(g.adjacency(), A);
  EXPECT_EQ(g.H(), paper_H());
  ASSERT_EQ(g.neighbours(3).size(), 2u);
  EXPECT_EQ(g.neighbours(3)[0].index, 0);
  EXPECT_EQ(g.neighbours(3)[1].index, 2);
}

TEST(Graph, PaperPGivesErrataEigenvalues) {
  const auto g = network_graph::from_H(paper_H());
  const Eigen::VectorXd ev = g.lyapunov_eigenvalues(9.5 * Eigen::MatrixXd::Identity(4, 4));
  const Eigen::Vector4d expected(7.83, 17.80, 39.20, 49.17);  // docs/paper-errata.md E6
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(ev[k], expected[k], 0.006) << k;
}

TEST(Graph, LaplacianRowsSumToZero) {
  rng r(5);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 2 + static_cast<int>(r.next() % 10);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (i != j && r.uniform01() < 0.4) A(i, j) = r.uniform(0.1, 3);
    Eigen::VectorXd b = Eigen::VectorXd::Constant(n, 1.0);
    const network_graph g(A, b);
    EXPECT_LT(g.laplacian().rowwise().sum().norm(), 1e-12);
    EXPECT_LT((g.H() - g.laplacian() - Eigen::MatrixXd(b.asDiagonal())).norm(), 1e-12);
  }
}

TEST(Graph, StabilisingPMakesLyapunovMatrixPositive) {
  rng r(17);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(r.next() % 30);
    const auto g = random_spanning_graph(r, n, trial % 2 ? 0.1 : 0.0);
    EXPECT_TRUE(network_graph::unreachable(g.adjacency(), g.leader_weights()).empty());
    const Eigen::MatrixXd P = g.stabilising_P();
    EXPECT_TRUE((P.diagonal().array() > 0).all());
    EXPECT_GT(g.lyapunov_eigenvalues(P).minCoeff(), 0.0) << "trial " << trial << " n " << n;
  }
}

TEST(Graph, DetectsMissingSpanningTreeAndNamesEveryUnreachableFollower) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(5, 5);
  A(1, 0) = 1;  // 2 <- 1
  A(3, 4) = 1;  // 4 <- 5
  A(4, 3) = 1;  // 5 <- 4 : a cycle the leader never reaches
  A(2, 3) = 1;  // 3 <- 4
  const Eigen::VectorXd b = (Eigen::VectorXd(5) << 1, 0, 0, 0, 0).finished();
  try {
    network_graph g(A, b);
    FAIL() << "expected input_error";
  } catch (const input_error& e) {
    EXPECT_NE(std::string(e.what()).find("followers 3, 4 and 5 cannot be reached from the leader"), std::string::npos) << e.what();
  }
  EXPECT_EQ(network_graph::unreachable(A, b), (std::vector<int>{2, 3, 4}));
  A(3, 1) = 1;  // 4 <- 2 closes the gap
  EXPECT_TRUE(network_graph::unreachable(A, b).empty());
  EXPECT_NO_THROW(network_graph(A, b));
  // No follower hears the leader at all.
  EXPECT_THROW(network_graph(A, Eigen::VectorXd::Zero(5)), input_error);
}

TEST(Graph, RejectsMalformedMatrices) {
  EXPECT_THROW(network_graph(Eigen::MatrixXd::Zero(2, 3), Eigen::VectorXd::Ones(2)), input_error);
  EXPECT_THROW(network_graph(Eigen::MatrixXd::Zero(3, 3), Eigen::VectorXd::Ones(2)), input_error);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2, 2);
  A(0, 0) = 1;
  EXPECT_THROW(network_graph(A, Eigen::VectorXd::Ones(2)), input_error);
  A(0, 0) = 0;
  A(0, 1) = -1;
  EXPECT_THROW(network_graph(A, Eigen::VectorXd::Ones(2)), input_error);
  A(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(network_graph(A, Eigen::VectorXd::Ones(2)), input_error);
  Eigen::MatrixXd H(2, 2);
  H << 1, 0.5, 0, 1;  // positive off-diagonal
  EXPECT_THROW(network_graph::from_H(H), input_error);
  H << 1, -2, 0, 1;  // negative row sum
  EXPECT_THROW(network_graph::from_H(H), input_error);
}

}  // namespace
}  // namespace armada
