#include "exotune/controller/filters.hpp"

#include <cmath>

namespace exotune::controller {

BiquadCoeffs ButterworthLowPass(double cutoff_hz, double rate_hz) noexcept {
  if (!(cutoff_hz > 0.0) || !(rate_hz > 0.0) || !(cutoff_hz < 0.5 * rate_hz)) return {};
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kSqrt2 = 1.41421356237309504880;
  const double k = std::tan(kPi * cutoff_hz / rate_hz);  // pre-warped analogue corner
  const double k2 = k * k;
  const double n = 1.0 / (1.0 + kSqrt2 * k + k2);
  BiquadCoeffs c;
  c.b0 = k2 * n;
  c.b1 = 2.0 * c.b0;
  c.b2 = c.b0;
  c.a1 = 2.0 * (k2 - 1.0) * n;
  c.a2 = (1.0 - kSqrt2 * k + k2) * n;
  return c;
}

double Biquad::Step(const BiquadCoeffs& c, double x) noexcept {
  if (!seeded_) {
    if (!std::isfinite(x)) return x;
    // Steady state at x (unity DC gain): y = x, z1 = x - b0 x, z2 = b2 x - a2 x.
    z1_ = x * (1.0 - c.b0);
    z2_ = x * (c.b2 - c.a2);
    seeded_ = true;
  }
  const double y = c.b0 * x + z1_;
  z1_ = c.b1 * x - c.a1 * y + z2_;
  z2_ = c.b2 * x - c.a2 * y;
  return y;
}

}  // namespace exotune::controller
