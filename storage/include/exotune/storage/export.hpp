// Export and import: a session to CSV (events and telemetry), a profile to the
// parameter file format of exotune::params_io (JSON, SI units) and back.
//
// Files are written atomically (FILE.tmp.<pid>, fsync, rename), so an interrupted
// export never leaves a partial file under the final name.
#pragma once

#include <cstdint>
#include <exotune/storage/store.hpp>
#include <string>
#include <vector>

namespace exotune::storage {

struct SessionExport {
  std::string session_csv;    // DIR/session-ID.csv: key,value metadata
  std::string events_csv;     // DIR/session-ID-events.csv
  std::string telemetry_csv;  // DIR/session-ID-telemetry.csv
  std::size_t events = 0;
  std::size_t samples = 0;
};

// Columns of the telemetry CSV: recording_id,t_us,t_s, the channels of kChannelNames,
// fault,heel_strike_left,heel_strike_right (NaN is an empty field). Events CSV:
// event_id,t_us,time_utc,kind,description,data (data is the event's JSON).
SessionExport ExportSessionCsv(Store& store, std::int64_t session_id, const std::string& dir);

// The profile as a parameter file: {"schema_hash", "params", "provenance": {participant,
// version, parent_version, author, created_utc, feedback_note, source, saved_schema_hash}}.
std::string ProfileToJsonText(const Profile& p);

// A parameter file parsed and validated like a stored profile: unknown names are
// listed and ignored, missing names take defaults and are listed, out-of-range or
// non-numeric values throw StorageError kInvalid naming the parameter. A different
// schema_hash is reported (schema_matches = false), not refused: names carry meaning.
Profile ParseProfileJson(const std::string& text, const std::string& what);

struct ImportRequest {
  std::string participant_code;
  std::string file;
  std::string author;
  std::string feedback_note;            // default: "imported from FILE"
  std::optional<int> based_on_version;  // default: the latest version (see below)
  bool based_on_latest = true;          // ignore based_on_version, use the latest
  bool make_active = true;
};
struct ImportResult {
  ProfileMeta meta;
  std::vector<std::string> unknown_names;
  std::vector<std::string> defaulted_names;
  bool schema_matches = true;
  std::string file_schema_hash;  // "" when the file has none
};
// Read, validate and save FILE as a new version (one transaction).
ImportResult ImportProfile(Store& store, const ImportRequest& r);

// Write text to path atomically (tmp + fsync + rename). Throws StorageError kIo.
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace exotune::storage
