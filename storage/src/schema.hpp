// The database schema as a list of migrations (internal to exotune_storage).
//
// PRAGMA user_version is the number of migrations applied. Migration N takes a
// database at version N-1 to version N inside one transaction; a migration, once
// released, is never edited (a database made by it must still migrate). Changing the
// schema is adding migration N+1 and bumping kSchemaVersion in store.hpp.
#pragma once

#include <span>
#include <string_view>

namespace exotune::storage::schema {

struct Migration {
  int version;            // user_version after this migration
  std::string_view what;  // one line, shown when migrating
  std::string_view sql;
};

std::span<const Migration> Migrations();

}  // namespace exotune::storage::schema
