#include "sqlite.hpp"

#include <climits>

namespace exotune::storage::sql {

ErrorKind KindOf(int rc) {
  switch (rc & 0xff) {
    case SQLITE_FULL:
      return ErrorKind::kDiskFull;
    case SQLITE_READONLY:
      return ErrorKind::kReadOnly;
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return ErrorKind::kBusy;
    case SQLITE_CORRUPT:
      return ErrorKind::kCorrupt;
    case SQLITE_NOTADB:
      return ErrorKind::kNotADatabase;
    case SQLITE_CANTOPEN:
    case SQLITE_IOERR:
    case SQLITE_PERM:
    case SQLITE_AUTH:
      return ErrorKind::kIo;
    case SQLITE_CONSTRAINT:
    case SQLITE_MISMATCH:
    case SQLITE_TOOBIG:
    case SQLITE_RANGE:
      return ErrorKind::kInvalid;
    default:
      return ErrorKind::kInternal;
  }
}

void Fail(sqlite3* db, int rc, std::string_view what) {
  std::string msg(what);
  const char* file = db ? sqlite3_db_filename(db, "main") : nullptr;
  if (file && *file) msg += " in '" + std::string(file) + "'";
  msg += ": ";
  // sqlite3_errmsg describes the most recent failure on this connection; when the
  // code came from elsewhere (e.g. a reset), fall back to the generic text.
  if (db && sqlite3_errcode(db) == rc) {
    msg += sqlite3_errmsg(db);
  } else {
    msg += sqlite3_errstr(rc);
  }
  const ErrorKind kind = KindOf(rc);
  if (kind == ErrorKind::kDiskFull) msg += " (nothing of this change was saved)";
  throw StorageError(kind, msg);
}

Stmt::Stmt(sqlite3* db, std::string_view sql, bool persistent) : db_(db) {
  const int rc = sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()),
                                    persistent ? SQLITE_PREPARE_PERSISTENT : 0, &st_, nullptr);
  if (rc != SQLITE_OK) Fail(db, rc, "preparing '" + std::string(sql.substr(0, 60)) + "'");
}

Stmt::~Stmt() { sqlite3_finalize(st_); }

Stmt& Stmt::operator=(Stmt&& o) noexcept {
  if (this != &o) {
    sqlite3_finalize(st_);
    db_ = o.db_;
    st_ = o.st_;
    o.st_ = nullptr;
  }
  return *this;
}

static void Check(sqlite3* db, int rc) {
  if (rc != SQLITE_OK) Fail(db, rc, "binding a value");
}

Stmt& Stmt::BindInt(int i, std::int64_t v) {
  Check(db_, sqlite3_bind_int64(st_, i, v));
  return *this;
}
Stmt& Stmt::Bind(int i, double v) {
  Check(db_, sqlite3_bind_double(st_, i, v));
  return *this;
}
Stmt& Stmt::Bind(int i, std::string_view v) {
  Check(db_, sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  return *this;
}
Stmt& Stmt::BindBlob(int i, std::span<const std::uint8_t> v) {
  Check(db_, sqlite3_bind_blob(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  return *this;
}
Stmt& Stmt::BindNull(int i) {
  Check(db_, sqlite3_bind_null(st_, i));
  return *this;
}

bool Stmt::Step() {
  const int rc = sqlite3_step(st_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string sql = sqlite3_sql(st_) ? sqlite3_sql(st_) : "";
  sqlite3_reset(st_);
  Fail(db_, rc, "running '" + sql.substr(0, 60) + "'");
}

void Stmt::Run() {
  while (Step()) {
  }
  Reset();
}

void Stmt::Reset() {
  sqlite3_reset(st_);
  sqlite3_clear_bindings(st_);
}

bool Stmt::IsNull(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }
std::int64_t Stmt::Int(int c) const { return sqlite3_column_int64(st_, c); }
double Stmt::Real(int c) const { return sqlite3_column_double(st_, c); }
std::string Stmt::Text(int c) const {
  const auto* p = sqlite3_column_text(st_, c);
  const int n = sqlite3_column_bytes(st_, c);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n))
           : std::string();
}
std::span<const std::uint8_t> Stmt::Blob(int c) const {
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(st_, c));
  const int n = sqlite3_column_bytes(st_, c);
  return {p, static_cast<std::size_t>(n)};
}
std::optional<std::int64_t> Stmt::OptInt(int c) const {
  if (IsNull(c)) return std::nullopt;
  return Int(c);
}
std::optional<double> Stmt::OptReal(int c) const {
  if (IsNull(c)) return std::nullopt;
  return Real(c);
}

void Exec(sqlite3* db, std::string_view sql, std::string_view what) {
  char* err = nullptr;
  const std::string s(sql);
  const int rc = sqlite3_exec(db, s.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    sqlite3_free(err);
    Fail(db, rc, what);
  }
}

std::int64_t QueryInt(sqlite3* db, std::string_view sql) {
  Stmt st(db, sql);
  if (!st.Step()) return 0;
  return st.Int(0);
}

std::vector<std::string> QueryTexts(sqlite3* db, std::string_view sql) {
  Stmt st(db, sql);
  std::vector<std::string> out;
  while (st.Step()) out.push_back(st.Text(0));
  return out;
}

}  // namespace exotune::storage::sql
