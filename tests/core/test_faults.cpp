// The link fault model: each kind's effect within statistical bounds for its seed, and the
// properties the transports rely on (determinism, one draw per sample, FIFO unless
// reordering, policies for missing data).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "armada/faults.hpp"
#include "armada/scenario.hpp"
#include "armada/simulator.hpp"

namespace armada {
namespace {

const sim_duration ms = sim_duration::from_ns(1'000'000);
const std::filesystem::path kSource = ARMADA_SOURCE_DIR;

/// Binomial bound: |count - n p| <= 5 sigma (fails by chance with probability < 1e-6).
void expect_binomial(std::uint64_t count, std::uint64_t n, double p, const char* what) {
  const double mean = static_cast<double>(n) * p;
  const double sigma = std::sqrt(static_cast<double>(n) * p * (1 - p));
  EXPECT_NEAR(static_cast<double>(count), mean, 5 * sigma + 1) << what;
}

std::vector<std::optional<std::int64_t>> arrivals(const link_fault& f, std::uint64_t seed, int n) {
  link_filter lf(f, seed, ms);
  std::vector<std::optional<std::int64_t>> a;
  for (int s = 0; s < n; ++s) a.push_back(lf.arrival_step(s));
  return a;
}

TEST(FaultModel, ConstantDelayIsExactInSteps) {
  link_fault f;
  f.delay = sim_duration::from_seconds(0.05);
  const auto a = arrivals(f, 1, 1000);
  for (int s = 0; s < 1000; ++s) ASSERT_EQ(a[static_cast<std::size_t>(s)], s + 50);
}

TEST(FaultModel, BernoulliLossMatchesItsProbabilityForSeveralSeeds) {
  link_fault f;
  f.loss = 0.3;
  for (std::uint64_t seed : {1u, 2u, 3u, 99u}) {
    link_filter lf(f, seed, ms);
    for (int s = 0; s < 20000; ++s) lf.arrival_step(s);
    expect_binomial(lf.stats().dropped, 20000, 0.3, "Bernoulli 0.3");
  }
}

TEST(FaultModel, SameSeedSameDrawsOtherSeedOtherDraws) {
  link_fault f;
  f.loss = 0.2;
  f.jitter = jitter_kind::normal;
  f.jitter_amount = sim_duration::from_seconds(0.005);
  f.delay = sim_duration::from_seconds(0.01);
  EXPECT_EQ(arrivals(f, 7, 5000), arrivals(f, 7, 5000));
  EXPECT_NE(arrivals(f, 7, 5000), arrivals(f, 8, 5000));
}

TEST(FaultModel, GilbertElliottLossesComeInBurstsAtTheStationaryRate) {
  link_fault f;
  f.gilbert_elliott = true;
  f.p_good_bad = 0.02;
  f.p_bad_good = 0.2;  // mean burst 5 samples; stationary bad share 0.02 / 0.22
  const auto a = arrivals(f, 5, 100000);
  std::uint64_t lost = 0, bursts = 0;
  for (std::size_t s = 0; s < a.size(); ++s) {
    lost += a[s] ? 0 : 1;
    if (!a[s] && (s == 0 || a[s - 1])) ++bursts;
  }
  const double share = static_cast<double>(lost) / static_cast<double>(a.size());
  EXPECT_NEAR(share, 0.02 / 0.22, 0.01);
  EXPECT_NEAR(static_cast<double>(lost) / static_cast<double>(bursts), 5.0, 0.6);  // mean burst length 1 / p_bad_good
  // Bernoulli at the same rate would have bursts of length ~1.1.
}

TEST(FaultModel, DownWindowsCutExactlyTheirSteps) {
  link_fault f;
  f.down = {{sim_time::from_ns(100 * ms.ns()), sim_time::from_ns(200 * ms.ns())}};
  link_filter lf(f, 1, ms);
  for (int s = 0; s < 300; ++s) EXPECT_EQ(lf.arrival_step(s).has_value(), s < 100 || s >= 200) << "step " << s;
  EXPECT_EQ(lf.stats().cut, 100u);
  EXPECT_EQ(lf.stats().dropped, 100u);
}

TEST(FaultModel, JitterWithoutReorderingKeepsTheOrderAndWithReorderingDoesNot) {
  link_fault f;
  f.delay = sim_duration::from_seconds(0.02);
  f.jitter = jitter_kind::uniform;
  f.jitter_amount = sim_duration::from_seconds(0.01);
  const auto fifo = arrivals(f, 3, 5000);
  for (std::size_t s = 1; s < fifo.size(); ++s) ASSERT_GE(*fifo[s], *fifo[s - 1]);
  for (std::size_t s = 0; s < fifo.size(); ++s) ASSERT_GE(*fifo[s] - static_cast<std::int64_t>(s), 10);
  f.reorder = true;
  const auto any = arrivals(f, 3, 5000);
  int overtaken = 0;
  for (std::size_t s = 1; s < any.size(); ++s) overtaken += *any[s] < *any[s - 1] ? 1 : 0;
  EXPECT_GT(overtaken, 100);
  for (std::size_t s = 0; s < any.size(); ++s) {
    const std::int64_t d = *any[s] - static_cast<std::int64_t>(s);
    ASSERT_GE(d, 10);
    ASSERT_LE(d, 30);
  }
}

TEST(FaultModel, MissingDataPolicies) {
  link_inbox<int> in;
  in.push(0, 0, 100);
  in.push(1, 3, 101);  // sent at 1, arrives at 3
  const missing_data hold{missing_policy::hold, {}};
  const missing_data drop{missing_policy::drop, {}};
  const missing_data aged{missing_policy::age_limit, sim_duration::from_ns(1 * ms.ns())};
  link_inbox<int> a = in, b = in, c = in;
  EXPECT_EQ(*a.at(0, hold, ms), 100);
  EXPECT_EQ(*a.at(1, hold, ms), 100);  // nothing new: the old one is held
  EXPECT_EQ(*a.at(3, hold, ms), 101);
  EXPECT_EQ(*b.at(0, drop, ms), 100);
  EXPECT_EQ(b.at(1, drop, ms), nullptr);  // nothing arrived at step 1
  EXPECT_EQ(*b.at(3, drop, ms), 101);
  EXPECT_EQ(*c.at(1, aged, ms), 100);     // age 1 step = 1 ms: still fresh enough
  EXPECT_EQ(c.at(2, aged, ms), nullptr);  // age 2 ms > 1 ms
  EXPECT_EQ(c.at(3, aged, ms), nullptr);  // 101 arrived, but sent at step 1: 2 ms old, too old as well
  EXPECT_EQ(*c.at(3, hold, ms), 101);     // (it is the newest that arrived)
}

TEST(FaultModel, RulesApplyInOrderAndLeaderSilenceAddsToLeaderLinks) {
  fault_config fc;
  fault_rule all;
  all.links.which = link_selector::group::neighbours;
  all.fault.loss = 0.3;
  fault_rule one;
  one.links = {link_selector::group::one, 2, 3};
  one.fault.delay = sim_duration::from_seconds(0.1);
  fc.rules = {all, one};
  fc.leader_silent = {{sim_time::from_ns(0), sim_time::from_ns(ms.ns())}};
  EXPECT_EQ(fc.fault_of(link_kind::neighbour, 1, 3).loss, 0.3);
  EXPECT_EQ(fc.fault_of(link_kind::neighbour, 2, 3).loss, 0.0);  // replaced by the later rule
  EXPECT_EQ(fc.fault_of(link_kind::neighbour, 2, 3).delay.ns(), 100 * ms.ns());
  EXPECT_EQ(fc.fault_of(link_kind::leader, 0, 3).loss, 0.0);
  EXPECT_EQ(fc.fault_of(link_kind::leader, 0, 3).down.size(), 1u);
}

/// Example 4.1 with 50 ms delay and 30% loss on every neighbour link, in-process.
scenario faulty(std::uint64_t fault_seed) {
  scenario sc = load_scenario((kSource / "deploy/scenarios/paper-example-4.1.yaml").string());
  sc.sim.duration = sim_duration::from_seconds(2.0);
  fault_rule r;
  r.links.which = link_selector::group::neighbours;
  r.fault.delay = sim_duration::from_seconds(0.05);
  r.fault.loss = 0.3;
  sc.sim.faults.rules = {r};
  sc.sim.faults.seed = fault_seed;
  return sc;
}

struct final_state final : step_observer {
  std::vector<Eigen::VectorXd> q;
  void on_step(std::int64_t, sim_time, const leader_sample&, std::span<const follower_view> f) override {
    q.clear();
    for (const auto& v : f) q.push_back(*v.q);
  }
};

TEST(FaultModel, SimulatorRunsAreIdenticalForOneSeedAndDifferForAnother) {
  auto run = [](std::uint64_t seed) {
    const scenario sc = faulty(seed);
    simulator sim(sc.sim);
    final_state obs;
    sim.run(&obs);
    return std::make_pair(obs.q, sim.link_statistics());
  };
  const auto [q1, s1] = run(5);
  const auto [q2, s2] = run(5);
  const auto [q3, s3] = run(6);
  ASSERT_EQ(q1.size(), 4u);
  for (std::size_t i = 0; i < q1.size(); ++i) EXPECT_EQ(q1[i], q2[i]) << "follower " << i + 1;
  bool differ = false;
  for (std::size_t i = 0; i < q1.size(); ++i) differ = differ || q1[i] != q3[i];
  EXPECT_TRUE(differ);
  std::uint64_t sent = 0, dropped = 0;
  for (const auto& [name, st] : s1)
    if (name.rfind("leader", 0) != 0) {
      sent += st.sent;
      dropped += st.dropped;
      EXPECT_EQ(st.delay_steps_max, 50) << name;
    }
  expect_binomial(dropped, sent, 0.3, "30% on the neighbour links");
}

TEST(FaultModel, ScenarioSectionParses) {
  const std::string text = R"(name: f
time: {step: 0.001, duration: 0.5}
leader: {type: constant, position: [1.0, 2.5]}
graph: {adjacency: [[0, 0], [1, 0]], leader_weights: [1, 0]}
follower_defaults:
  friction: [1.0, 1.0]
  controller: {variant: local, gamma: 10}
  missing_data: {policy: age_limit, max_age: 0.02}
  links: [{mass: 1, length: 1, inertia: uniform_rod}, {mass: 1, length: 1, inertia: uniform_rod}]
  initial: {q: [0.3, 0.2], qd: [0, 0], theta_hat: true_parameters}
followers: [{id: 1}, {id: 2}]
faults:
  seed: 4
  leader_silent: [[0.1, 0.2]]
  links:
    - {links: neighbours, delay: 0.01, jitter: {kind: normal, amount: 0.002, reorder: true}, loss: 0.1}
    - {from: 1, to: 2, gilbert_elliott: {p_good_bad: 0.1, p_bad_good: 0.5}, down: [[0.2, 0.3]]}
)";
  const scenario sc = parse_scenario(text, "inline.yaml");
  ASSERT_EQ(sc.sim.faults.rules.size(), 2u);
  EXPECT_EQ(sc.sim.faults.seed, 4u);
  EXPECT_EQ(sc.sim.faults.rules[0].fault.jitter, jitter_kind::normal);
  EXPECT_TRUE(sc.sim.faults.rules[0].fault.reorder);
  EXPECT_EQ(sc.sim.faults.rules[1].links.which, link_selector::group::one);
  EXPECT_TRUE(sc.sim.faults.rules[1].fault.gilbert_elliott);
  EXPECT_EQ(sc.sim.faults.leader_silent.size(), 1u);
  EXPECT_EQ(sc.sim.followers[1].missing.policy, missing_policy::age_limit);
  EXPECT_EQ(sc.sim.followers[1].missing.max_age.ns(), 20'000'000);
}

}  // namespace
}  // namespace armada
