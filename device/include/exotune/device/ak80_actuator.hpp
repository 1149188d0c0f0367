// The AK80-9 actuators on one CAN bus: lifecycle and reply supervision (STYLE.md R9).
//
// Lifecycle of each motor, driven by the loop's ticks (nothing here blocks: every call
// sends at most a few frames with Deadline::Now() and returns):
//
//   kUnconfigured --Configure()--> kInactive --BeginActivate()--> kActivating
//        kActivating: zero-torque command, enter motor mode, zero-torque command again;
//                     each step waits for the motor's reply (PROTOCOLS.md 1.1: one reply
//                     per frame), retried, then --> kActive, or --> kError (no reply, or
//                     an error byte in the reply)
//   kActive --BeginDeactivate()--> kDeactivating: zero torque, exit motor mode, wait for
//                     the exit reply --> kInactive (also after a timeout: the exit frame
//                     went out, the motor just did not confirm; counted). While the frames
//                     cannot be sent (interface down, bus-off) it stays kDeactivating and
//                     retries: the motor still holds its last command.
//   any --Cleanup()--> kUnconfigured
//
// Configure() is read-only: it drains what is on the bus and sends nothing, so a
// configured but inactive exoskeleton never moves. The zero-torque command before
// "enter" is DFKI's precaution (PROTOCOLS.md 4): the firmware may remember its last
// command and kick when motor mode is entered.
//
// Replies are routed on data[0] (the motor ID) and the DLC, never on the arbitration ID
// alone (PROTOCOLS.md 1.1). Every reply is decoded with the firmware profile; frames
// that are not replies of our motors are counted by kind (corrupt, unknown motor, error
// frames). The bus does not decide what a condition means for the exoskeleton: the
// daemon maps the counters and ages to faults (app/controller/README.md).
//
// Commands are pure torque: MIT p = v = kp = kd = 0, t_ff = torque. Positive torque is
// the motor's positive direction; the daemon applies the mounting sign per side.
//
// Thread safety: none; the loop thread owns an Ak80Bus.
// @note Poll/SendTorque and the lifecycle calls are real-time safe (no allocation).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/can_bus.hpp"

namespace exotune::device {

enum class LifecycleState : std::uint8_t {
  kUnconfigured,
  kInactive,      // configured, motor mode off (or not known to be on): no torque
  kActivating,    // entering motor mode at zero torque
  kActive,        // motor mode, accepting torque commands
  kDeactivating,  // zero torque sent, exiting motor mode
  kError,         // activation failed; the motor is left with zero torque / exit sent
};
std::string_view ToString(LifecycleState s);

// Why a motor went to kError.
enum class MotorError : std::uint8_t {
  kNone,
  kNoReply,     // no reply during activation, after all retries
  kErrorByte,   // the reply during activation carried a non-zero error byte
  kSendFailed,  // the bus refused the frame (interface down, bus-off)
};
std::string_view ToString(MotorError e);

// What the host last heard from one motor.
struct MotorReading {
  bool have = false;          // at least one reply since Configure()
  std::uint64_t t_us = 0;     // host time the last reply was taken from the bus
  ak80::MitReply reply{};     // the last reply, output side, motor's sign
  std::uint64_t replies = 0;  // replies since Configure()
};

struct Ak80BusCounters {
  std::uint64_t frames = 0;             // every frame received
  std::uint64_t corrupt = 0;            // not decodable as a reply (length, special, RTR, ...)
  std::uint64_t unknown_motor = 0;      // a well-formed reply whose data[0] is not ours
  std::uint64_t error_frames = 0;       // SocketCAN error frames (controller, bus)
  std::uint64_t send_failures = 0;      // Send() returned an error (not sent)
  std::uint64_t unconfirmed_exits = 0;  // exit motor mode sent, no reply before the timeout
  // Torque commands whose values the codec had to clamp to the profile's ranges. The
  // daemon limits torque to the profile's range before SendTorque, so this stays 0
  // there; the codec's clamp is the last line, not the limit.
  std::uint64_t clamped_commands = 0;
  std::uint64_t passive_events = 0;  // error frames: transitions into error-passive
  std::uint64_t bus_off_events = 0;  // error frames: transitions into bus-off
};

struct Ak80BusOptions {
  // How long one activation/deactivation step waits for the motor's reply.
  std::uint64_t step_timeout_us = 50'000;
  int step_attempts = 3;  // frames sent per step before giving up
};

class Ak80Bus {
 public:
  static constexpr std::size_t kMaxMotors = 4;

  // The bus and the profile must outlive this object. `motor_ids`: 1..255, distinct.
  Ak80Bus(CanBus* bus, const ak80::FirmwareProfile& profile, std::array<int, 2> motor_ids,
          Ak80BusOptions options = {});

  std::size_t size() const { return count_; }
  int motor_id(std::size_t i) const { return motors_[i].id; }

  // --- Lifecycle ---
  // Read only: drains the bus, resets readings and counters. Sends nothing.
  void Configure();
  // Starts activating every motor that is kInactive or kError.
  void BeginActivate(std::uint64_t now_us);
  // Zero torque and exit motor mode on every motor that is (or may be) in motor mode.
  void BeginDeactivate(std::uint64_t now_us);
  void Cleanup();

  // --- Every tick ---
  // Takes every frame waiting on the bus (never waits), routes replies to motors, and
  // advances activation/deactivation (timeouts and retries). Returns the last status
  // of the bus (kOk, kBusOff, kBusErrorPassive, kInterfaceDown, ...).
  Status Poll(std::uint64_t now_us);
  // One MIT torque command to motor i, only if it is kActive (else nothing is sent and
  // kInvalid returned). Non-finite torque is refused by the codec (kInvalid, nothing
  // sent): the daemon's finite guard sits before this. Torque beyond the profile's
  // range is clamped by the codec and counted (counters().clamped_commands).
  Status SendTorque(std::size_t i, double torque_Nm, std::uint64_t now_us);

  LifecycleState state(std::size_t i) const { return motors_[i].state; }
  MotorError error(std::size_t i) const { return motors_[i].error; }
  bool all_active() const;
  bool all_inactive() const;  // kInactive, kUnconfigured or kError: nothing in motion
  const MotorReading& reading(std::size_t i) const { return motors_[i].reading; }
  // Time since the last reply of motor i (since the first command sent to it if it never
  // replied); 0 if nothing was ever sent.
  std::uint64_t reply_age_us(std::size_t i, std::uint64_t now_us) const;
  // Commands sent to motor i since its last reply.
  std::uint32_t unanswered(std::size_t i) const { return motors_[i].unanswered; }
  // The last frame sent to motor i (for tests and telemetry).
  const CanFrame& last_sent(std::size_t i) const { return motors_[i].last_sent; }
  const Ak80BusCounters& counters() const { return counters_; }
  // What the bus said the last time it was read (Poll) and written (any Send): kOk, or
  // kBusOff, kBusErrorPassive, kInterfaceDown, kIoError... Each is replaced by the next
  // read or write, so a bus that came back reads kOk again.
  Status poll_status() const { return poll_status_; }
  Status send_status() const { return send_status_; }
  const ak80::FirmwareProfile& profile() const { return profile_; }
  // The CAN controller's state as the error frames on this bus last reported it
  // (ErrorFrameState); kActive until one says otherwise (and after Configure()).
  CanControllerState can_state() const { return can_state_; }

 private:
  enum class Step : std::uint8_t { kNone, kZeroBefore, kEnter, kZeroAfter, kZeroExit, kExit };
  struct Motor {
    int id = 0;
    LifecycleState state = LifecycleState::kUnconfigured;
    MotorError error = MotorError::kNone;
    MotorReading reading{};
    Step step = Step::kNone;
    int attempts = 0;
    std::uint64_t step_sent_us = 0;
    std::uint64_t replies_at_step = 0;
    std::uint32_t unanswered = 0;
    std::uint64_t first_unanswered_us = 0;
    CanFrame last_sent{};
  };

  Status SendFrame(Motor& m, const CanFrame& f, std::uint64_t now_us);
  void SendStep(Motor& m, std::uint64_t now_us);
  void AdvanceStep(Motor& m, std::uint64_t now_us);
  void OnFrame(const CanFrame& f, std::uint64_t now_us);

  CanBus* bus_;
  const ak80::FirmwareProfile& profile_;
  Ak80BusOptions options_;
  std::array<Motor, kMaxMotors> motors_{};
  std::size_t count_ = 0;
  Ak80BusCounters counters_{};
  Status poll_status_{};
  Status send_status_{};
  CanControllerState can_state_ = CanControllerState::kActive;
};

}  // namespace exotune::device
