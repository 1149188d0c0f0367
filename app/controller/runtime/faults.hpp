// Device conditions -> controller::Fault, and the defined reaction to every fault the
// daemon can latch (app/controller/README.md "Faults" prints this table).
//
// Every latched fault is raised into the law (Controller::RaiseFault) or latched by it,
// so the reaction always starts the same way: the law's output ramps linearly to zero
// over safety.fault_ramp (0.2 s by default, at most 1 s by the table's bounds), the
// fault number is latched, and assistance resumes only after ClearFault() and a new
// Start(). What differs is what happens to the motors once the ramp is over.
#pragma once

#include <cstdint>
#include <exotune/controller/fault.hpp>
#include <string_view>

#include "exotune/device/ak80_codec.hpp"

namespace exotune::runtime {

enum class Reaction : std::uint8_t {
  kRampHold,    // ramp to zero; the motors stay in motor mode at zero torque
  kRampExit,    // ramp to zero (as far as the motor still listens), then exit motor mode;
                // ClearFault re-activates the motors (enter motor mode at zero torque)
  kReportOnly,  // not latched: reported in the status (kConsoleLost holds assistance)
};
std::string_view ToString(Reaction r);

struct FaultInfo {
  controller::Fault fault;
  std::string_view detected;  // what raises it
  Reaction reaction;
  std::string_view clears;  // what must be true for ClearFault to be accepted
};

using controller::Fault;
inline constexpr FaultInfo kFaultTable[] = {
    {Fault::kCanBusOff, "the CAN controller reports bus-off", Reaction::kRampExit,
     "the bus is error-active again and both motors reply"},
    {Fault::kCanReplyCorrupt,
     "more than 3 frames in a second that are not valid replies (wrong length, special)",
     Reaction::kRampExit, "always (the counter restarts)"},
    {Fault::kCanUnknownMotor, "a reply from a motor ID that is not configured", Reaction::kRampExit,
     "always (check the wiring and IDs)"},
    {Fault::kImuChecksum, "more than 10 rejected MIP stretches in a second on one IMU",
     Reaction::kRampHold, "the IMU delivers valid samples"},
    {Fault::kImuSerialLost, "an IMU's serial port failed (unplugged, I/O error)",
     Reaction::kRampHold, "not clearable: restart the daemon"},
    {Fault::kImuFilterInvalid, "an IMU sample without a valid orientation (filter state/flag)",
     Reaction::kRampHold, "the IMU delivers valid samples"},
    {Fault::kCanInterfaceDown, "the CAN interface is down", Reaction::kRampExit,
     "the interface is up and both motors reply"},
    {Fault::kCanErrorPassive,
     "the CAN controller reports error-passive for more than 1 s (reported at once)",
     Reaction::kRampExit,
     "the controller is error-active (or warning) again and both motors reply"},
    {Fault::kNonFiniteInput, "the law got a non-finite sensor value", Reaction::kRampHold,
     "always"},
    {Fault::kImuStaleLeft, "no valid left thigh sample for safety.stale_timeout",
     Reaction::kRampHold, "the IMU delivers valid samples"},
    {Fault::kImuStaleRight, "no valid right thigh sample for safety.stale_timeout",
     Reaction::kRampHold, "the IMU delivers valid samples"},
    {Fault::kImuStaleTorso, "no valid torso sample for safety.stale_timeout", Reaction::kRampHold,
     "the IMU delivers valid samples"},
    {Fault::kNonFiniteOutput, "the law produced a non-finite torque (the last one, ramping, sent)",
     Reaction::kRampHold, "always"},
    {Fault::kEstop, "EStop() (console, link) or the estop input", Reaction::kRampHold, "always"},
    {Fault::kTickOverrun, "a tick started more than 20 ms late (the motors held a command)",
     Reaction::kRampHold, "always"},
    {Fault::kActuatorOverTemp,
     "a reply's temperature above the limit (75 C), or error byte over-temperature",
     Reaction::kRampExit, "the temperature is 10 K below the limit and the error byte is 0"},
    {Fault::kActuatorError, "a reply with another non-zero error byte, or activation refused",
     Reaction::kRampExit, "the error byte is 0 after re-activation"},
    {Fault::kActuatorReplyLost,
     "no reply from a motor for the reply timeout (--reply-timeout-ms, default 20 ms: 5 ticks at "
     "250 Hz)",
     Reaction::kRampExit, "the motor replies again"},
    {Fault::kBadTimeStep, "the law was given dt outside [0.1 ms, 100 ms]", Reaction::kRampHold,
     "always"},
    {Fault::kSensorStuck, "an IMU repeats bit-identical readings for 50 samples",
     Reaction::kRampHold, "the IMU's readings change again"},
    {Fault::kInputOutOfRange,
     "the law got a finite sensor value beyond what the sensors report (|angle| > pi, "
     "|acceleration| > 16 g, |hip velocity| > 50 rad/s)",
     Reaction::kRampHold, "always"},
    {Fault::kConsoleLost, "the commanding console went away (FreezeRamp(true))",
     Reaction::kReportOnly, "a console is back (FreezeRamp(false))"},
};

const FaultInfo* FindFaultInfo(Fault f);
// True for faults after whose ramp the motors leave motor mode.
bool ExitsMotorMode(Fault f);
// The fault an MIT error byte means under the profile's error list (0: kNone).
Fault FaultForErrorByte(const device::ak80::FirmwareProfile& profile, std::uint8_t code);

}  // namespace exotune::runtime
