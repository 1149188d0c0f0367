// exotune's database: participants, versioned profiles, sessions, events and telemetry
// recordings in one SQLite file (DESIGN.md section 7, issue 6).
//
// Guarantees (each has a test in tests/storage/):
//   - Opening checks before it writes: a file that is not SQLite, an SQLite database
//     of another application, a database that fails its integrity check or one made by
//     a newer exotune is refused with a StorageError naming the file and the reason,
//     and its bytes are left exactly as they were.
//   - The schema is migrated forward by PRAGMA user_version, one transaction per step.
//   - WAL journal, foreign keys on, a busy timeout so two processes can share the file.
//   - Every write is one transaction. Profile, participant, session and event commits
//     run with synchronous=FULL (durable once the call returns); telemetry chunks with
//     NORMAL (consistent, the last chunks may be lost on power loss, not on a crash).
//   - Profile versions are immutable (triggers refuse UPDATE and DELETE); a save names
//     the version it is based on and fails with ConflictError if another writer saved
//     in between (optimistic concurrency), so nothing is silently overwritten.
//   - A failed write (disk full, read-only) throws, rolls back completely and leaves
//     the connection usable; what was saved before stays.
//
// Thread safety: a Store is one SQLite connection; use it from one thread at a time.
// Several Stores (in one or several processes) may open the same file.
#pragma once

#include <cstdint>
#include <exotune/controller/params.hpp>
#include <exotune/storage/error.hpp>
#include <exotune/storage/events.hpp>
#include <exotune/storage/telemetry.hpp>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

struct sqlite3;

namespace exotune::storage {

// The schema version this build reads and writes (PRAGMA user_version).
inline constexpr int kSchemaVersion = 2;
// PRAGMA application_id of an exotune database: 'EXTU'.
inline constexpr std::int32_t kApplicationId = 0x45585455;

// $XDG_DATA_HOME/exotune/exotune.db, else ~/.local/share/exotune/exotune.db.
std::string DefaultDbPath();

enum class IntegrityCheck : std::uint8_t {
  kNone,   // trust the file (tests of other layers)
  kQuick,  // PRAGMA quick_check: b-tree structure, O(size) but fast (the default on open)
  kFull,   // PRAGMA integrity_check + foreign_key_check (exotune db check)
};

struct OpenOptions {
  bool read_only = false;  // never write; writes throw kReadOnly
  bool create = true;      // create the file (and its folder) if it does not exist
  IntegrityCheck check = IntegrityCheck::kQuick;
  int busy_timeout_ms = 5000;  // wait this long for another process's write lock
  // Wall clock for created/started stamps [us since the Unix epoch]; default: system.
  std::function<std::int64_t()> clock_us;
};

struct CheckReport {
  bool ok = false;
  std::vector<std::string> problems;  // integrity_check / foreign_key_check lines
  int schema_version = 0;             // the file's user_version
  int supported_version = kSchemaVersion;
  std::string journal_mode;
  std::int64_t page_size = 0;
  std::int64_t page_count = 0;
  std::int64_t freelist_count = 0;
};

// ---- participants -------------------------------------------------------------------

struct NewParticipant {
  std::string code;                // de-identified study code, 1-32 of [A-Za-z0-9_-]; never a name
  double body_mass_kg = 0.0;       // (20, 250), required
  std::optional<double> height_m;  // (0.5, 2.5)
  std::string notes;
};

struct Participant {
  std::int64_t id = 0;
  std::string code;
  double body_mass_kg = 0.0;
  std::optional<double> height_m;
  std::string notes;
  std::int64_t created_us = 0;
  std::optional<int> active_version;
  int version_count = 0;
  int session_count = 0;
};

// ---- profiles -----------------------------------------------------------------------

struct ProfileMeta {
  std::int64_t id = 0;
  std::string participant_code;
  int version = 0;
  std::optional<int> parent_version;
  std::string author;
  std::int64_t created_us = 0;
  std::string feedback_note;
  std::string schema_hash;  // the parameter table's hash when it was saved (hex)
  std::string source;       // provenance: "console", "import:FILE", "design", ...
  bool active = false;
};

// A profile read back and validated against this build's parameter table.
struct Profile {
  ProfileMeta meta;
  controller::ParamSet params = controller::ParamSet::Defaults();
  std::vector<std::string> unknown_names;    // stored, not in the table: ignored
  std::vector<std::string> defaulted_names;  // in the table, not stored: defaults used
  bool schema_matches = true;                // meta.schema_hash == this build's
};

struct SaveProfileRequest {
  std::string participant_code;
  controller::ParamSet params;
  // The version this edit started from: nullopt for the first profile. The save fails
  // with ConflictError unless it is still the latest version.
  std::optional<int> based_on_version;
  std::string author;
  std::string feedback_note;
  std::string source = "console";
  bool make_active = true;  // the new version becomes the participant's active one
};

// One parameter that differs between two versions (values in SI units). A value is
// nullopt when that version did not store the name.
struct ParamChange {
  std::string name;
  const controller::ParamSpec* spec = nullptr;  // nullptr: not in this build's table
  std::optional<double> old_value;
  std::optional<double> new_value;
};

// Validate stored (name, value) pairs against the table: unknown names are listed and
// ignored, missing names take the default and are listed, an out-of-range or
// non-finite value (or an inconsistent set) throws StorageError kInvalid naming the
// parameter, its value and its bounds. `what` prefixes messages ("profile P01 v3").
Profile ValidateStoredValues(std::span<const std::pair<std::string, double>> values,
                             std::string_view what);

// ---- sessions -----------------------------------------------------------------------

enum class SessionKind : std::uint8_t { kAcclimation, kRefinement };
std::string_view ToString(SessionKind k);
std::optional<SessionKind> ParseSessionKind(std::string_view s);

struct NewSession {
  std::string participant_code;
  SessionKind kind = SessionKind::kAcclimation;
  std::string device_id;
  std::string software_version;
  std::optional<int> profile_version;      // the profile in use at the start
  std::optional<std::int64_t> started_us;  // default: now
};

struct Session {
  std::int64_t id = 0;
  std::string participant_code;
  SessionKind kind = SessionKind::kAcclimation;
  std::string device_id;
  std::string software_version;
  std::optional<int> profile_version;
  std::int64_t started_us = 0;
  std::optional<std::int64_t> ended_us;
  int event_count = 0;
};

struct RecordingInfo {
  std::int64_t id = 0;
  std::int64_t session_id = 0;
  double rate_hz = 0.0;
  std::int64_t started_us = 0;
  std::int64_t chunk_count = 0;
  std::int64_t sample_count = 0;
  std::int64_t bytes = 0;  // sum of chunk blob sizes
};

class Store {
 public:
  // Open (and if needed create and migrate) the database at `path`. Throws
  // StorageError; see the guarantees at the top of this file.
  static Store Open(const std::string& path, const OpenOptions& options = {});

  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  ~Store();

  const std::string& path() const;
  bool read_only() const;
  int schema_version() const;
  CheckReport Check(IntegrityCheck level = IntegrityCheck::kFull);

  // Participants.
  Participant AddParticipant(const NewParticipant& p);
  std::optional<Participant> FindParticipant(std::string_view code);
  Participant GetParticipant(std::string_view code);  // throws kNotFound
  std::vector<Participant> ListParticipants();

  // Profiles. SaveProfile refuses an invalid set (kInvalid) and a stale base
  // (ConflictError); it is one synchronous=FULL transaction.
  ProfileMeta SaveProfile(const SaveProfileRequest& r);
  // A version (default: the active one, else the latest). Throws kNotFound, or
  // kInvalid when a stored value is out of range.
  Profile LoadProfile(std::string_view code, std::optional<int> version = std::nullopt);
  std::vector<ProfileMeta> ListProfiles(std::string_view code);
  std::optional<int> LatestVersion(std::string_view code);
  void SetActiveVersion(std::string_view code, int version);
  // Parameters that differ from v1 to v2, in table order (unknown names last).
  std::vector<ParamChange> DiffProfiles(std::string_view code, int v1, int v2);

  // Sessions and events.
  Session StartSession(const NewSession& s);
  void EndSession(std::int64_t session_id, std::optional<std::int64_t> ended_us = {});
  Session GetSession(std::int64_t session_id);
  std::vector<Session> ListSessions(std::optional<std::string_view> code = {});
  std::int64_t AddEvent(std::int64_t session_id, const Event& e);
  // Several events in one transaction (all or none).
  void AddEvents(std::int64_t session_id, std::span<const Event> events);
  std::vector<StoredEvent> ListEvents(std::int64_t session_id);

  // Recordings: one per stream of telemetry; chunks numbered 0, 1, ... in order.
  std::int64_t StartRecording(std::int64_t session_id, double rate_hz,
                              std::optional<std::int64_t> started_us = {});
  // Encode and store one chunk (one transaction). seq must be the next number.
  void AppendChunk(std::int64_t recording_id, std::int64_t seq,
                   std::span<const TelemetrySample> samples);
  std::vector<RecordingInfo> ListRecordings(std::int64_t session_id);
  // Every sample in order; `sink` gets one decoded chunk at a time.
  void ReadRecording(std::int64_t recording_id,
                     const std::function<void(std::span<const TelemetrySample>)>& sink);

  std::int64_t NowUs() const;
  // The raw connection, for tools and tests (e.g. PRAGMA max_page_count).
  sqlite3* handle();

  struct Impl;

 private:
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace exotune::storage
