// The simulated wearer: a scenario of activities played from the normative data
// (assets/normative, read with exotune::io::ReadNormativeDir), with stride-to-stride
// variability, and faults scheduled at given times (app/controller/README.md
// "Scenario files").
//
//   # comment                       (also after any line)
//   seed 7                          noise and stride variability
//   variability 1                   scale of the stride-to-stride variability (0: none)
//   mass 70                         wearer's body mass [kg] (normative moment in N·m)
//   stand 5                         quiet standing, 5 s
//   walk natural 20                 walk SPEED for 20 s; SPEED one of very_slow, slow,
//                                   natural, medium, fast (bovi2011 XS, S, natural, M, L)
//   stairs up 15 / stairs down 15   stair ascent / descent
//   sit 5                           seated
//   sit_to_stand [S]                one rise (its measured duration), then standing
//                                   for the rest of S if given
//   stand_to_sit [S]
//   repeat                          (last line) play the activities again from the top
//   at 12.5 imu_dropout left 0.5    a fault at t = 12.5 s (see FaultKind) lasting 0.5 s
//
// Errors throw std::runtime_error naming the file, line and what is wrong.
//
// Kinematics are pure functions of time once the scenario is built (strides are
// drawn up front), so the simulator can evaluate them anywhere, e.g. at IMU sample
// times and for finite differences.
#pragma once

#include <array>
#include <cstdint>
#include <exotune/controller/evaluator.hpp>
#include <string>
#include <vector>

namespace exotune::runtime {

enum class FaultKind : std::uint8_t {
  kImuDropout,        // target IMU: no packets (left|right|torso)
  kImuCorrupt,        // target IMU: the packets of every `code`-th sample (default 1: all)
                      // with a broken checksum
  kImuLost,           // target IMU: the serial port disappears (kClosed)
  kImuFilterInvalid,  // target IMU: filter state 1 (init), Euler valid flag 0
  kImuStuck,          // target IMU: repeats its last reading (time stamps advance)
  kCanReplyLoss,      // target motor (left|right): its replies are lost
  kMotorOverTemp,     // target motor: reports 95 degC (error byte 1 follows the model)
  kMotorError,        // target motor: error byte `code` (default 2, over-current)
  kCanDown,           // the CAN interface goes down
  kCanPassive,        // the CAN controller reports error-passive (error frames), then active
  kCanBusOff,         // the CAN controller goes bus-off (error frame CAN_ERR_BUSOFF, sends
                      // fail with kBusOff), then restarts (CAN_ERR_RESTARTED), as with
                      // the kernel's restart-ms
  kCanReplyCorrupt,   // target motor: every `code`-th reply (default 2) has 4 data bytes
  kCanStranger,       // a node with motor ID `code` (default 3) replies on the bus every tick
};
std::string_view ToString(FaultKind k);
// nullopt-like: false if the name is unknown.
bool ParseFaultKind(std::string_view name, FaultKind* out);

struct ScheduledFault {
  double at_s = 0.0;
  FaultKind kind = FaultKind::kImuDropout;
  int target = 0;            // IMU 0 left, 1 right, 2 torso; motor 0 left, 1 right
  double duration_s = 1e30;  // how long it lasts (default: to the end)
  // kMotorError: the error byte (default 2); kImuCorrupt, kCanReplyCorrupt: one sample
  // or reply in `code` is corrupt (defaults 1, 2); kCanStranger: its motor ID (3).
  int code = 2;
};
// Parses "KIND [TARGET] [DURATION] [CODE]" (the part after "at T"); throws on errors.
ScheduledFault ParseFaultSpec(double at_s, const std::vector<std::string>& words);

// The wearer's body at one instant (controller conventions: rad, flexion positive,
// torso forward lean positive).
struct BodyState {
  std::array<double, 2> thigh_rad{}, thigh_vel_rad_s{}, thigh_acc_rad_s2{};
  double torso_rad = 0.0, torso_vel_rad_s = 0.0;
  std::array<double, 2> hip_rad{}, hip_vel_rad_s{};
  // Normative biological hip moment [N·m/kg] (0 where the data has none).
  std::array<double, 2> moment_Nm_per_kg{};
  // Heel-strike transient: time since this side's last strike [s] (large: none), and
  // the transient amplitudes of the current activity (evaluator.cpp's strike model).
  std::array<double, 2> since_strike_s{1e9, 1e9};
  double strike_thigh_mps2 = 0.0, strike_pelvis_mps2 = 0.0;
  int segment = 0;  // index into Scenario::segments()
};

class Scenario {
 public:
  struct Segment {
    std::string label;  // "walk natural", "stand", ...
    int activity = -1;  // index into the normative activities; -1: static posture
    bool cyclic = false;
    bool single = false;  // sit-to-stand / stand-to-sit
    double t0_s = 0.0, duration_s = 0.0;
    // Static posture [rad] (thigh both sides, torso), used when activity < 0.
    double thigh_rad = 0.0, torso_rad = 0.0;
    // Cyclic: stride start times and per-stride variability (size = strides + 1).
    std::vector<double> stride_t0_s, stride_T_s, amp, offset_l, offset_r;
  };

  // Reads FILE (see above) against the normative data in `normative_dir`.
  static Scenario FromFile(const std::string& path, const std::string& normative_dir);
  static Scenario FromText(const std::string& text, const std::string& normative_dir,
                           const std::string& name = "<scenario>");
  // The built-in demo: stand, walk at three speeds, stairs, sit, sit-to-stand, repeat.
  static std::string DefaultText();

  BodyState At(double t_s) const;
  double duration_s() const { return duration_s_; }  // of one pass
  bool repeat() const { return repeat_; }
  double mass_kg() const { return mass_kg_; }
  std::uint64_t seed() const { return seed_; }
  const std::vector<Segment>& segments() const { return segments_; }
  const std::vector<ScheduledFault>& faults() const { return faults_; }
  const std::string& segment_label(int i) const { return segments_[std::size_t(i)].label; }

 private:
  struct Pose {
    std::array<double, 2> thigh{};
    double torso = 0.0;
    std::array<double, 2> moment{};
  };
  Pose PoseAt(const Segment& s, double t_s, BodyState* strikes) const;
  void Build(const std::vector<controller::NormativeActivity>& data);

  std::vector<controller::NormativeActivity> activities_;
  std::vector<Segment> segments_;
  std::vector<ScheduledFault> faults_;
  double duration_s_ = 0.0;
  double variability_ = 1.0;
  double mass_kg_ = 70.0;
  std::uint64_t seed_ = 1;
  bool repeat_ = false;
};

}  // namespace exotune::runtime
