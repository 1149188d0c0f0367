// Second-order Butterworth low-pass filters, discretised by the bilinear transform
// with pre-warping so the -3 dB corner lands exactly on the requested frequency at
// the configured sample rate (STYLE.md R3: coefficients are derived config).
//
// @note real-time safe; Biquad seeds itself on its first finite input (STYLE.md R7).
#pragma once

namespace exotune::controller {

struct BiquadCoeffs {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;  // numerator
  double a1 = 0.0, a2 = 0.0;            // denominator (a0 = 1)
};

// Butterworth low-pass, corner cutoff_hz, sample rate rate_hz. Requires
// 0 < cutoff_hz < rate_hz / 2; returns a pass-through otherwise.
//   K = tan(pi fc / fs), n = 1 / (1 + sqrt2 K + K^2)
//   b0 = K^2 n, b1 = 2 b0, b2 = b0, a1 = 2 (K^2 - 1) n, a2 = (1 - sqrt2 K + K^2) n
BiquadCoeffs ButterworthLowPass(double cutoff_hz, double rate_hz) noexcept;

// Transposed direct form II.
class Biquad {
 public:
  // Seeds to steady state at x on the first call (or after Reset).
  double Step(const BiquadCoeffs& c, double x) noexcept;
  void Reset() noexcept { seeded_ = false; }
  bool seeded() const { return seeded_; }

 private:
  double z1_ = 0.0, z2_ = 0.0;
  bool seeded_ = false;
};

}  // namespace exotune::controller
