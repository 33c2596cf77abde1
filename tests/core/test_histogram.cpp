// duration_histogram: percentiles in fixed memory against the sorted samples, within the
// stated resolution (0.5 ns + 1/128 of the value), for several shapes of distribution.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "armada/histogram.hpp"

namespace armada {
namespace {

void expect_percentiles_match(const std::vector<double>& samples, const char* what) {
  duration_histogram h;
  for (double v : samples) h.add(v);
  std::vector<double> sorted = samples;
  for (double& v : sorted) v = std::max(0.0, v);
  std::sort(sorted.begin(), sorted.end());
  ASSERT_EQ(h.count(), sorted.size());
  for (double p : {0.0, 0.1, 0.5, 0.9, 0.99, 0.999, 1.0}) {
    const double exact = sorted[static_cast<std::size_t>(p * static_cast<double>(sorted.size() - 1))];
    EXPECT_NEAR(h.percentile(p), exact, 0.5 + exact / 128 + 1e-9) << what << ", p = " << p;
  }
  EXPECT_EQ(h.max(), sorted.back()) << what;
}

TEST(DurationHistogram, PercentilesAgreeWithTheSortedSamplesWithinTheResolution) {
  std::mt19937_64 rng(2026);
  std::vector<double> v;
  std::exponential_distribution<double> expo(1.0 / 60'000.0);  // wake-up lateness: tens of µs
  for (int i = 0; i < 200'000; ++i) v.push_back(expo(rng));
  expect_percentiles_match(v, "exponential, mean 60 us");
  v.clear();
  std::lognormal_distribution<double> heavy(std::log(50'000.0), 1.5);  // a heavy tail up to seconds
  for (int i = 0; i < 200'000; ++i) v.push_back(heavy(rng));
  expect_percentiles_match(v, "log-normal");
  v.clear();
  std::uniform_real_distribution<double> small(0.0, 200.0);  // the linear range and its edge
  for (int i = 0; i < 10'000; ++i) v.push_back(small(rng));
  expect_percentiles_match(v, "uniform 0..200 ns");
  v = {-5.0, 0.0, 3.0, 1e12, 1e15, 1e18};  // clamped below 0; beyond 2^50 ns in the last bucket
  duration_histogram h;
  for (double x : v) h.add(x);
  EXPECT_EQ(h.percentile(0.0), 0.0);
  EXPECT_EQ(h.max(), 1e18);
  EXPECT_LE(h.percentile(1.0), 1e18);
  EXPECT_EQ(duration_histogram().percentile(0.5), 0.0);
}

}  // namespace
}  // namespace armada
