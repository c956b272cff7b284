#pragma once

#include <concepts>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "procedures/enums.hpp"

struct sqlite3;
struct sqlite3_stmt;

/// A thin RAII layer over SQLite for the store and the daemon's queue (README.md): a
/// connection, prepared statements whose values are only ever bound, rows read left to right,
/// and transactions that roll back unless committed. Every failure is a StoreError naming the
/// file and the statement by its verb and table.
namespace procedures {

/// An SQLite error of the store, with its result code; the message names the file and the
/// statement (its verb and table), never a cut of its SQL.
class StoreError : public std::runtime_error {
 public:
  StoreError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  /// The SQLite primary result code (SQLITE_FULL, SQLITE_READONLY, SQLITE_CORRUPT, ...).
  int code() const noexcept { return code_; }
  /// Whether the store cannot take writes until someone repairs it: full, read-only, corrupt,
  /// not a database, or an I/O error (not a busy lock or a refused value).
  bool unwritable() const noexcept;

 private:
  int code_;
};

}  // namespace procedures

namespace procedures::store {

/// What a statement does, named whole: its verb and the table or pragma it works on ("INSERT
/// INTO trials", "PRAGMA quick_check"): what a message quotes instead of the SQL.
std::string statement_name(std::string_view sql);

/// ISO 8601 UTC with milliseconds, "2026-12-13T08:29:22.123Z", from the system clock.
std::string utc_now();

/// One connection to an SQLite file with a busy timeout of 5 s: read-write (created if missing),
/// or read-only (never created; the owner sets PRAGMA query_only, so no statement on it writes).
class Database {
 public:
  /// Refuses, before SQLite opens it, a path that is there but not a regular file (a device, a
  /// FIFO, a directory; a symbolic link is followed to what it names), so that SQLite never
  /// puts a journal beside a device. \throws std::runtime_error naming the file when it cannot
  /// be opened.
  explicit Database(const std::filesystem::path& file, bool read_only = false);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  /// The file, as errors name it.
  const std::filesystem::path& file() const noexcept { return file_; }
  /// Whether it was opened read-only.
  bool read_only() const noexcept { return read_only_; }
  /// The raw handle, for what the wrapper has no call for (sqlite3_db_readonly ...).
  sqlite3* handle() const noexcept { return db_; }
  /// Runs statements without parameters: transaction control, pragmas, migration scripts.
  void exec(const std::string& sql) const;
  /// The rowid of the last INSERT on this connection.
  std::int64_t last_insert_rowid() const noexcept;
  /// Rows changed by the last INSERT, UPDATE or DELETE.
  int changes() const noexcept;
  /// Throws the StoreError of the connection's last failure, naming `sql`'s statement.
  [[noreturn]] void fail(std::string_view sql) const;

 private:
  std::filesystem::path file_;
  bool read_only_ = false;
  sqlite3* db_ = nullptr;
};

/// A prepared statement. Values are only ever bound (?1, ?2, ...), never spliced into SQL.
class Statement {
 public:
  Statement(const Database& db, const std::string& sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  /// Resets the statement and binds `values` to ?1, ?2, ... in order.
  template <typename... Values>
  Statement& bind(const Values&... values) {
    reset();
    [[maybe_unused]] int index = 0;
    (bind_at(++index, values), ...);
    return *this;
  }
  /// Clears the last run, keeping bound values (bind() does it too).
  void reset();

  /// Binds one value at `index` (1-based). A NaN is stored as NULL; an enumeration by its name.
  void bind_at(int index, double value);
  void bind_at(int index, std::string_view value);
  void bind_at(int index, const std::string& value) { bind_at(index, std::string_view(value)); }
  void bind_at(int index, const char* value) { bind_at(index, std::string_view(value)); }
  void bind_at(int index, std::nullopt_t);
  void bind_at(int index, bool value) { bind_int64(index, value ? 1 : 0); }
  template <std::integral T>
  requires(!std::same_as<T, bool>) void bind_at(int index, T value) {
    // size_t and uint64_t counts beyond SQLite's signed 64 bits are refused, not wrapped.
    if (!std::in_range<std::int64_t>(value)) out_of_range(std::to_string(value));
    bind_int64(index, static_cast<std::int64_t>(value));
  }
  template <NamedEnum Enum>
  void bind_at(int index, Enum value) {
    bind_at(index, std::string_view(to_string(value)));
  }
  /// A list as one text, its items comma-separated: names, or doubles to 17 digits.
  template <NamedEnum Enum>
  void bind_at(int index, const std::vector<Enum>& values) {
    std::string text;
    for (const Enum value : values)
      text += (text.empty() ? "" : ",") + std::string(to_string(value));
    bind_at(index, std::string_view(text));
  }
  void bind_at(int index, const std::vector<double>& values);
  template <typename T>
  void bind_at(int index, const std::optional<T>& value) {
    if (value) {
      bind_at(index, *value);
    } else {
      bind_at(index, std::nullopt);
    }
  }

  /// Steps once: true with a row to read, false when done.
  bool next();
  /// Runs a statement that returns no rows.
  void run();

  /// Column `column` of the current row: NULL reads back as NaN (SQLite stores a NaN as NULL).
  double real(int column) const;
  /// An integer column. \throws std::runtime_error (corrupt store) when it does not fit T.
  template <std::integral T>
  T integer(int column) const {
    const std::int64_t value = int64(column);
    if (!std::in_range<T>(value)) corrupt(std::to_string(value) + " out of range", column);
    return static_cast<T>(value);
  }
  bool is_null(int column) const;
  std::string text(int column) const;
  /// Throws the store's "corrupt store" error for `what` in `column`.
  [[noreturn]] void corrupt(const std::string& what, int column) const;

  const std::filesystem::path& file() const noexcept { return db_.file(); }
  std::string sql() const;

 private:
  void bind_int64(int index, std::int64_t value);
  std::int64_t int64(int column) const;
  [[noreturn]] void out_of_range(const std::string& value) const;
  void check(int rc) const;

  const Database& db_;
  sqlite3_stmt* stmt_ = nullptr;
};

/// Reads the columns of the current row left to right.
class Row {
 public:
  explicit Row(const Statement& statement) : statement_(statement) {}
  double real() { return statement_.real(column_++); }
  template <std::integral T>
  T integer() {
    return statement_.integer<T>(column_++);
  }
  std::string text() { return statement_.text(column_++); }
  bool is_null() const { return statement_.is_null(column_); }
  void skip() { ++column_; }

  /// Reads the next column into `value`, by its type.
  void read(double& value) { value = real(); }
  void read(std::string& value) { value = text(); }
  void read(bool& value) { value = integer<int>() != 0; }
  template <std::integral T>
  requires(!std::same_as<T, bool>) void read(T& value) { value = integer<T>(); }
  /// NULL reads as nothing, anything else as a T.
  template <typename T>
  void read(std::optional<T>& value) {
    if (is_null()) {
      skip();
      value.reset();
    } else {
      read(value.emplace());
    }
  }
  /// A list of names or doubles, as bind_at() wrote it.
  template <NamedEnum Enum>
  void read(std::vector<Enum>& values) {
    values.clear();
    for (const std::string& item : items()) {
      const std::optional<Enum> parsed = from_name<Enum>(item);
      if (!parsed) statement_.corrupt("unknown name '" + item + "'", column_ - 1);
      values.push_back(*parsed);
    }
  }
  void read(std::vector<double>& values);
  /// A stored name; the schema's CHECKs allow only known ones, so another is corruption.
  template <NamedEnum Enum>
  void read(Enum& value) {
    const std::string name = statement_.text(column_);
    const std::optional<Enum> parsed = from_name<Enum>(name);
    if (!parsed) statement_.corrupt("unknown name '" + name + "'", column_);
    value = *parsed;
    ++column_;
  }

 private:
  // The next column's comma-separated items (none for NULL or an empty text).
  std::vector<std::string> items();

  const Statement& statement_;
  int column_ = 0;
};

/// One transaction. A write one is BEGIN IMMEDIATE: it takes the write lock first, so a busy
/// store fails before anything changes, never at COMMIT. A read one gives its statements one
/// snapshot. Anything not committed is rolled back when it goes out of scope.
class Transaction {
 public:
  enum class Kind { read, write };

  Transaction(const Database& db, Kind kind);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void commit();

 private:
  const Database& db_;
  bool open_ = true;
};

}  // namespace procedures::store
