// Errors of the storage layer (STYLE.md R8: setup and storage code may throw; the
// caller's main() or intent executor catches).
//
// Every failure is a StorageError with a kind a caller can act on and a message a
// person can read: it names the file, what was being done and SQLite's own words.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace exotune::storage {

enum class ErrorKind : std::uint8_t {
  kIo,            // the file cannot be opened or read (permissions, missing folder)
  kNotADatabase,  // the file is not an SQLite database at all; it was not touched
  kForeign,       // an SQLite database, but not an exotune one; it was not touched
  kCorrupt,       // an exotune database that fails its integrity check; not touched
  kTooNew,        // made by a newer exotune (schema version above ours); not touched
  kReadOnly,      // opened read-only, or the file or folder cannot be written
  kDiskFull,      // no space left (or the database's page limit was reached)
  kBusy,          // another process held the write lock longer than the timeout
  kConflict,      // optimistic concurrency: the profile changed since it was read
  kNotFound,      // no such participant, version, session or recording
  kInvalid,       // refused input: out-of-range parameter, bad code, bad mass, ...
  kInternal,      // a bug or an unexpected SQLite result
};

constexpr std::string_view ToString(ErrorKind k) {
  switch (k) {
    case ErrorKind::kIo:
      return "i/o error";
    case ErrorKind::kNotADatabase:
      return "not a database";
    case ErrorKind::kForeign:
      return "not an exotune database";
    case ErrorKind::kCorrupt:
      return "corrupt database";
    case ErrorKind::kTooNew:
      return "database from a newer exotune";
    case ErrorKind::kReadOnly:
      return "read-only database";
    case ErrorKind::kDiskFull:
      return "disk full";
    case ErrorKind::kBusy:
      return "database busy";
    case ErrorKind::kConflict:
      return "conflicting save";
    case ErrorKind::kNotFound:
      return "not found";
    case ErrorKind::kInvalid:
      return "invalid input";
    case ErrorKind::kInternal:
      return "internal error";
  }
  return "unknown";
}

class StorageError : public std::runtime_error {
 public:
  StorageError(ErrorKind kind, const std::string& message)
      : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const noexcept { return kind_; }

 private:
  ErrorKind kind_;
};

// A profile save whose base is no longer the latest version (another console saved in
// between). Carries who saved what, so the UI can say "version 7 by alice at 10:42".
class ConflictError : public StorageError {
 public:
  ConflictError(const std::string& message, int latest_version, std::string latest_author)
      : StorageError(ErrorKind::kConflict, message),
        latest_version_(latest_version),
        latest_author_(std::move(latest_author)) {}
  int latest_version() const noexcept { return latest_version_; }
  const std::string& latest_author() const noexcept { return latest_author_; }

 private:
  int latest_version_;
  std::string latest_author_;
};

}  // namespace exotune::storage
