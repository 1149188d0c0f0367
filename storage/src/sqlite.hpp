// Small RAII layer over the SQLite C API (internal to exotune_storage).
#pragma once

#include <sqlite3.h>

#include <concepts>
#include <cstdint>
#include <exotune/storage/error.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace exotune::storage::sql {

// Map an SQLite result code to our error kinds.
ErrorKind KindOf(int rc);

// Throw a StorageError for rc, with "what" (the action), the file and SQLite's message.
[[noreturn]] void Fail(sqlite3* db, int rc, std::string_view what);

// A prepared statement. Bind indices start at 1, column indices at 0.
class Stmt {
 public:
  Stmt() = default;
  Stmt(sqlite3* db, std::string_view sql, bool persistent = false);
  ~Stmt();
  Stmt(Stmt&& o) noexcept : db_(o.db_), st_(o.st_) { o.st_ = nullptr; }
  Stmt& operator=(Stmt&& o) noexcept;
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& BindInt(int i, std::int64_t v);
  template <std::integral T>
  Stmt& Bind(int i, T v) {
    return BindInt(i, static_cast<std::int64_t>(v));
  }
  Stmt& Bind(int i, double v);
  Stmt& Bind(int i, std::string_view v);
  Stmt& Bind(int i, const char* v) { return Bind(i, std::string_view(v)); }
  Stmt& Bind(int i, const std::string& v) { return Bind(i, std::string_view(v)); }
  Stmt& BindBlob(int i, std::span<const std::uint8_t> v);
  Stmt& BindNull(int i);
  template <class T>
  Stmt& Bind(int i, const std::optional<T>& v) {
    if (v) return Bind(i, *v);
    return BindNull(i);
  }

  // Step: true while a row is available, false when done. Throws on error.
  bool Step();
  // Step a statement that returns no rows (or ignore them), then reset.
  void Run();
  void Reset();

  bool IsNull(int c) const;
  std::int64_t Int(int c) const;
  double Real(int c) const;
  std::string Text(int c) const;
  std::span<const std::uint8_t> Blob(int c) const;
  std::optional<std::int64_t> OptInt(int c) const;
  std::optional<double> OptReal(int c) const;

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* st_ = nullptr;
};

// Execute one or more statements without results; throws with "what" in the message.
void Exec(sqlite3* db, std::string_view sql, std::string_view what);

// A single integer result of a query (e.g. a PRAGMA).
std::int64_t QueryInt(sqlite3* db, std::string_view sql);
// All rows of the first column as text.
std::vector<std::string> QueryTexts(sqlite3* db, std::string_view sql);

}  // namespace exotune::storage::sql
