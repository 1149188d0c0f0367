#include <cstdlib>
#include <exotune/storage/store.hpp>

namespace exotune::storage {

std::string DefaultDbPath() {
  if (const char* x = std::getenv("XDG_DATA_HOME"); x && *x) {
    return std::string(x) + "/exotune/exotune.db";
  }
  if (const char* h = std::getenv("HOME"); h && *h) {
    return std::string(h) + "/.local/share/exotune/exotune.db";
  }
  return "exotune.db";
}

}  // namespace exotune::storage
