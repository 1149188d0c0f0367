// Text forms of CAN frames used by the bench tools: can-utils' cansend syntax
// (`001#0102...`) and the lines candump prints. Not for the real-time path (allocates).
#pragma once

#include <string>
#include <string_view>

#include "exotune/device/can_frame.hpp"

namespace exotune::device {

// `IDHEX#DATAHEX`: 3 hex digits for a standard ID, 8 for an extended one, data in
// upper-case hex; `IDHEX#R` for a remote frame (`IDHEX#R{len}` when its DLC is not 0).
std::string FormatCansend(const CanFrame& f);

struct ParsedCanLine {
  CanFrame frame;
  std::string error;  // empty when `frame` is valid
  bool ok() const { return error.empty(); }
};

// Parses one line in any of these forms (leading/trailing blanks ignored):
//   (1700000000.123456) can0 001#0102030405060708   candump -l / log file
//   can0  001   [8]  01 02 03 04 05 06 07 08         candump (optionally with -t stamps)
//   001#0102030405060708                            bare cansend syntax
// An ID of 3 hex digits is standard, of 8 extended. CAN FD (`##`) is refused.
ParsedCanLine ParseCanLine(std::string_view line);

}  // namespace exotune::device
