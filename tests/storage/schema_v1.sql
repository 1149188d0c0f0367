-- exotune database schema version 1, frozen (as released).
-- The migration test (test_open.cpp) builds a database from this file with
-- PRAGMA user_version = 1 and checks that the current build migrates it. Never edit:
-- it stands for databases that exist in the field.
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
