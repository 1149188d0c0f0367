// Store internals shared by the store_*.cpp files (internal to exotune_storage).
#pragma once

#include <exotune/storage/store.hpp>
#include <map>
#include <string>

#include "sqlite.hpp"

namespace exotune::storage {

struct Store::Impl {
  sqlite3* db = nullptr;
  std::string path;
  bool read_only = false;
  std::string read_only_reason;
  int schema_version = 0;
  std::function<std::int64_t()> clock_us;
  std::map<std::string, sql::Stmt, std::less<>> cache;

  ~Impl();

  // A prepared statement kept for the life of the connection (reset before use).
  sql::Stmt& Prepare(std::string_view sql);
  // The participant's row id; throws kNotFound naming the code.
  std::int64_t ParticipantId(std::string_view code);
  // Throws kReadOnly when this connection may not write.
  void RequireWritable(std::string_view what) const;
};

enum class Durability : std::uint8_t {
  kFull,    // synchronous=FULL: the commit is on disk when it returns
  kNormal,  // synchronous=NORMAL: consistent; the newest commits may be lost on power loss
};

// BEGIN IMMEDIATE ... COMMIT, rolled back on destruction unless committed. Taking the
// write lock at BEGIN (not at the first write) means a busy database is reported at
// once instead of as a failed upgrade halfway through.
class WriteTxn {
 public:
  WriteTxn(Store::Impl& s, Durability d, std::string_view what);
  ~WriteTxn();
  WriteTxn(const WriteTxn&) = delete;
  WriteTxn& operator=(const WriteTxn&) = delete;
  void Commit();

 private:
  Store::Impl& s_;
  bool open_ = false;
};

// Re-throw a StorageError with what was being done in front of its message (the kind,
// and the ConflictError details, are kept).
[[noreturn]] void Rethrow(const StorageError& e, std::string_view context);

// Run fn; storage errors come out prefixed with `context`.
template <class F>
auto WithContext(std::string_view context, F&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const ConflictError&) {
    throw;
  } catch (const StorageError& e) {
    Rethrow(e, context);
  }
}

std::string FormatTimeUs(std::int64_t t_us);  // "2025-01-31 14:02:07 UTC"

}  // namespace exotune::storage
