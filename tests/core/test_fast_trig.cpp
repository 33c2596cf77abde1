#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "armada/fast_trig.hpp"
#include "armada/rng.hpp"

namespace armada {
namespace {

TEST(FastTrig, MatchesLibmToAboutOneUlp) {
  rng r(123);
  double worst = 0;
  for (int i = 0; i < 2'000'000; ++i) {
    const double range = i % 4 == 0 ? 1e4 : (i % 4 == 1 ? 100.0 : 4.0);
    const double x = r.uniform(-range, range);
    double s, c;
    fast_sincos(x, s, c);
    worst = std::max({worst, std::fabs(s - std::sin(x)), std::fabs(c - std::cos(x))});
  }
  EXPECT_LT(worst, 4.5e-16);
}

TEST(FastTrig, ExactPointsAndSpecialValues) {
  double s, c;
  fast_sincos(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  for (int k = -8; k <= 8; ++k) {
    const double x = k * (M_PI / 2);
    fast_sincos(x, s, c);
    EXPECT_NEAR(s, std::sin(x), 1e-15) << k;
    EXPECT_NEAR(c, std::cos(x), 1e-15) << k;
  }
  fast_sincos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  fast_sincos(1e7, s, c);  // handed to libm
  EXPECT_EQ(s, std::sin(1e7));
  EXPECT_EQ(c, std::cos(1e7));
}

}  // namespace
}  // namespace armada
