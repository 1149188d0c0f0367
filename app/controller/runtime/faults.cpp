#include "runtime/faults.hpp"

namespace exotune::runtime {

std::string_view ToString(Reaction r) {
  switch (r) {
    case Reaction::kRampHold:
      return "ramp to 0 N·m, motors stay in motor mode at zero torque";
    case Reaction::kRampExit:
      return "ramp to 0 N·m, then exit motor mode";
    case Reaction::kReportOnly:
      return "reported; assistance holds its level, the ramp freezes";
  }
  return "unknown";
}

const FaultInfo* FindFaultInfo(Fault f) {
  for (const FaultInfo& i : kFaultTable) {
    if (i.fault == f) return &i;
  }
  return nullptr;
}

bool ExitsMotorMode(Fault f) {
  const FaultInfo* i = FindFaultInfo(f);
  return i && i->reaction == Reaction::kRampExit;
}

Fault FaultForErrorByte(const device::ak80::FirmwareProfile& profile, std::uint8_t code) {
  if (code == 0) return Fault::kNone;
  // 1 over-temperature in both lists; MAN1015 adds 6 = MOSFET over-temperature.
  if (code == 1) return Fault::kActuatorOverTemp;
  if (code == 6 && profile.error_codes == device::ak80::ErrorCodeList::kMan1015)
    return Fault::kActuatorOverTemp;
  return Fault::kActuatorError;
}

}  // namespace exotune::runtime
