// Opening, checking and migrating the database; participants, sessions, events and
// recordings. Profiles are in profiles.cpp.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <exotune/storage/store.hpp>
#include <filesystem>

#include "schema.hpp"
#include "store_impl.hpp"

namespace exotune::storage {
namespace {

constexpr char kSqliteMagic[] = "SQLite format 3";  // 16 bytes with the NUL

std::int64_t SystemNowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Printable start of a file, for "it begins with ..." messages.
std::string Printable(const char* p, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n && s.size() < 24; ++i) {
    const char c = p[i];
    s += (c >= 32 && c < 127) ? c : '.';
  }
  return s;
}

// Refuse anything that is not an SQLite file before SQLite ever opens it.
void CheckFileHeader(const std::string& path, off_t size) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw StorageError(ErrorKind::kIo,
                       "cannot read database '" + path + "': " + std::strerror(errno));
  }
  char hdr[100] = {};
  const ssize_t n = ::read(fd, hdr, sizeof hdr);
  ::close(fd);
  if (n < 0) {
    throw StorageError(ErrorKind::kIo,
                       "cannot read database '" + path + "': " + std::strerror(errno));
  }
  if (n < 100 || std::memcmp(hdr, kSqliteMagic, 16) != 0) {
    throw StorageError(ErrorKind::kNotADatabase,
                       "'" + path + "' is not an SQLite database (" + std::to_string(size) +
                           " bytes beginning with \"" +
                           Printable(hdr, static_cast<std::size_t>(n)) +
                           "\"); it was left untouched. Use --db to name another file.");
  }
}

[[noreturn]] void Refuse(ErrorKind kind, const std::string& path, const std::string& why) {
  throw StorageError(kind, "'" + path + "' " + why + "; it was left untouched.");
}

std::string Hex32(std::int64_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", static_cast<unsigned>(v & 0xffffffff));
  return buf;
}

}  // namespace

// ---- Impl, transactions ---------------------------------------------------------------

Store::Impl::~Impl() {
  cache.clear();  // finalize statements before closing
  if (db) sqlite3_close_v2(db);
}

sql::Stmt& Store::Impl::Prepare(std::string_view text) {
  auto it = cache.find(text);
  if (it == cache.end()) {
    it = cache.emplace(std::string(text), sql::Stmt(db, text, true)).first;
  } else {
    it->second.Reset();
  }
  return it->second;
}

std::int64_t Store::Impl::ParticipantId(std::string_view code) {
  auto& st = Prepare("SELECT id FROM participants WHERE code = ?");
  st.Bind(1, code);
  if (!st.Step()) {
    st.Reset();
    throw StorageError(ErrorKind::kNotFound,
                       "no participant with code '" + std::string(code) + "' in '" + path + "'");
  }
  const auto id = st.Int(0);
  st.Reset();
  return id;
}

void Store::Impl::RequireWritable(std::string_view what) const {
  if (read_only) {
    throw StorageError(ErrorKind::kReadOnly, "cannot " + std::string(what) + ": '" + path +
                                                 "' is open read-only (" + read_only_reason +
                                                 "); nothing was changed");
  }
}

WriteTxn::WriteTxn(Store::Impl& s, Durability d, std::string_view what) : s_(s) {
  s.RequireWritable(what);
  sql::Exec(s.db, d == Durability::kFull ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL",
            "setting durability");
  sql::Exec(s.db, "BEGIN IMMEDIATE", "starting a write transaction");
  open_ = true;
}

WriteTxn::~WriteTxn() {
  // After some errors (SQLITE_FULL during COMMIT) SQLite has already rolled back.
  if (open_ && !sqlite3_get_autocommit(s_.db)) {
    sqlite3_exec(s_.db, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void WriteTxn::Commit() {
  const int rc = sqlite3_exec(s_.db, "COMMIT", nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) sql::Fail(s_.db, rc, "committing");
  open_ = false;
}

void Rethrow(const StorageError& e, std::string_view context) {
  throw StorageError(e.kind(), std::string(context) + ": " + e.what());
}

std::string FormatTimeUs(std::int64_t t_us) {
  const std::time_t t = static_cast<std::time_t>(t_us / 1000000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

// ---- open ----------------------------------------------------------------------------

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;
Store::~Store() = default;

Store Store::Open(const std::string& path, const OpenOptions& o) {
  if (path.empty()) throw StorageError(ErrorKind::kInvalid, "no database path given");
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode)) Refuse(ErrorKind::kIo, path, "is not a regular file");
  if (exists && st.st_size > 0) CheckFileHeader(path, st.st_size);
  if (!exists) {
    if (o.read_only || !o.create) {
      throw StorageError(ErrorKind::kNotFound, "database '" + path + "' does not exist");
    }
    std::error_code ec;
    const auto parent = std::filesystem::path(path).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    if (ec) {
      throw StorageError(ErrorKind::kIo,
                         "cannot create the folder for database '" + path + "': " + ec.message());
    }
  }

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->clock_us = o.clock_us ? o.clock_us : SystemNowUs;
  const int flags =
      (o.read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)) |
      SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_EXRESCODE;
  int rc = sqlite3_open_v2(path.c_str(), &impl->db, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string why = impl->db ? sqlite3_errmsg(impl->db) : sqlite3_errstr(rc);
    throw StorageError(sql::KindOf(rc) == ErrorKind::kInternal ? ErrorKind::kIo : sql::KindOf(rc),
                       "cannot open database '" + path + "': " + why);
  }
  sqlite3* db = impl->db;
  // Until the checks pass, closing must not write anything (no WAL checkpoint).
  sqlite3_db_config(db, SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, nullptr);
  sqlite3_busy_timeout(db, o.busy_timeout_ms);
  impl->read_only = o.read_only;
  if (o.read_only) {
    impl->read_only_reason = "opened read-only";
  } else if (sqlite3_db_readonly(db, "main") == 1) {
    // SQLite falls back to read-only when the file is write-protected.
    impl->read_only = true;
    impl->read_only_reason = "the file is not writable";
  }

  // Classify the file with reads only, in one read transaction: another process may be
  // creating the schema at this instant, and the three reads must see one snapshot
  // (else a half-seen new file, tables but no application id yet, looks foreign).
  std::int64_t app_id = 0, user_version = 0, objects = 0;
  try {
    sql::Exec(db, "BEGIN", "starting a read transaction");
    try {
      app_id = sql::QueryInt(db, "PRAGMA application_id");
      user_version = sql::QueryInt(db, "PRAGMA user_version");
      objects = sql::QueryInt(db, "SELECT count(*) FROM sqlite_schema");
    } catch (...) {
      sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
    sql::Exec(db, "COMMIT", "ending a read transaction");
  } catch (const StorageError& e) {
    if (e.kind() == ErrorKind::kCorrupt || e.kind() == ErrorKind::kNotADatabase) {
      Refuse(ErrorKind::kCorrupt, path, std::string("is damaged (") + e.what() + ")");
    }
    throw;
  }
  const bool empty = app_id == 0 && user_version == 0 && objects == 0;
  if (!empty && app_id != kApplicationId) {
    std::string tables;
    for (const auto& t : sql::QueryTexts(
             db, "SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name LIMIT 6")) {
      tables += (tables.empty() ? "" : ", ") + t;
    }
    Refuse(ErrorKind::kForeign, path,
           "is an SQLite database of another application (application_id " + Hex32(app_id) +
               ", tables: " + (tables.empty() ? "none" : tables) + "), not an exotune database");
  }
  if (user_version > kSchemaVersion) {
    Refuse(ErrorKind::kTooNew, path,
           "was made by a newer exotune (schema version " + std::to_string(user_version) +
               "; this build knows up to " + std::to_string(kSchemaVersion) +
               "). Use a newer exotune");
  }
  if (!empty && o.check != IntegrityCheck::kNone) {
    std::vector<std::string> lines;
    try {
      lines = sql::QueryTexts(db, o.check == IntegrityCheck::kFull ? "PRAGMA integrity_check(5)"
                                                                   : "PRAGMA quick_check(5)");
    } catch (const StorageError& e) {
      Refuse(ErrorKind::kCorrupt, path, std::string("is damaged (") + e.what() + ")");
    }
    if (lines.size() != 1 || lines[0] != "ok") {
      std::string what;
      for (const auto& l : lines) what += (what.empty() ? "" : "; ") + l;
      Refuse(ErrorKind::kCorrupt, path,
             "is damaged: it fails its integrity check (" + what +
                 "). Restore it from a backup, or recover what is readable with "
                 "'sqlite3 FILE .recover'");
    }
  }

  if (!impl->read_only) {
    // Changing the journal mode needs a moment of exclusive access and does not wait
    // through the busy handler; another process opening the same new file at the same
    // instant makes it fail with SQLITE_BUSY, so retry within the busy timeout.
    std::vector<std::string> mode;
    for (int waited_ms = 0;; waited_ms += 5) {
      try {
        mode = sql::QueryTexts(db, "PRAGMA journal_mode=WAL");
        break;
      } catch (const StorageError& e) {
        if (e.kind() != ErrorKind::kBusy || waited_ms >= o.busy_timeout_ms) throw;
        ::usleep(5000);
      }
    }
    if (mode.empty() || mode[0] != "wal") {
      throw StorageError(ErrorKind::kIo, "cannot switch '" + path + "' to WAL journal mode (got " +
                                             (mode.empty() ? "nothing" : mode[0]) + ")");
    }
  }
  sql::Exec(db, "PRAGMA foreign_keys=ON", "enabling foreign keys");
  sql::Exec(db, "PRAGMA synchronous=FULL", "setting durability");

  // Migrate forward, one transaction per step. Another process may migrate at the same
  // time: the version is read again under the write lock.
  if (user_version < kSchemaVersion) {
    if (impl->read_only) {
      Refuse(ErrorKind::kReadOnly, path,
             "needs its schema migrated from version " + std::to_string(user_version) + " to " +
                 std::to_string(kSchemaVersion) + " but is " + impl->read_only_reason);
    }
    for (const auto& m : schema::Migrations()) {
      if (m.version <= user_version) continue;
      WithContext("migrating '" + path + "' to schema version " + std::to_string(m.version), [&] {
        WriteTxn txn(*impl, Durability::kFull, "migrate");
        const auto now = sql::QueryInt(db, "PRAGMA user_version");
        if (now >= m.version) return;
        sql::Exec(db, m.sql, m.what);
        sql::Exec(db, "PRAGMA user_version = " + std::to_string(m.version), "setting user_version");
        const auto fk = sql::QueryTexts(db, "PRAGMA foreign_key_check");
        if (!fk.empty()) {
          throw StorageError(ErrorKind::kCorrupt,
                             "foreign key violations after the migration in table " + fk[0]);
        }
        txn.Commit();
      });
    }
  }
  impl->schema_version = static_cast<int>(sql::QueryInt(db, "PRAGMA user_version"));
  sqlite3_db_config(db, SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 0, nullptr);
  return Store(std::move(impl));
}

const std::string& Store::path() const { return impl_->path; }
bool Store::read_only() const { return impl_->read_only; }
int Store::schema_version() const { return impl_->schema_version; }
std::int64_t Store::NowUs() const { return impl_->clock_us(); }
sqlite3* Store::handle() { return impl_->db; }

CheckReport Store::Check(IntegrityCheck level) {
  CheckReport r;
  sqlite3* db = impl_->db;
  r.schema_version = static_cast<int>(sql::QueryInt(db, "PRAGMA user_version"));
  const auto mode = sql::QueryTexts(db, "PRAGMA journal_mode");
  r.journal_mode = mode.empty() ? "" : mode[0];
  r.page_size = sql::QueryInt(db, "PRAGMA page_size");
  r.page_count = sql::QueryInt(db, "PRAGMA page_count");
  r.freelist_count = sql::QueryInt(db, "PRAGMA freelist_count");
  if (sql::QueryInt(db, "PRAGMA application_id") != kApplicationId) {
    r.problems.push_back("application_id is not exotune's");
  }
  if (r.schema_version != kSchemaVersion) {
    r.problems.push_back("schema version " + std::to_string(r.schema_version) + ", expected " +
                         std::to_string(kSchemaVersion));
  }
  if (level != IntegrityCheck::kNone) {
    const auto lines = sql::QueryTexts(
        db, level == IntegrityCheck::kFull ? "PRAGMA integrity_check" : "PRAGMA quick_check");
    if (!(lines.size() == 1 && lines[0] == "ok")) {
      for (const auto& l : lines) r.problems.push_back(l);
    }
  }
  if (level == IntegrityCheck::kFull) {
    sql::Stmt fk(db, "PRAGMA foreign_key_check");
    while (fk.Step()) {
      r.problems.push_back("foreign key: " + fk.Text(0) + " row " + std::to_string(fk.Int(1)) +
                           " refers to a missing row of " + fk.Text(2));
    }
  }
  r.ok = r.problems.empty();
  return r;
}

// ---- participants ---------------------------------------------------------------------

namespace {

bool ValidCode(std::string_view c) {
  if (c.empty() || c.size() > 32) return false;
  for (char ch : c) {
    const bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
    if (!ok) return false;
  }
  return true;
}

constexpr std::string_view kParticipantSelect =
    "SELECT p.id, p.code, p.body_mass_kg, p.height_m, p.notes, p.created_us, p.active_version, "
    "(SELECT count(*) FROM profiles WHERE participant_id = p.id), "
    "(SELECT count(*) FROM sessions WHERE participant_id = p.id) FROM participants p ";

Participant ReadParticipant(const sql::Stmt& st) {
  Participant p;
  p.id = st.Int(0);
  p.code = st.Text(1);
  p.body_mass_kg = st.Real(2);
  p.height_m = st.OptReal(3);
  p.notes = st.Text(4);
  p.created_us = st.Int(5);
  if (auto v = st.OptInt(6)) p.active_version = static_cast<int>(*v);
  p.version_count = static_cast<int>(st.Int(7));
  p.session_count = static_cast<int>(st.Int(8));
  return p;
}

}  // namespace

Participant Store::AddParticipant(const NewParticipant& p) {
  const std::string ctx = "cannot add participant '" + p.code + "'";
  if (!ValidCode(p.code)) {
    throw StorageError(ErrorKind::kInvalid,
                       ctx +
                           ": a participant code is 1-32 letters, digits, '_' or '-' "
                           "(a de-identified study code such as P007, never a name)");
  }
  if (!(p.body_mass_kg > 20.0 && p.body_mass_kg < 250.0)) {
    throw StorageError(ErrorKind::kInvalid, ctx + ": body mass " + std::to_string(p.body_mass_kg) +
                                                " kg is outside (20, 250) kg");
  }
  if (p.height_m && !(*p.height_m > 0.5 && *p.height_m < 2.5)) {
    throw StorageError(ErrorKind::kInvalid, ctx + ": height " + std::to_string(*p.height_m) +
                                                " m is outside (0.5, 2.5) m");
  }
  WithContext(ctx, [&] {
    WriteTxn txn(*impl_, Durability::kFull, "add a participant");
    auto& exists = impl_->Prepare("SELECT 1 FROM participants WHERE code = ?");
    exists.Bind(1, p.code);
    const bool dup = exists.Step();
    exists.Reset();
    if (dup) throw StorageError(ErrorKind::kInvalid, "the code is already in use");
    auto& st = impl_->Prepare(
        "INSERT INTO participants (code, body_mass_kg, height_m, notes, created_us) "
        "VALUES (?, ?, ?, ?, ?)");
    st.Bind(1, p.code).Bind(2, p.body_mass_kg).Bind(3, p.height_m).Bind(4, p.notes);
    st.Bind(5, impl_->clock_us());
    st.Run();
    txn.Commit();
  });
  return GetParticipant(p.code);
}

std::optional<Participant> Store::FindParticipant(std::string_view code) {
  sql::Stmt st(impl_->db, std::string(kParticipantSelect) + "WHERE p.code = ?");
  st.Bind(1, code);
  if (!st.Step()) return std::nullopt;
  return ReadParticipant(st);
}

Participant Store::GetParticipant(std::string_view code) {
  auto p = FindParticipant(code);
  if (!p) {
    throw StorageError(ErrorKind::kNotFound, "no participant with code '" + std::string(code) +
                                                 "' in '" + impl_->path + "'");
  }
  return *p;
}

std::vector<Participant> Store::ListParticipants() {
  sql::Stmt st(impl_->db, std::string(kParticipantSelect) + "ORDER BY p.code");
  std::vector<Participant> out;
  while (st.Step()) out.push_back(ReadParticipant(st));
  return out;
}

// ---- sessions and events ------------------------------------------------------------

std::string_view ToString(SessionKind k) {
  return k == SessionKind::kAcclimation ? "acclimation" : "refinement";
}

std::optional<SessionKind> ParseSessionKind(std::string_view s) {
  if (s == "acclimation") return SessionKind::kAcclimation;
  if (s == "refinement") return SessionKind::kRefinement;
  return std::nullopt;
}

Session Store::StartSession(const NewSession& s) {
  const auto id = WithContext("cannot start a session for '" + s.participant_code + "'", [&] {
    WriteTxn txn(*impl_, Durability::kFull, "start a session");
    const auto pid = impl_->ParticipantId(s.participant_code);
    std::optional<std::int64_t> profile_id;
    if (s.profile_version) {
      auto& q = impl_->Prepare("SELECT id FROM profiles WHERE participant_id = ? AND version = ?");
      q.Bind(1, pid).Bind(2, *s.profile_version);
      if (!q.Step()) {
        q.Reset();
        throw StorageError(ErrorKind::kNotFound,
                           "no profile version " + std::to_string(*s.profile_version));
      }
      profile_id = q.Int(0);
      q.Reset();
    }
    auto& st = impl_->Prepare(
        "INSERT INTO sessions (participant_id, kind, device_id, software_version, profile_id, "
        "started_us) VALUES (?, ?, ?, ?, ?, ?)");
    st.Bind(1, pid).Bind(2, ToString(s.kind)).Bind(3, s.device_id).Bind(4, s.software_version);
    st.Bind(5, profile_id).Bind(6, s.started_us.value_or(impl_->clock_us()));
    st.Run();
    const auto rowid = sqlite3_last_insert_rowid(impl_->db);
    txn.Commit();
    return rowid;
  });
  return GetSession(id);
}

void Store::EndSession(std::int64_t session_id, std::optional<std::int64_t> ended_us) {
  WithContext("cannot end session " + std::to_string(session_id), [&] {
    WriteTxn txn(*impl_, Durability::kFull, "end a session");
    auto& st = impl_->Prepare(
        "UPDATE sessions SET ended_us = max(?, started_us) WHERE id = ? AND ended_us IS NULL");
    st.Bind(1, ended_us.value_or(impl_->clock_us())).Bind(2, session_id);
    st.Run();
    if (sqlite3_changes(impl_->db) == 0) {
      (void)GetSession(session_id);  // throws kNotFound
      throw StorageError(ErrorKind::kInvalid, "the session has already ended");
    }
    txn.Commit();
  });
}

namespace {
constexpr std::string_view kSessionSelect =
    "SELECT s.id, p.code, s.kind, s.device_id, s.software_version, pr.version, s.started_us, "
    "s.ended_us, (SELECT count(*) FROM events WHERE session_id = s.id) FROM sessions s "
    "JOIN participants p ON p.id = s.participant_id LEFT JOIN profiles pr ON pr.id = s.profile_id ";

Session ReadSession(const sql::Stmt& st) {
  Session s;
  s.id = st.Int(0);
  s.participant_code = st.Text(1);
  s.kind = ParseSessionKind(st.Text(2)).value_or(SessionKind::kAcclimation);
  s.device_id = st.Text(3);
  s.software_version = st.Text(4);
  if (auto v = st.OptInt(5)) s.profile_version = static_cast<int>(*v);
  s.started_us = st.Int(6);
  s.ended_us = st.OptInt(7);
  s.event_count = static_cast<int>(st.Int(8));
  return s;
}
}  // namespace

Session Store::GetSession(std::int64_t session_id) {
  sql::Stmt st(impl_->db, std::string(kSessionSelect) + "WHERE s.id = ?");
  st.Bind(1, session_id);
  if (!st.Step()) {
    throw StorageError(ErrorKind::kNotFound,
                       "no session " + std::to_string(session_id) + " in '" + impl_->path + "'");
  }
  return ReadSession(st);
}

std::vector<Session> Store::ListSessions(std::optional<std::string_view> code) {
  std::vector<Session> out;
  if (code) {
    (void)impl_->ParticipantId(*code);
    sql::Stmt st(impl_->db, std::string(kSessionSelect) + "WHERE p.code = ? ORDER BY s.id");
    st.Bind(1, *code);
    while (st.Step()) out.push_back(ReadSession(st));
  } else {
    sql::Stmt st(impl_->db, std::string(kSessionSelect) + "ORDER BY s.id");
    while (st.Step()) out.push_back(ReadSession(st));
  }
  return out;
}

namespace {
void RequireSession(Store::Impl& s, std::int64_t session_id) {
  auto& q = s.Prepare("SELECT 1 FROM sessions WHERE id = ?");
  q.Bind(1, session_id);
  const bool ok = q.Step();
  q.Reset();
  if (!ok) throw StorageError(ErrorKind::kNotFound, "no session " + std::to_string(session_id));
}

void InsertEvent(Store::Impl& s, std::int64_t session_id, const Event& e) {
  auto& st = s.Prepare("INSERT INTO events (session_id, t_us, kind, data) VALUES (?, ?, ?, ?)");
  st.Bind(1, session_id).Bind(2, e.t_us).Bind(3, KindName(e.data));
  st.Bind(4, EventDataToJson(e.data));
  st.Run();
}
}  // namespace

std::int64_t Store::AddEvent(std::int64_t session_id, const Event& e) {
  return WithContext("cannot log a " + std::string(KindName(e.data)) + " event", [&] {
    WriteTxn txn(*impl_, Durability::kFull, "log an event");
    RequireSession(*impl_, session_id);
    InsertEvent(*impl_, session_id, e);
    const auto id = sqlite3_last_insert_rowid(impl_->db);
    txn.Commit();
    return id;
  });
}

void Store::AddEvents(std::int64_t session_id, std::span<const Event> events) {
  if (events.empty()) return;
  WithContext("cannot log " + std::to_string(events.size()) + " events", [&] {
    WriteTxn txn(*impl_, Durability::kFull, "log events");
    RequireSession(*impl_, session_id);
    for (const auto& e : events) InsertEvent(*impl_, session_id, e);
    txn.Commit();
  });
}

std::vector<StoredEvent> Store::ListEvents(std::int64_t session_id) {
  (void)GetSession(session_id);
  sql::Stmt st(impl_->db,
               "SELECT id, t_us, kind, data FROM events WHERE session_id = ? ORDER BY t_us, id");
  st.Bind(1, session_id);
  std::vector<StoredEvent> out;
  while (st.Step()) {
    StoredEvent e;
    e.id = st.Int(0);
    e.session_id = session_id;
    e.event.t_us = st.Int(1);
    e.event.data = EventDataFromJson(st.Text(2), st.Text(3));
    out.push_back(std::move(e));
  }
  return out;
}

// ---- recordings -----------------------------------------------------------------------

std::int64_t Store::StartRecording(std::int64_t session_id, double rate_hz,
                                   std::optional<std::int64_t> started_us) {
  if (!(rate_hz > 0.0)) throw StorageError(ErrorKind::kInvalid, "recording rate must be > 0");
  return WithContext("cannot start a recording for session " + std::to_string(session_id), [&] {
    WriteTxn txn(*impl_, Durability::kFull, "start a recording");
    RequireSession(*impl_, session_id);
    auto& st = impl_->Prepare(
        "INSERT INTO recordings (session_id, rate_hz, codec, started_us) VALUES (?, ?, ?, ?)");
    st.Bind(1, session_id).Bind(2, rate_hz).Bind(3, static_cast<int>(kChunkCodecVersion));
    st.Bind(4, started_us.value_or(impl_->clock_us()));
    st.Run();
    const auto id = sqlite3_last_insert_rowid(impl_->db);
    txn.Commit();
    return id;
  });
}

void Store::AppendChunk(std::int64_t recording_id, std::int64_t seq,
                        std::span<const TelemetrySample> samples) {
  if (samples.empty()) return;
  const auto blob = EncodeChunk(samples);  // outside the lock
  WithContext("cannot store telemetry chunk " + std::to_string(seq), [&] {
    WriteTxn txn(*impl_, Durability::kNormal, "store telemetry");
    auto& next = impl_->Prepare(
        "SELECT (SELECT coalesce(max(seq) + 1, 0) FROM recording_chunks WHERE recording_id = ?1), "
        "EXISTS (SELECT 1 FROM recordings WHERE id = ?1)");
    next.Bind(1, recording_id);
    next.Step();
    const auto expected = next.Int(0);
    const bool exists = next.Int(1) != 0;
    next.Reset();
    if (!exists) {
      throw StorageError(ErrorKind::kNotFound, "no recording " + std::to_string(recording_id));
    }
    if (seq != expected) {
      throw StorageError(ErrorKind::kInvalid, "chunks must be appended in order (expected " +
                                                  std::to_string(expected) + ")");
    }
    auto& st = impl_->Prepare(
        "INSERT INTO recording_chunks (recording_id, seq, t_first_us, t_last_us, n_samples, data) "
        "VALUES (?, ?, ?, ?, ?, ?)");
    st.Bind(1, recording_id).Bind(2, seq).Bind(3, samples.front().t_us);
    st.Bind(4, samples.back().t_us).Bind(5, static_cast<std::int64_t>(samples.size()));
    st.BindBlob(6, blob);
    st.Run();
    txn.Commit();
  });
}

std::vector<RecordingInfo> Store::ListRecordings(std::int64_t session_id) {
  sql::Stmt st(impl_->db,
               "SELECT r.id, r.rate_hz, r.started_us, count(c.id), coalesce(sum(c.n_samples), 0), "
               "coalesce(sum(length(c.data)), 0) FROM recordings r "
               "LEFT JOIN recording_chunks c ON c.recording_id = r.id "
               "WHERE r.session_id = ? GROUP BY r.id ORDER BY r.id");
  st.Bind(1, session_id);
  std::vector<RecordingInfo> out;
  while (st.Step()) {
    RecordingInfo r;
    r.id = st.Int(0);
    r.session_id = session_id;
    r.rate_hz = st.Real(1);
    r.started_us = st.Int(2);
    r.chunk_count = st.Int(3);
    r.sample_count = st.Int(4);
    r.bytes = st.Int(5);
    out.push_back(r);
  }
  return out;
}

void Store::ReadRecording(std::int64_t recording_id,
                          const std::function<void(std::span<const TelemetrySample>)>& sink) {
  {
    sql::Stmt q(impl_->db, "SELECT codec FROM recordings WHERE id = ?");
    q.Bind(1, recording_id);
    if (!q.Step()) {
      throw StorageError(ErrorKind::kNotFound, "no recording " + std::to_string(recording_id));
    }
    if (q.Int(0) != kChunkCodecVersion) {
      throw StorageError(ErrorKind::kInvalid, "recording " + std::to_string(recording_id) +
                                                  " uses chunk codec " + std::to_string(q.Int(0)) +
                                                  "; this build reads codec " +
                                                  std::to_string(kChunkCodecVersion));
    }
  }
  // One read transaction, so a concurrent writer's new chunks do not interleave.
  sql::Exec(impl_->db, "BEGIN", "reading a recording");
  try {
    sql::Stmt st(impl_->db,
                 "SELECT seq, n_samples, data FROM recording_chunks WHERE recording_id = ? "
                 "ORDER BY seq");
    st.Bind(1, recording_id);
    std::vector<TelemetrySample> buf;
    while (st.Step()) {
      buf.clear();
      DecodeChunk(st.Blob(2), &buf);
      if (static_cast<std::int64_t>(buf.size()) != st.Int(1)) {
        throw StorageError(ErrorKind::kCorrupt, "recording " + std::to_string(recording_id) +
                                                    " chunk " + std::to_string(st.Int(0)) +
                                                    " holds a different number of samples");
      }
      sink(buf);
    }
  } catch (...) {
    sqlite3_exec(impl_->db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  sql::Exec(impl_->db, "COMMIT", "reading a recording");
}

}  // namespace exotune::storage
