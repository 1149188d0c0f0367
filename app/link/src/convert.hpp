// C++ values <-> the idlc-generated C types (private to exotune_link).
#pragma once

#include <string>
#include <vector>

#include "exotune/link/types.hpp"
#include "exotune_link.h"

namespace exotune::link::detail {

void ToMsg(const std::string& device_id, const TelemetrySample& s, exotune_msgs_Telemetry* m);
void FromMsg(const exotune_msgs_Telemetry& m, TelemetrySample* s);

void ToMsg(const std::string& device_id, const DeviceStatus& s, exotune_msgs_Status* m);
void FromMsg(const exotune_msgs_Status& m, DeviceStatus* s);

// Sequences point into *storage (the caller keeps it alive until dds_write returns).
void ToMsg(const std::string& device_id, const AppliedParams& p, exotune_msgs_AppliedParams* m,
           std::vector<exotune_msgs_NamedValue>* storage);
void FromMsg(const exotune_msgs_AppliedParams& m, AppliedParams* p);

void ToMsg(const Command& c, exotune_msgs_Command* m,
           std::vector<exotune_msgs_NamedValue>* storage);
void FromMsg(const exotune_msgs_Command& m, Command* c);

void ToMsg(const Ack& a, exotune_msgs_Ack* m);
void FromMsg(const exotune_msgs_Ack& m, Ack* a);

}  // namespace exotune::link::detail
