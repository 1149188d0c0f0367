// C++ values <-> generated C types: every field survives the trip (a missed field in
// convert.cpp shows up here), and bounded strings are truncated, not overrun.
#include "convert.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace exotune::link {
namespace {

TEST(Convert, TelemetryRoundTripKeepsEveryField) {
  TelemetrySample s;
  // Distinct values everywhere: a swapped or missed field changes the bytes.
  float k = 1.0f;
  auto next = [&k] { return k += 0.25f; };
  s.seq = 123456789;
  s.t_sample_us = 987654321;
  s.torso_rad = next();
  s.theta_diff_rad = next();
  s.theta_diff_vel_rad_s = next();
  s.beta_raw = next();
  s.beta = next();
  s.quiet_time_s = next();
  s.loa = next();
  s.loa_target = next();
  s.fault_gain = next();
  s.fault = 37;
  s.limit = 96;
  s.flags = 5;
  for (auto& side : s.side) {
    for (float* f :
         {&side.thigh_rad,       &side.hip_rad,         &side.hip_vel_rad_s, &side.tau_ext,
          &side.tau_flex,        &side.eta_ext,         &side.eta_flex,      &side.tau_gait,
          &side.tau_sts,         &side.eta_sts_vel,     &side.eta_sts_torso, &side.tau_sts_mod,
          &side.alpha,           &side.attenuation,     &side.tau_gait_mod,  &side.tau_act,
          &side.tau_scaled_Nm,   &side.tau_filtered_Nm, &side.tau_cmd_Nm,    &side.tau_measured_Nm,
          &side.motor_vel_rad_s, &side.power_W,         &side.motor_temp_C})
      *f = next();
    side.heel_strike = true;
    side.limit = 97;
  }
  s.sim_truth = true;
  for (float* f : {&s.normative_moment_Nm[0], &s.normative_moment_Nm[1], &s.bio_moment_Nm[0],
                   &s.bio_moment_Nm[1]})
    *f = next();
  exotune_msgs_Telemetry m{};
  detail::ToMsg("exo-01", s, &m);
  EXPECT_STREQ(m.device_id, "exo-01");
  EXPECT_EQ(m.message_version, kTelemetryVersion);
  EXPECT_TRUE(m.sim_truth);
  TelemetrySample back;
  detail::FromMsg(m, &back);
  EXPECT_EQ(std::memcmp(&back, &s, sizeof s), 0);
}

TEST(Convert, TelemetryWithoutSimTruthCarriesNaNMomentsNotZeros) {
  TelemetrySample s;  // hardware: no truth; stale numbers in the fields must not leak
  s.normative_moment_Nm = {12.0f, -3.0f};
  s.bio_moment_Nm = {4.0f, 1.0f};
  exotune_msgs_Telemetry m{};
  detail::ToMsg("exo-01", s, &m);
  EXPECT_FALSE(m.sim_truth);
  TelemetrySample back;
  back.normative_moment_Nm = {1.0f, 1.0f};
  back.bio_moment_Nm = {1.0f, 1.0f};
  detail::FromMsg(m, &back);
  EXPECT_FALSE(back.sim_truth);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(std::isnan(m.normative_moment_Nm[i]));
    EXPECT_TRUE(std::isnan(m.bio_moment_Nm[i]));
    EXPECT_TRUE(std::isnan(back.normative_moment_Nm[i]));
    EXPECT_TRUE(std::isnan(back.bio_moment_Nm[i]));
  }
}

TEST(Convert, CommandRoundTripKeepsEveryField) {
  Command c;
  c.device_id = "exo-01";
  c.request_id = 42;
  c.console_id = "console-x";
  c.kind = CommandKind::kSetParams;
  c.t_sent_us = 7;
  c.based_on_version = 3;
  c.schema_hash = controller::kSchemaHash;
  c.values = ToNamedValues(controller::ParamSet::Defaults());
  c.participant_code = "P1";
  c.body_mass_kg = 71.5;
  c.loa_target = 0.4;
  c.loa_rate_per_s = 0.05;
  exotune_msgs_Command m{};
  std::vector<exotune_msgs_NamedValue> storage;
  detail::ToMsg(c, &m, &storage);
  Command b;
  detail::FromMsg(m, &b);
  EXPECT_EQ(b.device_id, c.device_id);
  EXPECT_EQ(b.request_id, c.request_id);
  EXPECT_EQ(b.console_id, c.console_id);
  EXPECT_EQ(b.kind, c.kind);
  EXPECT_EQ(b.t_sent_us, c.t_sent_us);
  EXPECT_EQ(b.based_on_version, c.based_on_version);
  EXPECT_EQ(b.schema_hash, c.schema_hash);
  ASSERT_EQ(b.values.size(), c.values.size());
  for (std::size_t i = 0; i < c.values.size(); ++i) {
    EXPECT_EQ(b.values[i].name, c.values[i].name);
    EXPECT_EQ(b.values[i].value, c.values[i].value);
  }
  EXPECT_EQ(b.participant_code, c.participant_code);
  EXPECT_EQ(b.body_mass_kg, c.body_mass_kg);
  EXPECT_EQ(b.loa_target, c.loa_target);
  EXPECT_EQ(b.loa_rate_per_s, c.loa_rate_per_s);
}

TEST(Convert, AckAndStatusRoundTrip) {
  Ack a;
  a.device_id = "d";
  a.request_id = 9;
  a.console_id = "c";
  a.kind = CommandKind::kSetLoa;
  a.result = AckResult::kAcceptedClamped;
  a.reason = Reason::kLoaRateClamped;
  a.text = "clamped";
  a.duplicate = true;
  a.params_version = 4;
  a.loa_target = 0.3;
  a.loa_rate_per_s = 0.1;
  a.t_sent_us = 11;
  a.t_device_us = 12;
  exotune_msgs_Ack m{};
  detail::ToMsg(a, &m);
  Ack b;
  detail::FromMsg(m, &b);
  EXPECT_EQ(b.text, a.text);
  EXPECT_EQ(b.result, a.result);
  EXPECT_EQ(b.reason, a.reason);
  EXPECT_TRUE(b.duplicate);
  EXPECT_EQ(b.params_version, 4u);
  EXPECT_EQ(b.t_device_us, 12u);

  DeviceStatus s;
  s.state = DeviceState::kAssisting;
  s.fault = controller::Fault::kConsoleLost;
  s.loa = 0.25;
  s.participant_code.Set("P-9");
  s.firmware_profile.Set("ak80-9");
  s.console_present = true;
  s.controlling_console.Set("console-x");
  s.last_request_id = 99;
  s.calibration = 2;
  s.calibration_text.Set("offsets measured over 3.0 s");
  s.imu_offset_rad = {0.05f, -0.08f, 0.01f};
  exotune_msgs_Status sm{};
  detail::ToMsg("exo", s, &sm);
  DeviceStatus t;
  detail::FromMsg(sm, &t);
  EXPECT_EQ(t.state, s.state);
  EXPECT_EQ(t.fault, s.fault);
  EXPECT_EQ(t.loa, s.loa);
  EXPECT_EQ(t.participant_code.view(), "P-9");
  EXPECT_EQ(t.controlling_console.view(), "console-x");
  EXPECT_TRUE(t.console_present);
  EXPECT_EQ(t.last_request_id, 99u);
  EXPECT_EQ(t.calibration, 2);
  EXPECT_EQ(t.calibration_text.view(), "offsets measured over 3.0 s");
  EXPECT_EQ(t.imu_offset_rad, s.imu_offset_rad);
}

TEST(Convert, LongStringsAreTruncatedToTheirBound) {
  Ack a;
  a.device_id = std::string(100, 'd');
  a.text = std::string(500, 't');
  exotune_msgs_Ack m{};
  detail::ToMsg(a, &m);
  EXPECT_EQ(std::strlen(m.device_id), kDeviceIdMax);
  EXPECT_EQ(std::strlen(m.text), kAckTextMax);
}

}  // namespace
}  // namespace exotune::link
