#include "gptpolicy/motion/profile.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace gptpolicy::motion {
namespace {

double duration(double d, double v, double a, double j) {
  auto p = ProgressProfile::rest_to_rest(d, {v, a, j});
  EXPECT_TRUE(p);
  return p->duration();
}

TEST(Profile, MatchesRuckigPublishedTimeOptimalDurations) {
  // Ruckig's durations for 0 -> 1 at rest. The v = 0.6 and v = 0.4 figures are for j = 2.
  EXPECT_NEAR(duration(1, 1, 1, 1), 3.1748021039, 3.1748021039 * 1e-9);
  EXPECT_NEAR(duration(1, 1, 1, 2), 2.5615528128, 2.5615528128 * 1e-9);
  EXPECT_NEAR(duration(1, 0.6, 1, 2), 2.7666666667, 2.7666666667 * 1e-9);
  EXPECT_NEAR(duration(1, 0.4, 1, 2), 3.394427191, 3.394427191 * 1e-9);
}

TEST(Profile, NegativeDistanceMirrorsAndZeroIsInstant) {
  EXPECT_DOUBLE_EQ(duration(-1, 1, 1, 2), duration(1, 1, 1, 2));
  auto p = ProgressProfile::rest_to_rest(-1, {1, 1, 2});
  EXPECT_NEAR(p->at(p->duration() / 2).position, -0.5, 1e-12);
  EXPECT_LT(p->at(0.3).velocity, 0.0);
  EXPECT_EQ(duration(0, 1, 1, 1), 0.0);
}

TEST(Profile, BadLimitsAreErrors) {
  EXPECT_FALSE(ProgressProfile::rest_to_rest(1, {0, 1, 1}));
  EXPECT_FALSE(ProgressProfile::rest_to_rest(1, {1, -1, 1}));
  EXPECT_FALSE(ProgressProfile::rest_to_rest(1, {1, 1, NAN}));
  EXPECT_FALSE(ProgressProfile::rest_to_rest(INFINITY, {1, 1, 1}));
}

TEST(Profile, RandomProfilesRespectLimitsEndAtRestAndAreTight) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> lg(-3, 3);
  for (int trial = 0; trial < 20000; ++trial) {
    const double d = std::pow(10.0, lg(rng)), v = std::pow(10.0, lg(rng) / 2),
                 a = std::pow(10.0, lg(rng) / 2), j = std::pow(10.0, lg(rng) / 2);
    auto p = ProgressProfile::rest_to_rest(d, {v, a, j});
    ASSERT_TRUE(p);
    const double T = p->duration();
    const auto end = p->at(T);
    ASSERT_EQ(end.position, d);
    // Phase-boundary integration reaches d before the clamp.
    const auto last = p->at(T * (1 - 1e-12));
    ASSERT_NEAR(last.position, d, 1e-9 * std::max(1.0, d));
    double vmax = 0, amax = 0, prev = 0;
    for (int k = 1; k <= 200; ++k) {
      const auto s = p->at(T * k / 200.0);
      ASSERT_GE(s.position, prev - 1e-12 * d);
      prev = s.position;
      vmax = std::max(vmax, std::abs(s.velocity));
      amax = std::max(amax, std::abs(s.acceleration));
    }
    ASSERT_LE(vmax, v * (1 + 1e-9));
    ASSERT_LE(amax, a * (1 + 1e-9));
    // Independently of the profile's own derivatives: finite differences of positions only.
    // With piecewise-constant jerk, the k-th difference is a positive-weight average of the
    // k-th derivative, so it obeys the same bound; the slack covers rounding of positions.
    if (trial % 10 == 0) {
      const int n = 400;
      const double h = T / n;
      std::vector<double> x(n + 1);
      for (int k = 0; k <= n; ++k) x[k] = p->at(k * h).position;
      const double round = 4 * std::numeric_limits<double>::epsilon() * std::max(1.0, d);
      for (int k = 0; k + 3 <= n; ++k) {
        const double d1 = x[k + 1] - x[k], d2 = x[k + 2] - 2 * x[k + 1] + x[k],
                     d3 = x[k + 3] - 3 * x[k + 2] + 3 * x[k + 1] - x[k];
        ASSERT_LE(std::abs(d1) / h, v * (1 + 1e-9) + 2 * round / h) << trial;
        ASSERT_LE(std::abs(d2) / (h * h), a * (1 + 1e-9) + 4 * round / (h * h)) << trial;
        ASSERT_LE(std::abs(d3) / (h * h * h), j * (1 + 1e-9) + 8 * round / (h * h * h)) << trial;
      }
    }
    // Optimality: some limit is active (cruise at v, or acceleration at a, or jerk-only).
    const auto& ph = p->phase_durations();
    const bool at_v = ph[3] > 0 || std::abs(p->at(T / 2).velocity - v) < 1e-9 * v;
    const bool at_a = ph[1] > 0 || std::abs(ph[0] - a / j) < 1e-12 * (a / j);
    ASSERT_TRUE(at_v || at_a || (ph[1] == 0 && ph[3] == 0)) << trial;
    // time_at inverts position.
    for (double f : {0.1, 0.5, 0.9}) ASSERT_NEAR(p->at(p->time_at(f * d)).position, f * d, 1e-9 * d);
  }
}

TEST(Profile, DurationIsNeverBelowAnySingleLimitsLowerBound) {
  // Necessary conditions only (optimality itself: MatchesRuckigPublishedTimeOptimalDurations).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.2, 3);
  for (int trial = 0; trial < 2000; ++trial) {
    const double d = u(rng), v = u(rng), a = u(rng), j = u(rng);
    auto p = ProgressProfile::rest_to_rest(d, {v, a, j});
    // Lower bounds every rest-to-rest motion obeys: T >= d/v + ... each alone must hold.
    const double T = p->duration();
    ASSERT_GE(T, d / v - 1e-12);
    ASSERT_GE(T, 2 * std::sqrt(d / a) - 1e-12);
    ASSERT_GE(T, 2 * std::cbrt(4 * d / j) - 1e-9);  // jerk-only optimum 4 (d / 2j)^(1/3)
  }
}

}  // namespace
}  // namespace gptpolicy::motion
