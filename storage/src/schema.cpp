#include "schema.hpp"

#include <array>

namespace exotune::storage::schema {
namespace {

// Version 1: participants, versioned profiles, sessions and events.
// tests/storage/schema_v1.sql keeps a frozen copy (the migration test builds an old
// database from it); keep the two identical.
constexpr std::string_view kV1 = R"sql(
PRAGMA application_id = 1163416661;  -- 0x45585455, 'EXTU': marks an exotune database

CREATE TABLE participants (
  id             INTEGER PRIMARY KEY,
  code           TEXT NOT NULL UNIQUE
                 CHECK (length(code) BETWEEN 1 AND 32 AND code NOT GLOB '*[^A-Za-z0-9_-]*'),
  body_mass_kg   REAL NOT NULL CHECK (body_mass_kg > 20 AND body_mass_kg < 250),
  height_m       REAL CHECK (height_m IS NULL OR (height_m > 0.5 AND height_m < 2.5)),
  notes          TEXT NOT NULL DEFAULT '',
  created_us     INTEGER NOT NULL,
  active_version INTEGER,
  FOREIGN KEY (id, active_version) REFERENCES profiles (participant_id, version)
);

CREATE TABLE profiles (
  id             INTEGER PRIMARY KEY,
  participant_id INTEGER NOT NULL REFERENCES participants (id),
  version        INTEGER NOT NULL CHECK (version >= 1),
  parent_version INTEGER CHECK (parent_version IS NULL OR parent_version < version),
  author         TEXT NOT NULL,
  created_us     INTEGER NOT NULL,
  feedback_note  TEXT NOT NULL DEFAULT '',
  schema_hash    TEXT NOT NULL,
  source         TEXT NOT NULL DEFAULT '',
  UNIQUE (participant_id, version),
  FOREIGN KEY (participant_id, parent_version) REFERENCES profiles (participant_id, version)
);

CREATE TABLE profile_values (
  profile_id INTEGER NOT NULL REFERENCES profiles (id),
  name       TEXT NOT NULL,
  value      REAL NOT NULL,
  PRIMARY KEY (profile_id, name)
) WITHOUT ROWID;

CREATE TRIGGER profiles_immutable_u BEFORE UPDATE ON profiles
BEGIN SELECT RAISE(ABORT, 'profile versions are immutable'); END;
CREATE TRIGGER profiles_immutable_d BEFORE DELETE ON profiles
BEGIN SELECT RAISE(ABORT, 'profile versions are immutable'); END;
CREATE TRIGGER profile_values_immutable_u BEFORE UPDATE ON profile_values
BEGIN SELECT RAISE(ABORT, 'profile versions are immutable'); END;
CREATE TRIGGER profile_values_immutable_d BEFORE DELETE ON profile_values
BEGIN SELECT RAISE(ABORT, 'profile versions are immutable'); END;

CREATE TABLE sessions (
  id               INTEGER PRIMARY KEY,
  participant_id   INTEGER NOT NULL REFERENCES participants (id),
  kind             TEXT NOT NULL CHECK (kind IN ('acclimation', 'refinement')),
  device_id        TEXT NOT NULL,
  software_version TEXT NOT NULL,
  profile_id       INTEGER REFERENCES profiles (id),
  started_us       INTEGER NOT NULL,
  ended_us         INTEGER CHECK (ended_us IS NULL OR ended_us >= started_us)
);
CREATE INDEX sessions_by_participant ON sessions (participant_id, started_us);

CREATE TABLE events (
  id         INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions (id),
  t_us       INTEGER NOT NULL,
  kind       TEXT NOT NULL,
  data       TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(data))
);
CREATE INDEX events_by_session ON events (session_id, t_us);
)sql";

// Version 2: telemetry recordings in compressed chunks (telemetry.hpp has the codec).
constexpr std::string_view kV2 = R"sql(
CREATE TABLE recordings (
  id         INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions (id),
  rate_hz    REAL NOT NULL CHECK (rate_hz > 0),
  codec      INTEGER NOT NULL,
  started_us INTEGER NOT NULL
);
CREATE INDEX recordings_by_session ON recordings (session_id);

CREATE TABLE recording_chunks (
  id           INTEGER PRIMARY KEY,
  recording_id INTEGER NOT NULL REFERENCES recordings (id),
  seq          INTEGER NOT NULL CHECK (seq >= 0),
  t_first_us   INTEGER NOT NULL,
  t_last_us    INTEGER NOT NULL,
  n_samples    INTEGER NOT NULL CHECK (n_samples > 0),
  data         BLOB NOT NULL,
  UNIQUE (recording_id, seq)
);
)sql";

constexpr std::array kMigrations = {
    Migration{1, "participants, profiles, sessions, events", kV1},
    Migration{2, "telemetry recordings", kV2},
};

}  // namespace

std::span<const Migration> Migrations() { return kMigrations; }

}  // namespace exotune::storage::schema
