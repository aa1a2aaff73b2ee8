// SPDX-License-Identifier: GPL-3.0-or-later
// RAII over the SQLite C API and the translation of its result codes into engine errors.
#include "engine/store/sqlite_impl.h"

#include <sqlite3.h>

#include "engine/core/errors.h"

namespace waymark::store::sqlite {

void ThrowError(sqlite3* db, int result_code, std::string_view context) {
  const int primary = result_code & 0xff;
  const std::string detail = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(result_code);
  const std::string prefix = std::string(context) + ": ";
  switch (primary) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw EnvironmentError(EnvironmentKind::kDatabase,
                             prefix + "the database is locked by another program (" + detail +
                                 "); close other Waymark windows or jobs and retry");
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      throw EnvironmentError(EnvironmentKind::kDatabase,
                             prefix + "the database file is damaged (" + detail +
                                 "); it was left untouched: restore it from a backup");
    case SQLITE_FULL:
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             prefix + "the disk (or the database's size limit) is full (" + detail +
                                 "); nothing was written: free space and retry");
    case SQLITE_READONLY:
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             prefix + "the database is read-only (" + detail +
                                 "); nothing was written: open it writable to make changes");
    case SQLITE_CANTOPEN:
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             prefix + "cannot open the database file (" + detail +
                                 "); check that its directory exists and is accessible");
    case SQLITE_IOERR:
    case SQLITE_PERM:
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             prefix + "input/output error (" + detail + ")");
    case SQLITE_CONSTRAINT:
      ThrowInvalidArgument(prefix + "the record breaks a rule of the database (" + detail + ")");
    default:
      throw EnvironmentError(
          EnvironmentKind::kDatabase,
          prefix + "database error " + std::to_string(result_code) + " (" + detail + ")");
  }
}

void Execute(sqlite3* db, const char* sql, std::string_view context) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &message);
  sqlite3_free(message);
  if (rc != SQLITE_OK) ThrowError(db, rc, context);
}

std::int64_t QueryInteger(sqlite3* db, const char* sql, std::string_view context) {
  Statement statement(db, sql, context);
  Query query(statement, context);
  if (!query.Step()) ThrowError(db, SQLITE_ERROR, std::string(context) + " (no result)");
  return query.Integer(0);
}

std::vector<std::string> QueryTextColumn(sqlite3* db, const char* sql, std::string_view context) {
  Statement statement(db, sql, context);
  Query query(statement, context);
  std::vector<std::string> rows;
  while (query.Step()) rows.push_back(query.Text(0));
  return rows;
}

Connection::~Connection() {
  if (db_ != nullptr) sqlite3_close_v2(db_);
}

void Connection::Open(const std::string& uri, int flags, std::string_view display_path) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(uri.c_str(), &db, flags | SQLITE_OPEN_URI, nullptr);
  if (rc != SQLITE_OK) {
    // The handle carries the message even on failure; close it after reading.
    std::string context = "opening '" + std::string(display_path) + "'";
    Connection holder;
    holder.db_ = db;
    ThrowError(db, rc, context);
  }
  db_ = db;
  sqlite3_extended_result_codes(db_, 1);
}

Statement::Statement(sqlite3* db, std::string_view sql, std::string_view context) : db_(db) {
  const int rc = sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()),
                                    SQLITE_PREPARE_PERSISTENT, &statement_, nullptr);
  if (rc != SQLITE_OK) ThrowError(db, rc, context);
}

Statement::~Statement() { sqlite3_finalize(statement_); }

Statement& StatementCache::Get(std::string_view sql) {
  auto it = statements_.find(std::string(sql));
  if (it == statements_.end()) {
    it = statements_.emplace(std::string(sql), std::make_unique<Statement>(db_, sql)).first;
  }
  return *it->second;
}

Query::~Query() {
  sqlite3_reset(statement_.get());
  sqlite3_clear_bindings(statement_.get());
}

bool Query::Step() {
  const int rc = sqlite3_step(statement_.get());
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  ThrowError(statement_.db(), rc, context_);
}

void Query::Run() {
  while (Step()) {
  }
}

bool Query::IsNull(int column) const {
  return sqlite3_column_type(statement_.get(), column) == SQLITE_NULL;
}

std::int64_t Query::Integer(int column) const {
  return sqlite3_column_int64(statement_.get(), column);
}

double Query::Real(int column) const { return sqlite3_column_double(statement_.get(), column); }

std::string Query::Text(int column) const {
  const auto* text = sqlite3_column_text(statement_.get(), column);
  const int size = sqlite3_column_bytes(statement_.get(), column);
  return text == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(text), size);
}

std::span<const std::uint8_t> Query::BlobView(int column) const {
  const auto* data =
      static_cast<const std::uint8_t*>(sqlite3_column_blob(statement_.get(), column));
  const int size = sqlite3_column_bytes(statement_.get(), column);
  if (data == nullptr) return {};
  return {data, static_cast<std::size_t>(size)};
}

std::vector<std::uint8_t> Query::BlobColumn(int column) const {
  const auto view = BlobView(column);
  return {view.begin(), view.end()};
}

void Query::CheckBind(int result_code) {
  if (result_code != SQLITE_OK) ThrowError(statement_.db(), result_code, context_);
  ++next_index_;
}

void Query::BindNext(std::int64_t value) {
  CheckBind(sqlite3_bind_int64(statement_.get(), next_index_, value));
}

void Query::BindNext(double value) {
  CheckBind(sqlite3_bind_double(statement_.get(), next_index_, value));
}

void Query::BindNext(std::string_view value) {
  CheckBind(sqlite3_bind_text64(statement_.get(), next_index_, value.data(), value.size(),
                                SQLITE_TRANSIENT, SQLITE_UTF8));
}

void Query::BindNext(std::nullptr_t) {
  CheckBind(sqlite3_bind_null(statement_.get(), next_index_));
}

void Query::BindNext(const Blob& value) {
  CheckBind(sqlite3_bind_blob64(statement_.get(), next_index_, value.bytes.data(),
                                value.bytes.size(), SQLITE_TRANSIENT));
}

Transaction::Transaction(sqlite3* db, int& depth, std::string_view context)
    : db_(db), depth_(depth), level_(depth), context_(context) {
  if (level_ == 0) {
    Execute(db_, "BEGIN IMMEDIATE", context_);
  } else {
    Execute(db_, ("SAVEPOINT sp" + std::to_string(level_)).c_str(), context_);
  }
  ++depth_;
}

Transaction::~Transaction() {
  if (done_) return;
  --depth_;
  // Errors while rolling back cannot be reported from a destructor; SQLite rolls back on its
  // own when the connection closes or the next transaction starts after a failed COMMIT.
  if (level_ == 0) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  } else {
    const std::string name = "sp" + std::to_string(level_);
    sqlite3_exec(db_, ("ROLLBACK TO " + name + "; RELEASE " + name).c_str(), nullptr, nullptr,
                 nullptr);
  }
}

void Transaction::Commit() {
  if (level_ == 0) {
    Execute(db_, "COMMIT", context_);
  } else {
    Execute(db_, ("RELEASE sp" + std::to_string(level_)).c_str(), context_);
  }
  done_ = true;
  --depth_;
}

ReadTransaction::ReadTransaction(sqlite3* db, int& depth, std::string_view context)
    : db_(db), depth_(depth), level_(depth) {
  if (level_ == 0) Execute(db_, "BEGIN DEFERRED", context);
  ++depth_;
}

ReadTransaction::~ReadTransaction() {
  --depth_;
  // Ending a read-only transaction cannot lose data; if COMMIT fails, ROLLBACK ends it.
  if (level_ == 0 && sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

}  // namespace waymark::store::sqlite
