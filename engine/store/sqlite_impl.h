// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Implementation detail of the SQLite store (only engine/store's .cc files and its tests include
// this): RAII wrappers for the connection, prepared statements and transactions, and the
// mapping of SQLite result codes to the engine's error types.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "engine/core/id.h"

// sqlite3.h itself is included only by the .cc files.
struct sqlite3;
struct sqlite3_stmt;

namespace waymark::store::sqlite {

// Throws the engine error that matches `result_code`: EnvironmentError(kDatabase) for busy,
// locked, damaged or "not a database"; EnvironmentError(kFileSystem) for full, read-only,
// cannot-open and I/O errors; std::invalid_argument for constraint violations. `context` says
// what was being done ("saving map 'x'").
[[noreturn]] void ThrowError(sqlite3* db, int result_code, std::string_view context);

// Runs SQL without results (several statements allowed); throws through ThrowError.
void Execute(sqlite3* db, const char* sql, std::string_view context);
// First column of the first row as integer / text (for PRAGMAs).
std::int64_t QueryInteger(sqlite3* db, const char* sql, std::string_view context);
std::vector<std::string> QueryTextColumn(sqlite3* db, const char* sql, std::string_view context);

// Owns a sqlite3 connection.
class Connection {
 public:
  Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection();
  // Opens by URI filename; throws through ThrowError (or with the path on failure).
  void Open(const std::string& uri, int flags, std::string_view display_path);
  sqlite3* get() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
};

// A prepared statement, finalized on destruction.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql,
            std::string_view context = "preparing a database statement");
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();
  sqlite3_stmt* get() const { return statement_; }
  sqlite3* db() const { return db_; }

 private:
  sqlite3* db_;
  sqlite3_stmt* statement_ = nullptr;
};

// Statements prepared once per connection, keyed by their SQL text.
class StatementCache {
 public:
  explicit StatementCache(sqlite3* db) : db_(db) {}
  Statement& Get(std::string_view sql);

 private:
  sqlite3* db_;
  std::unordered_map<std::string, std::unique_ptr<Statement>> statements_;
};

struct Blob {
  std::span<const std::uint8_t> bytes;
};

// One use of a cached statement: binds parameters (1-based, in order), steps, reads columns;
// resets the statement and clears its bindings on destruction.
class Query {
 public:
  template <typename... Args>
  explicit Query(Statement& statement, std::string_view context, const Args&... args)
      : statement_(statement), context_(context) {
    (BindNext(args), ...);
  }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  ~Query();

  // True while a row is available.
  bool Step();
  // Steps to completion, expecting no rows.
  void Run();

  bool IsNull(int column) const;
  std::int64_t Integer(int column) const;
  double Real(int column) const;
  std::string Text(int column) const;
  std::vector<std::uint8_t> BlobColumn(int column) const;
  std::span<const std::uint8_t> BlobView(int column) const;
  template <typename Tag>
  Id<Tag> IdColumn(int column) const {
    return IsNull(column) ? Id<Tag>() : Id<Tag>(Integer(column));
  }

 private:
  void BindNext(std::int64_t value);
  void BindNext(int value) { BindNext(static_cast<std::int64_t>(value)); }
  void BindNext(bool value) { BindNext(static_cast<std::int64_t>(value ? 1 : 0)); }
  void BindNext(double value);
  void BindNext(std::string_view value);
  void BindNext(const std::string& value) { BindNext(std::string_view(value)); }
  void BindNext(const char* value) { BindNext(std::string_view(value)); }
  void BindNext(std::nullptr_t);
  void BindNext(const Blob& value);
  template <typename T>
  void BindNext(const std::optional<T>& value) {
    if (value) {
      BindNext(*value);
    } else {
      BindNext(nullptr);
    }
  }
  template <typename Tag>
  void BindNext(Id<Tag> id) {
    if (id.IsValid()) {
      BindNext(id.value());
    } else {
      BindNext(nullptr);
    }
  }
  void CheckBind(int result_code);

  Statement& statement_;
  std::string_view context_;
  int next_index_ = 1;
};

// BEGIN IMMEDIATE ... COMMIT, or a SAVEPOINT when a transaction is already open on the
// connection (depth > 0). Rolls back on destruction unless Commit() was called.
class Transaction {
 public:
  Transaction(sqlite3* db, int& depth, std::string_view context);
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();
  void Commit();

 private:
  sqlite3* db_;
  int& depth_;
  int level_;
  std::string context_;
  bool done_ = false;
};

// A consistent read snapshot (BEGIN DEFERRED ... COMMIT) unless a transaction is already open.
class ReadTransaction {
 public:
  ReadTransaction(sqlite3* db, int& depth, std::string_view context);
  ReadTransaction(const ReadTransaction&) = delete;
  ReadTransaction& operator=(const ReadTransaction&) = delete;
  ~ReadTransaction();

 private:
  sqlite3* db_;
  int& depth_;
  int level_;
};

}  // namespace waymark::store::sqlite
