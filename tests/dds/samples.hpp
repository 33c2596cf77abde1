#pragma once
// Example samples of every armada type, with sequences of differing lengths that
// borrow from owned storage, and field-by-field comparison.
#include "armada/dds/sequence.hpp"
#include "armada/dds/types.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <span>
#include <type_traits>
#include <vector>

namespace armada::dds::test {

inline armada_SampleHeader make_header(std::uint32_t sender, std::uint64_t step) {
  return {0xABCDEF0123456789ull, sender, step, static_cast<std::int64_t>(step) * 1'000'000 - 5};
}

inline void expect_same(const armada_SampleHeader& a, const armada_SampleHeader& b) {
  EXPECT_EQ(a.run_id, b.run_id);
  EXPECT_EQ(a.sender_id, b.sender_id);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.t_ns, b.t_ns);
}

template <dds_sequence S>
void expect_same(const S& a, const S& b) {
  const auto va = view(a);
  const auto vb = view(b);
  ASSERT_EQ(va.size(), vb.size());
  for (std::size_t i = 0; i < va.size(); ++i) {
    EXPECT_EQ(va[i], vb[i]) << "element " << i;
  }
}

/// Owns the storage a sample's sequences borrow; `make(id, step)` builds a sample.
template <class T>
struct example;

template <>
struct example<armada_LeaderState> {
  std::vector<double> x{0.5, -0.25}, v{1.0, 2.0}, a{-3.0, 4.5};
  armada_LeaderState make(std::uint32_t, std::uint64_t step) {
    armada_LeaderState s{};
    s.header = make_header(armada_LEADER_ID, step);
    borrow(s.x_d, std::span<const double>(x));
    borrow(s.xd_dot, std::span<const double>(v));
    borrow(s.xd_ddot, std::span<const double>(a));
    return s;
  }
  static void expect_same(const armada_LeaderState& p, const armada_LeaderState& q) {
    test::expect_same(p.header, q.header);
    test::expect_same(p.x_d, q.x_d);
    test::expect_same(p.xd_dot, q.xd_dot);
    test::expect_same(p.xd_ddot, q.xd_ddot);
  }
};

template <>
struct example<armada_EndEffectorState> {
  std::vector<double> x{0.1, 0.2, 0.3}, v{-0.1, -0.2, -0.3};
  armada_EndEffectorState make(std::uint32_t id, std::uint64_t step) {
    armada_EndEffectorState s{};
    s.header = make_header(id, step);
    s.id = id;
    borrow(s.x, std::span<const double>(x));
    borrow(s.x_dot, std::span<const double>(v));
    return s;
  }
  static void expect_same(const armada_EndEffectorState& p, const armada_EndEffectorState& q) {
    test::expect_same(p.header, q.header);
    EXPECT_EQ(p.id, q.id);
    test::expect_same(p.x, q.x);
    test::expect_same(p.x_dot, q.x_dot);
  }
};

template <>
struct example<armada_JointState> {
  std::vector<double> q{0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, qd{1, 2, 3, 4, 5, 6};
  armada_JointState make(std::uint32_t id, std::uint64_t step) {
    armada_JointState s{};
    s.header = make_header(id, step);
    s.id = id;
    borrow(s.q, std::span<const double>(q));
    borrow(s.q_dot, std::span<const double>(qd));
    return s;
  }
  static void expect_same(const armada_JointState& p, const armada_JointState& r) {
    test::expect_same(p.header, r.header);
    EXPECT_EQ(p.id, r.id);
    test::expect_same(p.q, r.q);
    test::expect_same(p.q_dot, r.q_dot);
  }
};

template <>
struct example<armada_TorqueCommand> {
  std::vector<double> tau{10.0, -20.0, 0.125, 7.0, 8.0, 9.0, 1e-9};
  armada_TorqueCommand make(std::uint32_t id, std::uint64_t step) {
    armada_TorqueCommand s{};
    s.header = make_header(id, step);
    s.id = id;
    borrow(s.tau, std::span<const double>(tau));
    return s;
  }
  static void expect_same(const armada_TorqueCommand& p, const armada_TorqueCommand& q) {
    test::expect_same(p.header, q.header);
    EXPECT_EQ(p.id, q.id);
    test::expect_same(p.tau, q.tau);
  }
};

template <>
struct example<armada_NeighbourList> {
  std::vector<std::uint32_t> ids{2, 3, 5};
  std::vector<double> weights{0.5, 1.0, 0.25};
  armada_NeighbourList make(std::uint32_t id, std::uint64_t step) {
    armada_NeighbourList s{};
    s.header = make_header(armada_TOPOLOGY_ID, step);
    s.id = id;
    borrow(s.neighbour_ids, std::span<const std::uint32_t>(ids));
    borrow(s.neighbour_weights, std::span<const double>(weights));
    s.leader_weight = 2.5;
    s.topology_version = 17;
    return s;
  }
  static void expect_same(const armada_NeighbourList& p, const armada_NeighbourList& q) {
    test::expect_same(p.header, q.header);
    EXPECT_EQ(p.id, q.id);
    test::expect_same(p.neighbour_ids, q.neighbour_ids);
    test::expect_same(p.neighbour_weights, q.neighbour_weights);
    EXPECT_EQ(p.leader_weight, q.leader_weight);
    EXPECT_EQ(p.topology_version, q.topology_version);
  }
};

template <>
struct example<armada_ControllerDiagnostics> {
  std::vector<double> theta = std::vector<double>(100, 0.0), e{0.01, -0.02};
  std::string names;
  armada_ControllerDiagnostics make(std::uint32_t id, std::uint64_t step) {
    for (std::size_t i = 0; i < theta.size(); ++i)
      theta[i] = 0.5 * static_cast<double>(i);
    armada_ControllerDiagnostics s{};
    s.header = make_header(id, step);
    s.id = id;
    borrow(s.theta_hat, std::span<const double>(theta));  // beyond MAX_VECTOR, within MAX_PARAMS
    s.s_norm = 0.75;
    borrow(s.e, std::span<const double>(e));
    s.sigma_min_J = 0.03;
    s.subtask_error_norm = 1.25;
    std::strcpy(s.law, "a-law-with-a-name");
    names.clear();
    for (std::size_t i = 0; i < 100; ++i) names += (i ? ",parameter " : "parameter ") + std::to_string(i) + " of a law";
    s.parameter_names = names.data();
    return s;
  }
  static void expect_same(const armada_ControllerDiagnostics& p, const armada_ControllerDiagnostics& q) {
    test::expect_same(p.header, q.header);
    EXPECT_EQ(p.id, q.id);
    test::expect_same(p.theta_hat, q.theta_hat);
    EXPECT_EQ(p.s_norm, q.s_norm);
    test::expect_same(p.e, q.e);
    EXPECT_EQ(p.sigma_min_J, q.sigma_min_J);
    EXPECT_EQ(p.subtask_error_norm, q.subtask_error_norm);
    EXPECT_STREQ(p.law, q.law);
    EXPECT_STREQ(p.parameter_names, q.parameter_names);
  }
};

template <>
struct example<armada_ServiceEvent> {
  armada_ServiceEvent make(std::uint32_t id, std::uint64_t step) {
    armada_ServiceEvent s{};
    s.header = make_header(id, step);
    s.id = id;
    s.kind = armada_EVENT_FAULT_INJECTED;
    std::strncpy(s.text, "torque sensor of joint 2 frozen", sizeof s.text - 1);
    s.related_id = 4;
    s.value = 0.125;
    return s;
  }
  static void expect_same(const armada_ServiceEvent& p, const armada_ServiceEvent& q) {
    test::expect_same(p.header, q.header);
    EXPECT_EQ(p.id, q.id);
    EXPECT_EQ(p.kind, q.kind);
    EXPECT_STREQ(p.text, q.text);
    EXPECT_EQ(p.related_id, q.related_id);
    EXPECT_EQ(p.value, q.value);
  }
};

}  // namespace armada::dds::test
