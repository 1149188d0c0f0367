// Parameter files: JSON, SI units, keyed by the table's names (controller/params.hpp).
//
//   {
//     "schema_hash": "74730a3499c8f741",      // the table's schema hash, hex
//     "params": {"gait.k_ext.left": 1.2, ...}, // name -> value in SI units
//     "provenance": {...}                      // optional, free-form, kept as is
//   }
//
// Reading is strict: an unknown name, a value out of bounds or not a number, a missing
// or different schema hash are errors that name the parameter. Missing names take the
// table default and are listed in `defaulted` so callers can flag them.
// Setup-time code: may allocate and throw std::runtime_error only where documented.
#pragma once

#include <exotune/controller/params.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace exotune::io {

std::string SchemaHashHex();  // kSchemaHash as 16 lower-case hex digits

struct ParamFileContent {
  controller::ParamSet params = controller::ParamSet::Defaults();
  std::vector<std::string> defaulted;  // names absent from the file, set to defaults
  nlohmann::json provenance;           // null if absent
};

// Parse a parameter document. Throws std::runtime_error with a message naming the
// offending parameter (or the schema hash) on any error. If `require_hash` is false a
// missing "schema_hash" is accepted (a different one never is).
ParamFileContent ParamsFromJson(const nlohmann::json& doc, bool require_hash = true);
nlohmann::json ParamsToJson(const controller::ParamSet& p,
                            const nlohmann::json& provenance = nullptr);

// Read a file (throws with the path in the message) / write atomically: the document
// goes to FILE.tmp.<pid>, is flushed and fsync'ed, then renamed over FILE, so a crash
// never leaves a partial file behind.
ParamFileContent ReadParamFile(const std::string& path);
void WriteJsonAtomically(const std::string& path, const nlohmann::json& doc);

}  // namespace exotune::io
