// An AK80-9 firmware profile read from a JSON file (`--firmware-profile FILE`), for
// firmware whose numbers the built-in profiles (`--profile NAME`,
// device/include/exotune/device/ak80_codec.hpp) do not match. The fields and their
// limits are in device/README.md ("Firmware profile files").
//
// Every field is checked; the first problem is reported naming the field, e.g.
// "prof.json: velocity_rad_s: min 60 is not below max 50". Setup code: reads a file,
// allocates, never runs on the loop.
#pragma once

#include <memory>
#include <string>

#include "exotune/device/ak80_codec.hpp"

namespace exotune::controller_cli {

// The profile with the storage its name and doc point into. Not copyable or movable
// (the views would dangle); held by unique_ptr.
struct LoadedProfile {
  LoadedProfile() = default;
  LoadedProfile(const LoadedProfile&) = delete;
  LoadedProfile& operator=(const LoadedProfile&) = delete;

  std::string name, doc;
  device::ak80::FirmwareProfile profile{};
};

// The profile in `path`, or nullptr with *error = "PATH: FIELD: what is wrong".
std::unique_ptr<LoadedProfile> LoadFirmwareProfile(const std::string& path, std::string* error);
// The same from JSON text; `where` names the source in messages.
std::unique_ptr<LoadedProfile> ParseFirmwareProfile(const std::string& text,
                                                    const std::string& where, std::string* error);

}  // namespace exotune::controller_cli
