// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Implementation detail of the SQLite store: the numbered schema migrations and the runner that
// applies them. Migration N takes a database from user_version N-1 to N, in one transaction
// that also sets PRAGMA user_version = N, so a crash leaves the database at N-1 or N.

#include <span>
#include <string_view>

struct sqlite3;

namespace waymark::store::sqlite {

struct Migration {
  int version;             // user_version after this migration
  std::string_view title;  // one line for logs and docs/store.md
  std::string_view sql;    // statements, run with sqlite3_exec
};

// The migrations of this program, versions 1..kSchemaVersion in order.
std::span<const Migration> SchemaMigrations();

// Applies the migrations whose version is above the database's user_version, each in its own
// transaction. Throws EnvironmentError(kDatabase) when the database is newer than the last
// migration; on a failing migration that migration is rolled back and its error propagates.
// Returns the number of migrations applied.
int RunMigrations(sqlite3* db, std::span<const Migration> migrations,
                  std::string_view display_path);

}  // namespace waymark::store::sqlite
