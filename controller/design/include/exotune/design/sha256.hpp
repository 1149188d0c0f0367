// SHA-256 (FIPS 180-4) of a byte string, for the provenance of fitted parameter files:
// the digest of each data file is what `sha256sum FILE` prints. Pure computation.
#pragma once

#include <string>
#include <string_view>

namespace exotune::design {

// 64 lower-case hex digits.
std::string Sha256Hex(std::string_view bytes);

}  // namespace exotune::design
