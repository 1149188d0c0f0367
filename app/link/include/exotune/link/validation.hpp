// Command validation: the device's rules for what a console may ask (issue 5), in one
// place so the daemon and the tests use the same code.
//
// ValidateCommand() is pure (no DDS, no clock, no threads). LinkServer runs it on its
// command thread against the device's last reported state; what passes becomes a
// LoopCommand, which the loop applies whole at a tick boundary (ApplyToController) or
// refuses with a reason. Nothing is ever applied in part.
#pragma once

#include <cstdint>
#include <exotune/controller/controller.hpp>
#include <exotune/controller/params.hpp>
#include <string>
#include <string_view>

#include "exotune/link/types.hpp"

namespace exotune::link {

// Body mass the law accepts [kg] (Controller::SetBodyMass: open interval).
inline constexpr double kBodyMassMin_kg = 20.0;
inline constexpr double kBodyMassMax_kg = 250.0;
// How long a parameter change made while assisting cross-fades [s]: the torque follows
// the new law smoothly instead of jumping (the 5 Hz torque filter sits after it, too).
inline constexpr double kCrossfadeTime_s = 0.5;

// What the validator knows about the device.
struct DeviceView {
  DeviceState state = DeviceState::kIdle;
  controller::Fault fault = controller::Fault::kNone;  // latched fault (kNone if healthy)
  // The set a new one must be based on: the last accepted set and its version.
  controller::ParamSet params = controller::ParamSet::Defaults();
  std::uint64_t params_version = 0;
  // The device's ceiling on the level of assistance [0, 1] (a clinic or device limit):
  // a target in (loa_max, 1] is clamped to it; outside [0, 1] is refused.
  double loa_max = 1.0;
};

// A validated command: all the loop needs, trivially copyable (crosses LoopInbox).
struct LoopCommand {
  CommandKind kind = CommandKind::kStop;
  std::uint64_t request_id = 0;
  controller::ParamSet params{};                      // kSetParams: the whole new set
  std::uint64_t params_version = 0;                   // kSetParams: its version
  double loa_target = 0.0;                            // kSetLoa, after clamping [1]
  double loa_rate_per_s = 0.0;                        // kSetLoa, after clamping [1/s]
  FixedString<kParticipantCodeMax> participant_code;  // kSetParticipant
  double body_mass_kg = 0.0;                          // kSetParticipant [kg]
};

struct Verdict {
  AckResult result = AckResult::kRejected;
  Reason reason = Reason::kOk;
  std::string text;     // for the ack: names the parameter, the limit or the state
  LoopCommand command;  // valid when result != kRejected
  bool accepted() const { return result != AckResult::kRejected; }
};

// The rules, in order: known kind; console id; then per kind -
//   kSetParams: at most kMaxParamsOnWire values; schema hash equal to the device's; every
//     table name exactly once (unknown, duplicate and missing names refused, named);
//     every value finite and within its bounds; the set's cross-rules (ValidateSet);
//     based_on_version equal to the current version (optimistic concurrency: a stale set
//     is refused); while assisting, only `live` parameters may differ from the current
//     set. Accepted sets get version params_version + 1.
//   kSetParticipant: code 1-32 chars of [A-Za-z0-9._-]; mass finite in (20, 250) kg;
//     refused while assisting.
//   kSetLoa: finite; target in [0, 1] (else refused as absurd), clamped to loa_max; rate
//     > 0, clamped to output.loa_rate_max; refused while a fault is latched.
//   kStart: refused while a fault is latched or before the device is ready.
//   kStop, kEstop, kClearFault: accepted in every state.
//   kCalibrate: refused while assisting or before the device is ready.
Verdict ValidateCommand(const Command& c, const DeviceView& view);

// Builds a whole ParamSet from names and values (every table entry exactly once, each
// valid, the set consistent). kOk, or the reason with *text naming the parameter.
Reason ParseParamSet(const std::vector<NamedValue>& values, controller::ParamSet* out,
                     std::string* text);

// What the loop made of a LoopCommand at the tick boundary. `text` must point to static
// storage (the loop does not allocate).
struct LoopVerdict {
  bool accepted = true;
  Reason reason = Reason::kOk;
  std::string_view text;
  bool clamped = false;         // the loop clamped the LoA target or rate further
  double loa_target = 0.0;      // as the loop accepted it
  double loa_rate_per_s = 0.0;  // as the loop accepted it
  std::uint64_t t_us = 0;       // device time of the tick that applied it
};

// Blends from one parameter set to another over a stated time (kCrossfadeTime_s).
// Only `live` parameters are interpolated (the others cannot differ while assisting).
// @note real-time safe: no allocation.
class ParamCrossfade {
 public:
  void Start(const controller::ParamSet& from, const controller::ParamSet& to,
             double duration_s = kCrossfadeTime_s) noexcept;
  bool active() const noexcept { return active_; }
  void Cancel() noexcept { active_ = false; }
  // Advances by dt_s; returns the set for this tick (== the target once done).
  const controller::ParamSet& Step(double dt_s) noexcept;
  const controller::ParamSet& target() const noexcept { return to_; }

 private:
  controller::ParamSet from_{}, to_{}, now_{};
  double t_s_ = 0.0, duration_s_ = kCrossfadeTime_s;
  bool active_ = false;
};

// The standard way to apply a LoopCommand to the law, on the RT thread at a tick
// boundary: kSetParams (cross-faded while assisting, else immediate), kSetParticipant
// (SetBodyMass), kSetLoa (RequestLoa; reports further clamps), kClearFault. kStart,
// kStop and kEstop are the caller's state machine: they return accepted untouched.
// @note real-time safe.
LoopVerdict ApplyToController(const LoopCommand& cmd, DeviceState state, controller::Controller* c,
                              ParamCrossfade* fade) noexcept;

}  // namespace exotune::link
