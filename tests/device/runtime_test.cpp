// The daemon's runtime in process, ticked in lock step with the simulated exoskeleton:
// the lifecycle, the commands, and every fault reaction checked on the CAN frames the
// runtime actually sent (decoded by a sniffer on the virtual bus).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/mip_codec.hpp"
#include "runtime/device_runtime.hpp"
#include "runtime/faults.hpp"
#include "runtime/sim_exo.hpp"

namespace exotune::runtime {
namespace {

namespace ak80 = device::ak80;
constexpr std::uint64_t kPeriod_us = 4000;
constexpr double kDt_s = 0.004;
// One LSB of the 12-bit torque field (±18 N·m): the katz code of zero decodes to ±LSB/2.
constexpr double kLsb = 36.0 / 4095.0;
const std::string kNormative = std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative";

// What the motors were told in one tick (law frame: flexion positive).
struct TickFrames {
  std::array<double, 2> torque_Nm{};
  std::array<bool, 2> command{};  // a torque command went to that motor
  std::array<int, 2> enter{}, exit{};
};

struct Rig {
  explicit Rig(const std::string& scenario_text, RuntimeConfig rc = {}) {
    profile = rc.profile ? rc.profile : &ak80::DefaultProfile();
    world = std::make_unique<SimExoskeleton>(Scenario::FromText(scenario_text, kNormative, "test"),
                                             *profile);
    sniffer = world->ConnectSniffer();
    rc.autostart = rc.autostart;
    cfg = rc;
    rt = std::make_unique<DeviceRuntime>(rc, world->devices());
    rt->Configure();
  }

  // One tick; returns what went onto the bus in it.
  TickFrames Tick(std::int64_t late_us = 0) {
    now_us += kPeriod_us;
    TickTiming t;
    t.late_us = late_us;
    rt->Tick(now_us, t);
    TickFrames tf;
    device::CanFrame f;
    while (sniffer->Receive(&f, device::Deadline::Now()).ok()) {
      if (f.id != 1 && f.id != 2) continue;  // replies (arbitration ID 0)
      const std::size_t m = f.id - 1;
      if (const auto s = ak80::ClassifySpecial(f)) {
        if (*s == ak80::Special::kEnter) ++tf.enter[m];
        if (*s == ak80::Special::kExit) ++tf.exit[m];
        continue;
      }
      int id = 0;
      ak80::MitCommand c;
      if (ak80::DecodeCommand(*profile, f, &id, &c) != ak80::DecodeError::kNone) continue;
      tf.command[m] = true;
      tf.torque_Nm[m] = rt->config().motor_sign[m] * c.torque_Nm;
    }
    frames.push_back(tf);
    return tf;
  }
  void Ticks(int n) {
    for (int i = 0; i < n; ++i) Tick();
  }
  void Seconds(double s) { Ticks(static_cast<int>(std::lround(s / kDt_s))); }
  CommandResult Do(const DeviceRuntime::Command& c) {
    EXPECT_TRUE(rt->Post(c));
    Tick();
    auto r = rt->TakeResult();
    EXPECT_TRUE(r.has_value());
    return r.value_or(CommandResult{});
  }
  CommandResult Do(DeviceRuntime::Command::Kind k, double a = 0, double b = 0) {
    DeviceRuntime::Command c;
    c.kind = k;
    c.a = a;
    c.b = b;
    return Do(c);
  }
  RunState state() { return rt->status().state; }
  void UntilReady() {
    for (int i = 0; i < 500 && state() != RunState::kReady; ++i) Tick();
    ASSERT_EQ(state(), RunState::kReady);
  }
  // Ready, then assisting at `loa` (the fastest ramp), for `settle_s`.
  void Assist(double loa, double settle_s) {
    UntilReady();
    ASSERT_TRUE(Do(DeviceRuntime::Command::Kind::kSetLoa, loa, 1.0).accepted);
    ASSERT_TRUE(Do(DeviceRuntime::Command::Kind::kStart).accepted);
    Seconds(settle_s);
    ASSERT_EQ(state(), RunState::kAssisting);
  }
  double PeakTorque(std::size_t from) const {
    double m = 0;
    for (std::size_t i = from; i < frames.size(); ++i)
      for (double t : frames[i].torque_Nm) m = std::max(m, std::abs(t));
    return m;
  }

  const ak80::FirmwareProfile* profile = nullptr;
  std::unique_ptr<SimExoskeleton> world;
  device::sim::VirtualCanBus::Endpoint* sniffer = nullptr;
  RuntimeConfig cfg;
  std::unique_ptr<DeviceRuntime> rt;
  std::uint64_t now_us = 10'000'000;
  std::vector<TickFrames> frames;
};

const char* kWalk = "stand 1\nwalk natural 60\n";

TEST(DeviceRuntime, ConfigureIsReadOnlyAndActivationEntersMotorModeAtZeroTorque) {
  Rig rig(kWalk);
  device::CanFrame f;
  EXPECT_FALSE(rig.sniffer->Receive(&f, device::Deadline::Now()).ok())
      << "Configure() must not send anything on the CAN bus";
  EXPECT_EQ(rig.state(), RunState::kStarting);
  rig.UntilReady();
  int enters = 0;
  for (const auto& tf : rig.frames) {
    enters += tf.enter[0] + tf.enter[1];
    for (double t : tf.torque_Nm) EXPECT_LE(std::abs(t), kLsb);
  }
  EXPECT_EQ(enters, 2);
  // Ready: the law ticks at LoA 0 and every command is zero torque.
  rig.Seconds(1.0);
  for (const auto& tf : rig.frames) {
    EXPECT_TRUE(std::abs(tf.torque_Nm[0]) <= kLsb && std::abs(tf.torque_Nm[1]) <= kLsb);
  }
  EXPECT_TRUE(rig.frames.back().command[0] && rig.frames.back().command[1]);
}

TEST(DeviceRuntime, AssistsAfterStartWithTheLawsTorqueAndTheMountingSigns) {
  Rig rig(kWalk);
  rig.Assist(0.3, 6.0);
  TelemetryRecord rec, last{};
  int n = 0;
  while (rig.rt->telemetry().TryPop(&rec)) ++n;
  EXPECT_EQ(n, 1024) << "a full queue keeps the oldest and counts the rest as dropped";
  EXPECT_GT(rig.rt->status().telemetry_dropped, 0u);
  rig.Tick();
  ASSERT_TRUE(rig.rt->telemetry().TryPop(&last));
  ASSERT_TRUE(last.law_ran);
  // What went onto the bus is the law's tau_cmd, quantised by the 12-bit field.
  const double lsb = 36.0 / 4095.0;
  for (std::size_t s = 0; s < 2; ++s) {
    EXPECT_NEAR(rig.frames.back().torque_Nm[s], last.output.side[s].tau_cmd_Nm, lsb)
        << "side " << s;
  }
  EXPECT_GT(rig.PeakTorque(rig.frames.size() - 250), 2.0);
  // The simulated motors deliver it: delivered torque (law frame) follows the command.
  const SimTruth tr = rig.world->truth();
  EXPECT_NEAR(tr.exo_torque_Nm[1], rig.frames.back().torque_Nm[1], 1.5);
}

// Issue 4: each tick's telemetry record carries the simulated world's moments of that
// tick (after its Advance), so the link can send them: the normative moment and the
// biological one, normative - the torque the motors delivered.
TEST(DeviceRuntime, SimTelemetryCarriesTheWorldsMomentsOfItsTick) {
  Rig rig(kWalk);
  rig.Assist(0.3, 4.0);
  TelemetryRecord rec;
  double max_exo_Nm = 0.0;
  for (int k = 0; k < 250; ++k) {
    while (rig.rt->telemetry().TryPop(&rec)) {
    }
    rig.Tick();
    ASSERT_TRUE(rig.rt->telemetry().TryPop(&rec));
    const SimTruth tr = rig.world->truth();  // as of this tick's Advance
    ASSERT_TRUE(rec.sim.present);
    for (std::size_t s = 0; s < 2; ++s) {
      EXPECT_EQ(rec.sim.normative_moment_Nm[s], tr.normative_moment_Nm[s]) << "side " << s;
      EXPECT_EQ(rec.sim.bio_moment_Nm[s], tr.bio_moment_Nm[s]) << "side " << s;
      EXPECT_NEAR(rec.sim.bio_moment_Nm[s], tr.normative_moment_Nm[s] - tr.exo_torque_Nm[s], 1e-9);
      max_exo_Nm = std::max(max_exo_Nm, std::abs(tr.exo_torque_Nm[s]));
    }
  }
  EXPECT_GT(max_exo_Nm, 2.0) << "assisting: the biological moment is not the normative one";
  EXPECT_FALSE(TelemetryRecord{}.sim.present) << "hardware: no truth";
  EXPECT_TRUE(std::isnan(TelemetryRecord{}.sim.bio_moment_Nm[0]));
}

// One fault and its reaction, checked on the frames.
struct FaultCase {
  const char* name;
  std::string inject;  // the scenario "at" line's fault part, or "estop" / "overrun"
  Fault expected;
  bool exits_motor_mode;
  double detect_s;       // bound on detection latency
  bool clears_after;     // the fault goes away by itself (the cause is temporary)
  double lasts_s = 1.0;  // how long the cause lasts when it is temporary
};

// One sample's sensor and filter packets (valid checksums, valid flags set) with the
// given filter pitch.
std::vector<std::uint8_t> SamplePackets(float pitch_rad) {
  namespace mip = device::mip;
  std::vector<std::uint8_t> bytes;
  std::uint8_t d[14];
  mip::PayloadBuilder sb;
  for (int k = 0; k < 3; ++k) mip::PutF32(d + 4 * k, k == 2 ? -1.0f : 0.0f);
  sb.AddField(0x04, {d, 12});
  for (int k = 0; k < 3; ++k) mip::PutF32(d + 4 * k, 0.0f);
  sb.AddField(0x05, {d, 12});
  std::array<std::uint8_t, mip::kMaxPacket> pkt{};
  std::size_t n = sb.BuildPacket(mip::kSensorDataSet, pkt);
  bytes.insert(bytes.end(), pkt.begin(), pkt.begin() + long(n));
  mip::PayloadBuilder fb;
  mip::PutU16(d, 2);
  mip::PutU16(d + 2, 1);
  mip::PutU16(d + 4, 0);
  fb.AddField(0x10, {d, 6});
  mip::PutF32(d, 0.0f);
  mip::PutF32(d + 4, pitch_rad);
  mip::PutF32(d + 8, 0.0f);
  mip::PutU16(d + 12, 1);
  fb.AddField(0x05, {d, 14});
  n = fb.BuildPacket(mip::kFilterDataSet, pkt);
  bytes.insert(bytes.end(), pkt.begin(), pkt.begin() + long(n));
  return bytes;
}

class FaultReaction : public ::testing::TestWithParam<FaultCase> {};

TEST_P(FaultReaction, TorqueRampsToZeroFaultLatchedResumesOnlyAfterClear) {
  const FaultCase& fc = GetParam();
  Rig rig(kWalk);
  rig.Assist(0.5, 5.0);
  ASSERT_GT(rig.PeakTorque(rig.frames.size() - 250), 2.0);
  const std::size_t t0 = rig.frames.size();
  std::vector<std::string> words;
  for (std::size_t i = 0, j; i < fc.inject.size(); i = j + 1) {
    j = fc.inject.find(' ', i);
    if (j == std::string::npos) j = fc.inject.size();
    words.push_back(fc.inject.substr(i, j - i));
  }
  if (fc.inject == "estop") {
    rig.rt->EStop();
  } else if (fc.inject == "nan_torque") {
    rig.rt->InjectNonFiniteOutput();
  } else if (fc.inject == "overrun") {
    rig.Tick(30'000);
  } else if (fc.inject == "nan") {
    // A torso sample whose pitch is NaN (valid flags set): the law's input guard.
    rig.world->port(2).Inject(SamplePackets(std::nanf("")));
    // ... and it stays the latest sample for a tick (well within safety.stale_timeout).
    rig.world->Inject(ParseFaultSpec(0.0, {"imu_dropout", "torso", "0.006"}));
  } else {
    ScheduledFault f = ParseFaultSpec(0.0, words);
    if (fc.clears_after) f.duration_s = fc.lasts_s;
    rig.world->Inject(f);
  }
  rig.Seconds(1.5);
  const RuntimeStatus st = rig.rt->status();
  EXPECT_EQ(st.state, RunState::kFault);
  EXPECT_EQ(st.fault, fc.expected)
      << "latched " << unsigned(st.fault) << " " << controller::ToString(st.fault);
  // Ramp: the torque is zero within detection + safety.fault_ramp (+ one tick), never
  // steps by more than the ramp allows, and stays zero.
  const double ramp_s = controller::ParamSet::Defaults()[controller::ParamId::kSafetyFaultRamp];
  const auto zero_by = t0 + std::size_t(std::ceil((fc.detect_s + ramp_s) / kDt_s)) + 1;
  const double lsb = 36.0 / 4095.0;
  // No jump: never more per tick than the law's slew limit (or the ramp's own rate).
  const double slew = controller::ParamSet::Defaults()[controller::ParamId::kOutSlewLimit];
  const double max_step = std::max(slew, 22.0 / ramp_s) * kDt_s + lsb;
  for (std::size_t i = t0; i < rig.frames.size(); ++i) {
    for (std::size_t s = 0; s < 2; ++s) {
      const double tau = rig.frames[i].torque_Nm[s];
      if (i >= zero_by) {
        EXPECT_LE(std::abs(tau), lsb) << "tick " << i - t0 << " side " << s;
      }
      if (fc.expected == Fault::kEstop) {
        // E-stop: zero torque from the very next tick, no ramp (issue 5).
        EXPECT_LE(std::abs(tau), lsb) << "tick " << i - t0;
      } else if (i > t0 && rig.frames[i].command[s] && rig.frames[i - 1].command[s]) {
        EXPECT_LE(std::abs(tau - rig.frames[i - 1].torque_Nm[s]), max_step)
            << "a torque jump at tick " << i - t0;
      }
    }
  }
  int exits = 0;
  for (std::size_t i = t0; i < rig.frames.size(); ++i) exits += rig.frames[i].exit[0];
  if (fc.exits_motor_mode) {
    // (With the interface down the exit frame cannot reach the bus; it is sent anyway.)
    if (fc.expected != Fault::kCanInterfaceDown) {
      EXPECT_GE(exits, 1) << "actuator faults leave motor mode after the ramp";
    }
    EXPECT_NE(st.motor[0].state, device::LifecycleState::kActive);
  } else {
    EXPECT_EQ(exits, 0);
    EXPECT_EQ(st.motor[0].state, device::LifecycleState::kActive);
  }
  // Latched: Start is refused, nothing but zero torque goes out.
  EXPECT_EQ(rig.Do(DeviceRuntime::Command::Kind::kStart).reason, Reason::kFaultLatched);
  if (!fc.clears_after) return;
  rig.Seconds(1.0);  // the cause is gone
  const CommandResult clear = rig.Do(DeviceRuntime::Command::Kind::kClearFault);
  ASSERT_TRUE(clear.accepted) << clear.text;
  for (int i = 0; i < 500 && rig.state() != RunState::kReady; ++i) rig.Tick();
  ASSERT_EQ(rig.state(), RunState::kReady);
  EXPECT_EQ(rig.rt->status().fault, Fault::kNone);
  const std::size_t t1 = rig.frames.size();
  rig.Seconds(0.5);
  EXPECT_LE(rig.PeakTorque(t1), lsb) << "no assistance before Start";
  ASSERT_TRUE(rig.Do(DeviceRuntime::Command::Kind::kSetLoa, 0.5, 1.0).accepted);
  ASSERT_TRUE(rig.Do(DeviceRuntime::Command::Kind::kStart).accepted);
  rig.Seconds(6.0);
  EXPECT_GT(rig.PeakTorque(rig.frames.size() - 250), 2.0) << "assistance resumes after clear";
}

INSTANTIATE_TEST_SUITE_P(
    Faults, FaultReaction,
    ::testing::Values(
        FaultCase{"ImuDropoutLeft", "imu_dropout left", Fault::kImuStaleLeft, false, 0.03, true},
        FaultCase{"ImuDropoutTorso", "imu_dropout torso", Fault::kImuStaleTorso, false, 0.03, true},
        FaultCase{"ImuCorruptRight", "imu_corrupt right", Fault::kImuStaleRight, false, 0.03, true},
        FaultCase{"ImuFilterInvalid", "imu_filter_invalid left", Fault::kImuFilterInvalid, false,
                  0.01, true},
        FaultCase{"ImuStuck", "imu_stuck torso", Fault::kSensorStuck, false, 0.25, true},
        FaultCase{"ImuPortLost", "imu_lost right", Fault::kImuSerialLost, false, 0.01, false},
        FaultCase{"CanReplyLoss", "can_reply_loss left", Fault::kActuatorReplyLost, true, 0.03,
                  true},
        FaultCase{"MotorOverTemp", "motor_overtemp right", Fault::kActuatorOverTemp, true, 0.01,
                  true},
        FaultCase{"MotorErrorByte", "motor_error left 1 2", Fault::kActuatorError, true, 0.01,
                  true},
        FaultCase{"CanDown", "can_down", Fault::kCanInterfaceDown, true, 0.01, true},
        FaultCase{"Estop", "estop", Fault::kEstop, false, 0.005, true},
        FaultCase{"Overrun", "overrun", Fault::kTickOverrun, false, 0.005, true},
        FaultCase{"NonFiniteSample", "nan", Fault::kNonFiniteInput, false, 0.005, true},
        // Intermittent corruption (one sample in 2): samples still arrive, so it is the
        // checksum fault, not stale (11 rejected stretches at 125 a second: ~90 ms).
        FaultCase{"ImuChecksumRight", "imu_corrupt right 1 2", Fault::kImuChecksum, false, 0.12,
                  true},
        // A 50 ms bus-off, then the kernel's restart (restart-ms): the ramp and the exit
        // frame reach the motors once the controller is back.
        FaultCase{"CanBusOff", "can_bus_off", Fault::kCanBusOff, true, 0.005, true, 0.05},
        // One reply in 2 unreadable: more than 3 a second, while replies still arrive.
        FaultCase{"CanReplyCorrupt", "can_reply_corrupt left 1 2", Fault::kCanReplyCorrupt, true,
                  0.04, true},
        FaultCase{"CanUnknownMotor", "can_stranger 1 3", Fault::kCanUnknownMotor, true, 0.005,
                  true},
        FaultCase{"NonFiniteTorque", "nan_torque", Fault::kNonFiniteOutput, false, 0.005, true}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(DeviceRuntime, ConsoleLossHoldsTheLevelAndFreezesTheRamp) {
  Rig rig(kWalk);
  rig.Assist(0.2, 3.0);
  ASSERT_TRUE(rig.Do(DeviceRuntime::Command::Kind::kSetLoa, 0.8, 0.1).accepted);
  rig.Seconds(0.5);
  rig.rt->FreezeRamp(true);
  rig.Tick();
  const double held = rig.rt->status().loa;
  rig.Seconds(2.0);
  const RuntimeStatus st = rig.rt->status();
  EXPECT_EQ(st.state, RunState::kAssisting);
  EXPECT_EQ(st.fault, Fault::kNone);
  EXPECT_TRUE(st.ramp_frozen);
  EXPECT_DOUBLE_EQ(st.loa, held);
  EXPECT_GT(rig.PeakTorque(rig.frames.size() - 250), 1.0) << "assistance is not cut";
  rig.rt->FreezeRamp(false);
  rig.Seconds(1.0);
  EXPECT_GT(rig.rt->status().loa, held + 0.05);
}

TEST(DeviceRuntime, StopRampsToZeroAndReturnsToReady) {
  Rig rig(kWalk);
  rig.Assist(0.5, 5.0);
  const std::size_t t0 = rig.frames.size();
  ASSERT_TRUE(rig.Do(DeviceRuntime::Command::Kind::kStop).accepted);
  rig.Seconds(1.0);
  const double lsb = 36.0 / 4095.0;
  const auto zero_by = t0 + std::size_t(0.5 / kDt_s) + 2;
  for (std::size_t i = zero_by; i < rig.frames.size(); ++i) {
    EXPECT_LE(std::abs(rig.frames[i].torque_Nm[0]), lsb);
    EXPECT_LE(std::abs(rig.frames[i].torque_Nm[1]), lsb);
  }
  EXPECT_EQ(rig.state(), RunState::kReady);
  EXPECT_EQ(rig.rt->status().loa, 0.0) << "a new Start ramps from zero";
}

TEST(DeviceRuntime, ShutdownWithTheCanInterfaceDownEndsWithinItsBoundAndSaysTheMotorsDidNotExit) {
  // The exit cannot be sent: shutdown must not wait forever for it, nor call the motors
  // inactive (a real AK80-9 holds its last command); the daemon warns on that status.
  Rig rig(kWalk);
  rig.Assist(0.5, 3.0);
  rig.world->Inject(ParseFaultSpec(0.0, {"can_down"}));  // to the end
  rig.Seconds(0.5);
  EXPECT_EQ(rig.rt->status().fault, Fault::kCanInterfaceDown);
  rig.rt->RequestShutdown();
  int ticks = 0;
  for (; ticks < 1000 && !rig.rt->finished(); ++ticks) rig.Tick();
  ASSERT_TRUE(rig.rt->finished());
  EXPECT_LE(ticks * kDt_s, rig.rt->config().shutdown_exit_timeout_s + 0.1);
  EXPECT_GE(ticks * kDt_s, rig.rt->config().shutdown_exit_timeout_s - 0.01)
      << "it waited for the exit";
  for (std::size_t m = 0; m < 2; ++m)
    EXPECT_EQ(rig.rt->status().motor[m].state, device::LifecycleState::kDeactivating) << m;
}

TEST(DeviceRuntime, ShutdownRampsToZeroThenExitsMotorMode) {
  Rig rig(kWalk);
  rig.Assist(0.5, 5.0);
  const std::size_t t0 = rig.frames.size();
  rig.rt->RequestShutdown();
  for (int i = 0; i < 500 && !rig.rt->finished(); ++i) rig.Tick();
  ASSERT_TRUE(rig.rt->finished());
  EXPECT_LE(rig.frames.size() - t0, std::size_t(0.5 / kDt_s) + 40) << "bounded shutdown";
  int exits0 = 0, exits1 = 0;
  std::size_t first_exit = rig.frames.size();
  for (std::size_t i = t0; i < rig.frames.size(); ++i) {
    exits0 += rig.frames[i].exit[0];
    exits1 += rig.frames[i].exit[1];
    if (rig.frames[i].exit[0] && first_exit == rig.frames.size()) first_exit = i;
  }
  EXPECT_EQ(exits0, 1);
  EXPECT_EQ(exits1, 1);
  ASSERT_GT(first_exit, t0);
  // The command sent with the exit frame is zero torque, and the ramp before it was
  // down to a few tenths of a newton-metre.
  EXPECT_LE(std::abs(rig.frames[first_exit].torque_Nm[0]), kLsb);
  EXPECT_LE(std::abs(rig.frames[first_exit - 1].torque_Nm[0]), 0.3);
  EXPECT_EQ(rig.rt->status().motor[0].state, device::LifecycleState::kInactive);
}

TEST(DeviceRuntime, LiveParametersCrossFadeWithoutATorqueJump) {
  Rig rig(kWalk);
  rig.Assist(0.6, 6.0);
  const RuntimeStatus st = rig.rt->status();
  controller::ParamSet p = controller::ParamSet::Defaults();
  using controller::ParamId;
  p[ParamId::kGaitKExtLeft] = 3.0;
  p[ParamId::kGaitKFlexLeft] = 3.5;
  // A stale version is refused; a non-live parameter is refused while assisting.
  DeviceRuntime::Command c;
  c.kind = DeviceRuntime::Command::Kind::kSetParams;
  c.params = p;
  c.based_on_version = st.params_version + 5;
  EXPECT_EQ(rig.Do(c).reason, Reason::kStaleVersion);
  c.based_on_version = st.params_version;
  controller::ParamSet q = p;
  q[ParamId::kOutTorqueCutoff] = 8.0;
  c.params = q;
  const CommandResult nl = rig.Do(c);
  EXPECT_EQ(nl.reason, Reason::kNotLive);
  EXPECT_EQ(nl.text, "output.torque_cutoff");
  c.params = p;
  const std::size_t t0 = rig.frames.size();
  const CommandResult ok = rig.Do(c);
  ASSERT_TRUE(ok.accepted) << ok.text;
  EXPECT_EQ(ok.params_version, st.params_version + 1);
  EXPECT_TRUE(rig.rt->status().crossfading);
  rig.Seconds(1.0);
  EXPECT_FALSE(rig.rt->status().crossfading);
  // The torque changed (stiffer springs) but never faster than the walking itself does:
  // compare the largest per-tick step with the one before the change.
  auto max_step = [&](std::size_t a, std::size_t b) {
    double m = 0;
    for (std::size_t i = a + 1; i < b; ++i)
      m = std::max(m, std::abs(rig.frames[i].torque_Nm[0] - rig.frames[i - 1].torque_Nm[0]));
    return m;
  };
  const double before = max_step(t0 - 250, t0);
  const double during = max_step(t0, t0 + 125);
  EXPECT_LT(during, 2.0 * before + 0.05);
  EXPECT_LE(during, 400.0 * kDt_s + 0.01) << "slew limit";
}

TEST(DeviceRuntime, ParticipantAndCalibrationRefusedWhileAssisting) {
  Rig rig(kWalk);
  rig.Assist(0.3, 1.0);
  DeviceRuntime::Command c;
  c.kind = DeviceRuntime::Command::Kind::kSetParticipant;
  c.a = 80.0;
  c.code = {'P', '1'};
  EXPECT_EQ(rig.Do(c).reason, Reason::kRefusedWhileAssisting);
  EXPECT_EQ(rig.Do(DeviceRuntime::Command::Kind::kCalibrate, 3.0).reason,
            Reason::kRefusedWhileAssisting);
  ASSERT_TRUE(rig.Do(DeviceRuntime::Command::Kind::kStop).accepted);
  rig.Seconds(1.0);
  EXPECT_TRUE(rig.Do(c).accepted);
  EXPECT_DOUBLE_EQ(rig.rt->status().body_mass_kg, 80.0);
  c.a = 300.0;
  EXPECT_EQ(rig.Do(c).reason, Reason::kBadBodyMass);
}

TEST(DeviceRuntime, LevelOfAssistanceIsClampedOrRefused) {
  RuntimeConfig rc;
  rc.loa_max = 0.6;
  Rig rig(kWalk, rc);
  rig.UntilReady();
  using K = DeviceRuntime::Command::Kind;
  CommandResult r = rig.Do(K::kSetLoa, 0.9, 5.0);
  EXPECT_TRUE(r.accepted);
  EXPECT_TRUE(r.clamped);
  EXPECT_DOUBLE_EQ(r.loa_target, 0.6);
  EXPECT_DOUBLE_EQ(r.loa_rate_per_s, 0.1);  // output.loa_rate_max
  EXPECT_EQ(rig.Do(K::kSetLoa, 1.5, 0.1).reason, Reason::kBadArgument);
  EXPECT_EQ(rig.Do(K::kSetLoa, std::nan(""), 0.1).reason, Reason::kNonFinite);
  EXPECT_EQ(rig.Do(K::kSetLoa, 0.5, 0.0).reason, Reason::kBadArgument);
  rig.rt->EStop();
  rig.Ticks(2);
  EXPECT_EQ(rig.Do(K::kSetLoa, 0.5, 0.1).reason, Reason::kFaultLatched);
}

TEST(DeviceRuntime, QuietStandingCalibrationRemovesTheMountingErrors) {
  Rig rig("stand 10\n");
  rig.UntilReady();
  // Uncalibrated, the IMUs' mounting errors show up in the angles.
  TelemetryRecord rec{};
  while (rig.rt->telemetry().TryPop(&rec)) {
  }
  rig.Tick();
  ASSERT_TRUE(rig.rt->telemetry().TryPop(&rec));
  EXPECT_NEAR(rec.input.thigh[0].angle_rad, 0.05, 0.01);
  ASSERT_TRUE(rig.Do(DeviceRuntime::Command::Kind::kCalibrate, 2.0).accepted);
  rig.Seconds(2.5);
  const RuntimeStatus st = rig.rt->status();
  ASSERT_EQ(st.calibration, CalibrationState::kDone) << st.calibration_text;
  EXPECT_NEAR(st.imu[0].offset_rad, 0.05, 0.003);
  EXPECT_NEAR(st.imu[1].offset_rad, -0.035, 0.003);
  EXPECT_NEAR(st.imu[2].offset_rad, -0.06, 0.003);  // torso: sign -1
  while (rig.rt->telemetry().TryPop(&rec)) {
  }
  rig.Tick();
  ASSERT_TRUE(rig.rt->telemetry().TryPop(&rec));
  EXPECT_NEAR(rec.input.thigh[0].angle_rad, 0.0, 0.004);
  EXPECT_NEAR(rec.input.thigh[1].angle_rad, 0.0, 0.004);
  EXPECT_NEAR(rec.input.torso.angle_rad, 0.0, 0.004);
  EXPECT_NEAR(rec.input.torso.accel_vertical_mps2, 9.81, 2.0);
}

TEST(DeviceRuntime, CalibrationRefusedWhenTheWearerMoves) {
  Rig rig("stand 1\nwalk natural 20\n");
  rig.UntilReady();
  rig.Seconds(2.0);
  ASSERT_TRUE(rig.Do(DeviceRuntime::Command::Kind::kCalibrate, 1.0).accepted);
  rig.Seconds(1.5);
  EXPECT_EQ(rig.rt->status().calibration, CalibrationState::kRefused);
  EXPECT_DOUBLE_EQ(rig.rt->status().imu[0].offset_rad, 0.0);
}

TEST(DeviceRuntime, MissingImuAtStartLatchesItsStaleFault) {
  Rig rig("stand 5\nat 0 imu_dropout right 100\n");
  rig.Seconds(2.5);
  const RuntimeStatus st = rig.rt->status();
  EXPECT_EQ(st.state, RunState::kFault);
  EXPECT_EQ(st.fault, Fault::kImuStaleRight);
  EXPECT_LE(rig.PeakTorque(0), kLsb);
}

TEST(DeviceRuntime, SilentMotorFailsActivationAndLeavesItSafe) {
  Rig rig("stand 5\nat 0 can_reply_loss left 100\n");
  rig.Seconds(1.0);
  const RuntimeStatus st = rig.rt->status();
  EXPECT_NE(st.motor[0].state, device::LifecycleState::kActive);
  EXPECT_EQ(st.motor[0].error, device::MotorError::kNoReply);
  EXPECT_EQ(st.fault, Fault::kActuatorReplyLost);
  int exits = 0;
  for (const auto& tf : rig.frames) exits += tf.exit[0];
  EXPECT_GE(exits, 1) << "a motor that may have entered motor mode is told to leave it";
}

// A firmware profile whose torque field is narrower than the law's output.torque_limit
// (the AK80-9's ±18 N·m against the default 22 N·m, here ±1.5 N·m so that walking at a
// moderate level reaches it): the runtime limits every command to the field before it
// is packed, reports the profile as the limit, and the codec never has to clamp.
ak80::FirmwareProfile NarrowTorqueProfile(double t_max) {
  ak80::FirmwareProfile p = ak80::DefaultProfile();
  p.name = "test-narrow-torque";
  p.torque_Nm = {-t_max, t_max};
  return p;
}

TEST(DeviceRuntime, TorqueIsLimitedToTheFirmwareProfilesRangeBeforePackingAndReported) {
  const ak80::FirmwareProfile narrow = NarrowTorqueProfile(1.5);
  RuntimeConfig rc;
  rc.profile = &narrow;
  ASSERT_GT(rc.params[controller::ParamId::kOutTorqueLimit], 1.5);
  Rig rig(kWalk, rc);
  rig.Assist(0.5, 6.0);
  const RuntimeStatus st = rig.rt->status();
  EXPECT_DOUBLE_EQ(st.torque_limit_Nm, 1.5) << "min(output.torque_limit, profile range)";
  EXPECT_GT(st.torque_clamped, 0u);
  const double lsb = 3.0 / 4095.0;
  EXPECT_LE(rig.PeakTorque(0), 1.5 + lsb);
  EXPECT_GT(rig.PeakTorque(rig.frames.size() - 250), 1.4) << "the walking reaches the range";
  // Telemetry: what was sent is the clipped torque, and the limit says whose it was.
  TelemetryRecord rec;
  int clipped = 0, unclipped = 0;
  while (rig.rt->telemetry().TryPop(&rec)) {
    if (!rec.law_ran || rec.state != RunState::kAssisting) continue;
    bool any = false;
    for (std::size_t s = 0; s < 2; ++s) {
      const double law = rec.output.side[s].tau_cmd_Nm;
      EXPECT_LE(std::abs(rec.torque_sent_Nm[s]), 1.5);
      if (std::abs(law) > 1.5) {
        any = true;
        EXPECT_DOUBLE_EQ(rec.torque_sent_Nm[s], std::copysign(1.5, law));
        EXPECT_EQ(rec.output.side[s].limit, Fault::kLimitTorqueProfile);
      } else {
        EXPECT_DOUBLE_EQ(rec.torque_sent_Nm[s], law);
      }
    }
    if (any) {
      ++clipped;
      EXPECT_EQ(rec.output.limit, Fault::kLimitTorqueProfile);
    } else {
      ++unclipped;
      EXPECT_NE(rec.output.limit, Fault::kLimitTorqueProfile);
    }
  }
  EXPECT_GT(clipped, 10);
  EXPECT_GT(unclipped, 10);
  // The status reports it while it clips: tick until a clipping tick.
  bool seen = false;
  for (int i = 0; i < 500 && !seen; ++i) {
    rig.Tick();
    seen = rig.rt->status().limit == Fault::kLimitTorqueProfile;
  }
  EXPECT_TRUE(seen);
  // The law's own limit below the range: the profile never clips.
  controller::ParamSet p = rc.params;
  p[controller::ParamId::kOutTorqueLimit] = 1.0;
  RuntimeConfig rc2 = rc;
  rc2.params = p;
  Rig low(kWalk, rc2);
  low.Assist(0.5, 6.0);
  EXPECT_DOUBLE_EQ(low.rt->status().torque_limit_Nm, 1.0);
  EXPECT_EQ(low.rt->status().torque_clamped, 0u);
  EXPECT_LE(low.PeakTorque(0), 1.0 + lsb);
  while (low.rt->telemetry().TryPop(&rec)) {
    EXPECT_NE(rec.output.limit, Fault::kLimitTorqueProfile);
  }
}

// The kernel's CAN_ERR_CRTL error frames, as a controller driver raises them; on the
// virtual bus another endpoint plays the controller.
device::CanFrame CrtlFrame(std::uint8_t ctrl) {
  device::CanFrame f;
  f.error = true;
  f.id = 0x004;  // CAN_ERR_CRTL
  f.dlc = 8;
  f.data[1] = ctrl;
  return f;
}
constexpr std::uint8_t kTxPassive = 0x20, kCrtlActive = 0x40;  // linux/can/error.h

TEST(DeviceRuntime, ShortErrorPassiveIsReportedButNotLatched) {
  Rig rig(kWalk);
  rig.Assist(0.5, 5.0);
  rig.sniffer->Send(CrtlFrame(kTxPassive), device::Deadline::Now());
  rig.Tick();
  RuntimeStatus st = rig.rt->status();
  EXPECT_EQ(st.can_state, device::CanControllerState::kPassive);
  EXPECT_EQ(st.can_passive_events, 1u);
  rig.Seconds(0.8);
  st = rig.rt->status();
  EXPECT_NEAR(st.can_passive_s, 0.8, 0.01);
  EXPECT_EQ(st.state, RunState::kAssisting);
  EXPECT_EQ(st.fault, Fault::kNone);
  rig.sniffer->Send(CrtlFrame(kCrtlActive), device::Deadline::Now());
  rig.Tick();
  rig.Seconds(1.0);
  st = rig.rt->status();
  EXPECT_EQ(st.can_state, device::CanControllerState::kActive);
  EXPECT_EQ(st.can_passive_s, 0.0);
  EXPECT_EQ(st.state, RunState::kAssisting);
  EXPECT_EQ(st.fault, Fault::kNone);
  EXPECT_GT(rig.PeakTorque(rig.frames.size() - 250), 2.0) << "assistance went on";
}

TEST(DeviceRuntime, PersistentErrorPassiveLatchesItsFaultAndClearsOnlyOnceActive) {
  Rig rig(kWalk);
  rig.Assist(0.5, 5.0);
  ASSERT_GT(rig.PeakTorque(rig.frames.size() - 250), 2.0);
  rig.sniffer->Send(CrtlFrame(kTxPassive), device::Deadline::Now());
  const std::size_t t0 = rig.frames.size();
  rig.Seconds(0.98);
  EXPECT_EQ(rig.rt->status().fault, Fault::kNone) << "not before 1 s";
  rig.Seconds(0.1);
  RuntimeStatus st = rig.rt->status();
  EXPECT_EQ(st.fault, Fault::kCanErrorPassive);
  EXPECT_EQ(unsigned(st.fault), 9u) << "a stable number";
  EXPECT_EQ(st.state, RunState::kFault);
  // The reaction: ramp to zero within safety.fault_ramp, then exit motor mode.
  rig.Seconds(0.5);
  const double ramp_s = controller::ParamSet::Defaults()[controller::ParamId::kSafetyFaultRamp];
  const auto zero_by = t0 + std::size_t(std::ceil((1.0 + 0.01 + ramp_s) / kDt_s)) + 1;
  int exits = 0;
  for (std::size_t i = t0; i < rig.frames.size(); ++i) {
    exits += rig.frames[i].exit[0];
    if (i >= zero_by) {
      EXPECT_LE(std::abs(rig.frames[i].torque_Nm[0]), kLsb) << i - t0;
    }
  }
  EXPECT_GE(exits, 1);
  EXPECT_EQ(rig.Do(DeviceRuntime::Command::Kind::kStart).reason, Reason::kFaultLatched);
  const CommandResult refused = rig.Do(DeviceRuntime::Command::Kind::kClearFault);
  EXPECT_EQ(refused.reason, Reason::kCauseActive);
  EXPECT_EQ(refused.text, "the CAN controller is still error-passive");
  rig.sniffer->Send(CrtlFrame(kCrtlActive), device::Deadline::Now());
  rig.Tick();
  const CommandResult clear = rig.Do(DeviceRuntime::Command::Kind::kClearFault);
  ASSERT_TRUE(clear.accepted) << clear.text;
  for (int i = 0; i < 500 && rig.state() != RunState::kReady; ++i) rig.Tick();
  EXPECT_EQ(rig.state(), RunState::kReady);
}

TEST(FaultTable, EveryLatchingFaultTheDaemonRaisesHasAReaction) {
  for (Fault f : {Fault::kCanBusOff,        Fault::kCanReplyCorrupt, Fault::kCanUnknownMotor,
                  Fault::kImuChecksum,      Fault::kImuSerialLost,   Fault::kImuFilterInvalid,
                  Fault::kCanInterfaceDown, Fault::kCanErrorPassive, Fault::kNonFiniteInput,
                  Fault::kImuStaleLeft,     Fault::kImuStaleRight,   Fault::kImuStaleTorso,
                  Fault::kNonFiniteOutput,  Fault::kEstop,           Fault::kTickOverrun,
                  Fault::kActuatorOverTemp, Fault::kActuatorError,   Fault::kActuatorReplyLost,
                  Fault::kBadTimeStep,      Fault::kSensorStuck,     Fault::kConsoleLost,
                  Fault::kInputOutOfRange}) {
    EXPECT_NE(FindFaultInfo(f), nullptr) << unsigned(f);
  }
  EXPECT_EQ(FaultForErrorByte(ak80::DefaultProfile(), 1), Fault::kActuatorOverTemp);
  EXPECT_EQ(FaultForErrorByte(ak80::DefaultProfile(), 6), Fault::kActuatorError);
  EXPECT_EQ(FaultForErrorByte(*ak80::FindProfile("ak80-9-man1015"), 6), Fault::kActuatorOverTemp);
}

}  // namespace
}  // namespace exotune::runtime
