// The angle approximation behind Angle and AreaAngle weighting (src/core/corner_terms.hpp):
// its documented error bound, checked against double-precision atan2.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../../src/core/corner_terms.hpp"

namespace {

double error_of(float y, float x) {
  return std::fabs(double(nk::detail::fast_angle(y, x)) - std::atan2(double(y), double(x)));
}

TEST(FastAngle, WithinDocumentedBoundOnRandomArguments) {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> exponent(-20.0f, 20.0f);
  std::uniform_real_distribution<float> sign(-1.0f, 1.0f);
  double worst = 0;
  for (int i = 0; i < 2'000'000; ++i) {
    const float y = std::exp2(exponent(random));
    const float x = std::copysign(std::exp2(exponent(random)), sign(random));
    worst = std::max(worst, error_of(y, x));
  }
  EXPECT_LT(worst, 3e-7);
}

TEST(FastAngle, WithinBoundOnUnitCircle) {
  double worst = 0;
  for (int i = 0; i <= 1'000'000; ++i) {
    const double a = M_PI * i / 1'000'000;
    worst = std::max(worst, error_of(float(std::sin(a)), float(std::cos(a))));
  }
  EXPECT_LT(worst, 3e-7);
}

TEST(FastAngle, ExactAtSpecialArguments) {
  EXPECT_EQ(nk::detail::fast_angle(0.0f, 1.0f), 0.0f);
  EXPECT_NEAR(nk::detail::fast_angle(1.0f, 0.0f), M_PI / 2, 1e-7);
  EXPECT_NEAR(nk::detail::fast_angle(0.0f, -1.0f), M_PI, 3e-7);
  EXPECT_NEAR(nk::detail::fast_angle(1.0f, 1.0f), M_PI / 4, 1e-7);
  EXPECT_NEAR(nk::detail::fast_angle(1.0f, -1.0f), 3 * M_PI / 4, 3e-7);
  EXPECT_EQ(nk::detail::fast_angle(0.0f, 0.0f), 0.0f);  // degenerate corner: no NaN
}

}  // namespace
