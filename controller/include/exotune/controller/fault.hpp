// Fault and limit codes (STYLE.md R8). Numbers are stable and never reused:
//   1-31   device and transport (reported by device/, latched by the daemon)
//   32-95  latched safety faults: torque ramps to zero, a clinician clears them
//   96+    non-latching "limit active" codes, each naming the parameter responsible
#pragma once

#include <cstdint>
#include <string_view>

namespace exotune::controller {

enum class Fault : std::uint16_t {
  kNone = 0,
  // 1-31: device and transport.
  kCanBusOff = 1,
  kCanReplyMissing = 2,
  kCanReplyCorrupt = 3,
  kCanUnknownMotor = 4,
  kImuChecksum = 5,
  kImuSerialLost = 6,
  kImuFilterInvalid = 7,
  kCanInterfaceDown = 8,
  kCanErrorPassive = 9,  // the CAN controller stayed error-passive (runtime: > 1 s)
  // 32-95: latched safety faults.
  kNonFiniteInput = 32,
  kImuStaleLeft = 33,
  kImuStaleRight = 34,
  kImuStaleTorso = 35,
  kNonFiniteOutput = 36,
  kEstop = 37,
  kTickOverrun = 38,
  kActuatorOverTemp = 39,
  kActuatorError = 40,
  kActuatorReplyLost = 41,
  kBadTimeStep = 42,
  kSensorStuck = 43,
  kConsoleLost = 44,      // reported, not latched: assistance holds (DESIGN.md section 5)
  kInputOutOfRange = 45,  // finite but beyond what the sensors can report (corrupt data)
  // 96+: limits active (not faults).
  kLimitTorque = 96,     // output.torque_limit
  kLimitSlew = 97,       // output.slew_limit
  kLimitLoaRate = 98,    // output.loa_rate_max
  kLimitLoaTarget = 99,  // level of assistance outside [0, 1]
  // The actuator firmware profile's torque range (the MIT frame's torque field, e.g.
  // ±18 N·m) clipped the command, below output.torque_limit (set by the device runtime).
  kLimitTorqueProfile = 100,
};

constexpr bool IsLatching(Fault f) {
  const auto v = static_cast<std::uint16_t>(f);
  return v >= 1 && v < 96 && f != Fault::kConsoleLost;
}

constexpr std::string_view ToString(Fault f) {
  switch (f) {
    case Fault::kNone:
      return "none";
    case Fault::kCanBusOff:
      return "CAN bus off";
    case Fault::kCanReplyMissing:
      return "CAN reply missing";
    case Fault::kCanReplyCorrupt:
      return "CAN reply corrupt";
    case Fault::kCanUnknownMotor:
      return "CAN reply from unknown motor";
    case Fault::kImuChecksum:
      return "IMU checksum errors";
    case Fault::kImuSerialLost:
      return "IMU serial port lost";
    case Fault::kImuFilterInvalid:
      return "IMU orientation invalid";
    case Fault::kCanInterfaceDown:
      return "CAN interface down";
    case Fault::kCanErrorPassive:
      return "CAN controller error-passive";
    case Fault::kNonFiniteInput:
      return "non-finite sensor value";
    case Fault::kImuStaleLeft:
      return "left thigh IMU stale";
    case Fault::kImuStaleRight:
      return "right thigh IMU stale";
    case Fault::kImuStaleTorso:
      return "torso IMU stale";
    case Fault::kNonFiniteOutput:
      return "non-finite torque";
    case Fault::kEstop:
      return "emergency stop";
    case Fault::kTickOverrun:
      return "control loop overrun";
    case Fault::kActuatorOverTemp:
      return "actuator over temperature";
    case Fault::kActuatorError:
      return "actuator error flag";
    case Fault::kActuatorReplyLost:
      return "actuator replies lost";
    case Fault::kBadTimeStep:
      return "bad time step";
    case Fault::kSensorStuck:
      return "sensor stuck";
    case Fault::kConsoleLost:
      return "console lost";
    case Fault::kInputOutOfRange:
      return "sensor value out of range";
    case Fault::kLimitTorque:
      return "torque limit active";
    case Fault::kLimitSlew:
      return "slew limit active";
    case Fault::kLimitLoaRate:
      return "assistance ramp rate limited";
    case Fault::kLimitLoaTarget:
      return "assistance target clamped";
    case Fault::kLimitTorqueProfile:
      return "torque limited by the actuator's firmware profile";
  }
  return "unknown fault";
}

}  // namespace exotune::controller
