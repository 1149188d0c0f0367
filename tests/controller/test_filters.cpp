#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <exotune/controller/filters.hpp>

namespace ctl = exotune::controller;

namespace {
double GainAt(const ctl::BiquadCoeffs& c, double f_hz, double fs_hz) {
  const std::complex<double> z = std::polar(1.0, 2.0 * M_PI * f_hz / fs_hz);
  const std::complex<double> zi = 1.0 / z;
  return std::abs((c.b0 + c.b1 * zi + c.b2 * zi * zi) / (1.0 + c.a1 * zi + c.a2 * zi * zi));
}
}  // namespace

// Reference: scipy.signal.butter(2, 10, fs=250) gives
// b = [0.01335920, 0.02671840, 0.01335920], a = [1, -1.64745998, 0.70089678].
TEST(Butterworth, TenHertzAt250MatchesScipyCoefficients) {
  const auto c = ctl::ButterworthLowPass(10.0, 250.0);
  EXPECT_NEAR(c.b0, 0.01335920, 1e-7);
  EXPECT_NEAR(c.b1, 0.02671840, 1e-7);
  EXPECT_NEAR(c.b2, 0.01335920, 1e-7);
  EXPECT_NEAR(c.a1, -1.64745998, 1e-7);
  EXPECT_NEAR(c.a2, 0.70089678, 1e-7);
}

TEST(Butterworth, CornerIsMinus3dBUnityAtDcAndZeroAtNyquist) {
  for (double fc : {5.0, 10.0, 40.0}) {
    const auto c = ctl::ButterworthLowPass(fc, 250.0);
    EXPECT_NEAR(GainAt(c, 0.0, 250.0), 1.0, 1e-12);
    EXPECT_NEAR(GainAt(c, fc, 250.0), 1.0 / std::sqrt(2.0), 1e-9) << fc;  // pre-warped
    EXPECT_NEAR(GainAt(c, 125.0, 250.0), 0.0, 1e-9);
  }
}

TEST(Butterworth, StepResponseOvershootsFourPercentAndSettles) {
  const auto c = ctl::ButterworthLowPass(5.0, 250.0);
  ctl::Biquad f;
  f.Step(c, 0.0);
  double peak = 0.0, y = 0.0;
  for (int i = 0; i < 500; ++i) {
    y = f.Step(c, 1.0);
    peak = std::max(peak, y);
  }
  EXPECT_NEAR(peak, 1.043, 0.005);  // 2nd-order Butterworth: 4.3 % overshoot
  EXPECT_NEAR(y, 1.0, 1e-6);
}

TEST(Biquad, SeedsToSteadyStateOnFirstInput) {
  const auto c = ctl::ButterworthLowPass(10.0, 250.0);
  ctl::Biquad f;
  EXPECT_DOUBLE_EQ(f.Step(c, 3.5), 3.5);
  EXPECT_NEAR(f.Step(c, 3.5), 3.5, 1e-12);
}

TEST(Biquad, IgnoresNonFiniteUntilSeeded) {
  const auto c = ctl::ButterworthLowPass(10.0, 250.0);
  ctl::Biquad f;
  EXPECT_TRUE(std::isnan(f.Step(c, std::nan(""))));
  EXPECT_FALSE(f.seeded());
  EXPECT_DOUBLE_EQ(f.Step(c, 1.0), 1.0);
}

TEST(Butterworth, InvalidCornerGivesPassThrough) {
  const auto c = ctl::ButterworthLowPass(200.0, 250.0);
  EXPECT_DOUBLE_EQ(c.b0, 1.0);
  EXPECT_DOUBLE_EQ(c.a1, 0.0);
}
