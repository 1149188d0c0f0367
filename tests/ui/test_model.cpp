// The console model's data structures: ring buffers, decimation, stride statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <exotune/ui/model.hpp>
#include <exotune/ui/plot.hpp>

namespace exotune::ui {
namespace {

constexpr double kDt_s = 0.004;

TelemetrySample Sample(double t, float tau_left) {
  TelemetrySample s;
  s.t_s = t;
  s[Channel::kTauCmdLeft] = tau_left;
  return s;
}

TEST(TraceBuffer, KeepsTheNewestSamplesWhenFull) {
  TraceBuffer b(4);
  for (int i = 0; i < 6; ++i) b.Push(Sample(i * kDt_s, static_cast<float>(i)));
  ASSERT_EQ(b.size(), 4u);
  EXPECT_FLOAT_EQ(b.value(Channel::kTauCmdLeft, 0), 2.0f);
  EXPECT_FLOAT_EQ(b.value(Channel::kTauCmdLeft, 3), 5.0f);
  EXPECT_DOUBLE_EQ(b.oldest_time(), 2 * kDt_s);
  EXPECT_DOUBLE_EQ(b.newest_time(), 5 * kDt_s);
}

TEST(TraceBuffer, LowerBoundFindsTheFirstSampleAtOrAfterATime) {
  TraceBuffer b(8);
  for (int i = 0; i < 12; ++i) b.Push(Sample(i * 1.0, 0));  // holds t = 4..11
  EXPECT_EQ(b.LowerBound(0.0), 0u);
  EXPECT_EQ(b.LowerBound(6.0), 2u);
  EXPECT_EQ(b.LowerBound(6.5), 3u);
  EXPECT_EQ(b.LowerBound(100.0), 8u);
}

TEST(Decimation, KeepsASingleSampleSpikeInItsColumn) {
  TraceBuffer b(20000);
  for (int i = 0; i < 15000; ++i) b.Push(Sample(i * kDt_s, i == 7777 ? 20.0f : 1.0f));
  std::vector<ColumnSpan> cols;
  DecimateToColumns(b, Channel::kTauCmdLeft, 0.0, 60.0, 500, &cols);
  ASSERT_EQ(cols.size(), 500u);
  const int spike_col = static_cast<int>(7777 * kDt_s / (60.0 / 500));
  EXPECT_FLOAT_EQ(cols[static_cast<std::size_t>(spike_col)].max, 20.0f);
  EXPECT_FLOAT_EQ(cols[static_cast<std::size_t>(spike_col)].min, 1.0f);
  for (int c = 0; c < 500; ++c) {
    ASSERT_TRUE(cols[static_cast<std::size_t>(c)].valid) << c;
    if (c != spike_col) {
      EXPECT_FLOAT_EQ(cols[static_cast<std::size_t>(c)].max, 1.0f) << c;
    }
  }
}

TEST(Decimation, ColumnsWithoutSamplesAreMarkedInvalid) {
  TraceBuffer b(100);
  b.Push(Sample(0.0, 1));
  b.Push(Sample(9.5, 2));
  std::vector<ColumnSpan> cols;
  DecimateToColumns(b, Channel::kTauCmdLeft, 0.0, 10.0, 10, &cols);
  EXPECT_TRUE(cols[0].valid);
  for (int c = 1; c < 9; ++c) EXPECT_FALSE(cols[static_cast<std::size_t>(c)].valid);
  EXPECT_TRUE(cols[9].valid);
  EXPECT_FLOAT_EQ(cols[9].last, 2.0f);
}

TEST(NiceStep, GivesOneTwoOrFiveTimesAPowerOfTen) {
  EXPECT_DOUBLE_EQ(NiceStep(10.0, 5), 2.0);
  EXPECT_DOUBLE_EQ(NiceStep(60.0, 5), 10.0);
  EXPECT_DOUBLE_EQ(NiceStep(0.9, 4), 0.2);
  EXPECT_DOUBLE_EQ(NiceStep(23.0, 4), 5.0);
}

// Strides of 1 s: torque = -a*sin(2*pi*phase), heel strikes at whole seconds.
void FeedStrides(StrideStats* st, const std::vector<double>& amplitudes) {
  int k = 0;
  for (double a : amplitudes) {
    for (int i = 0; i < 250; ++i, ++k) {
      TelemetrySample s;
      s.t_s = k * kDt_s;
      s[Channel::kTauCmdLeft] = static_cast<float>(-a * std::sin(2 * M_PI * i / 250.0));
      s[Channel::kPowLeft] = 1.0f;
      s.heel_strike[0] = i == 0;
      st->Add(s);
    }
  }
  TelemetrySample last;  // the strike that closes the last stride
  last.t_s = k * kDt_s;
  last.heel_strike[0] = true;
  st->Add(last);
}

TEST(StrideStats, MeanAndSampleSdOverStridesMatchHandComputedValues) {
  StrideStats st(10);
  FeedStrides(&st, {2.0, 4.0});
  const auto& L = st.side(0);
  ASSERT_EQ(L.strides, 2);
  EXPECT_NEAR(L.stride_time_s, 1.0, 0.005);
  // At 25 % of the cycle sin = 1: torques -2 and -4, mean -3, sample SD sqrt(2).
  const std::size_t quarter = (StrideStats::kBins - 1) / 4 + 0;  // bin 12 of 0..50 = 24 %
  const double phase = static_cast<double>(quarter) / (StrideStats::kBins - 1);
  EXPECT_NEAR(L.torque_Nm.mean[quarter], -3.0 * std::sin(2 * M_PI * phase), 0.02);
  EXPECT_NEAR(L.torque_Nm.sd[quarter], std::sqrt(2.0) * std::sin(2 * M_PI * phase), 0.02);
  EXPECT_NEAR(L.peak_extension_Nm, 4.0, 0.01);
  EXPECT_NEAR(L.peak_flexion_Nm, 4.0, 0.01);
  EXPECT_EQ(st.side(1).strides, 0);
}

TEST(StrideStats, KeepsOnlyTheLastNStrides) {
  StrideStats st(3);
  FeedStrides(&st, {10.0, 1.0, 1.0, 1.0});
  EXPECT_EQ(st.side(0).strides, 3);
  EXPECT_NEAR(st.side(0).peak_extension_Nm, 1.0, 0.01);
}

TEST(StrideStats, IgnoresIntervalsTooLongToBeStrides) {
  StrideStats st(10);
  TelemetrySample s;
  s.heel_strike[0] = true;
  st.Add(s);
  s.heel_strike[0] = false;
  for (int i = 1; i < 1000; ++i) {  // 4 s without a strike
    s.t_s = i * kDt_s;
    st.Add(s);
  }
  s.heel_strike[0] = true;
  s.t_s = 4.0;
  st.Add(s);
  EXPECT_EQ(st.side(0).strides, 0);
}

}  // namespace
}  // namespace exotune::ui
