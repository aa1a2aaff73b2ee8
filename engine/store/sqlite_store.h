// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The SQLite implementation of Store. Only the opening function is public; the class, its
// statements and sqlite3.h stay in sqlite_store.cc. Schema, layouts and policies: docs/store.md.
//
// Opening: a missing file is created (unless create_if_missing is false), a file whose
// schema is newer than this program's is refused, a damaged file is detected by quick_check
// and reported, never repaired or overwritten. Older schemas are migrated, one numbered
// migration per transaction, recorded in PRAGMA user_version.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "engine/store/store.h"

namespace waymark::store {

// Schema version this program writes (PRAGMA user_version).
inline constexpr int kSchemaVersion = 3;

struct SqliteStoreOptions {
  // Create the database file when it does not exist (its directory must exist).
  bool create_if_missing = true;
  // Open read-only (SQLite URI mode=ro): every write fails with EnvironmentError(kFileSystem).
  bool read_only = false;
  // How long a write waits for another connection's write lock before failing, ms.
  int busy_timeout_ms = 5000;
  // Run PRAGMA quick_check when opening (detects damaged files early).
  bool quick_check_on_open = true;
  // Directory for image files; empty = "<database file name>.images" next to the database.
  std::filesystem::path image_directory;
  // Upper bound on the database size in pages (PRAGMA max_page_count); 0 = SQLite's default.
  // Used by tests and for quotas; exceeding it is reported as a full disk.
  std::int64_t max_page_count = 0;

  // Every problem at once, each naming the field, its value and the rule.
  std::vector<std::string> Validate() const;
};

// Throws std::invalid_argument for invalid options, EnvironmentError for files that cannot be
// opened (see the header comment).
std::unique_ptr<Store> OpenSqliteStore(const std::filesystem::path& database_path,
                                       const SqliteStoreOptions& options = {});

// "<dir>/<name>.images" for "<dir>/<name>".
std::filesystem::path DefaultImageDirectory(const std::filesystem::path& database_path);

}  // namespace waymark::store
