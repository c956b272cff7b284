#include "procedures/store/sqlite.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <limits>
#include <vector>

#include <sqlite3.h>
#include <sys/stat.h>

#include "devices/text_file.hpp"

namespace procedures {

bool StoreError::unwritable() const noexcept {
  switch (code_ & 0xFF) {
    case SQLITE_FULL:
    case SQLITE_READONLY:
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
    case SQLITE_IOERR:
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
      return true;
    default:
      return false;
  }
}

}  // namespace procedures

namespace procedures::store {

namespace fs = std::filesystem;

std::string statement_name(std::string_view sql) {
  std::vector<std::string_view> words;
  for (std::size_t i = 0; i < sql.size() && words.size() < 64;) {
    const std::size_t start = sql.find_first_not_of(" \n\t(,;", i);
    if (start == std::string_view::npos) break;
    const std::size_t end = std::min(sql.find_first_of(" \n\t(),;=", start), sql.size());
    words.push_back(sql.substr(start, end - start));
    i = end;
  }
  if (words.empty()) return "an empty statement";
  const auto upper = [](std::string_view w) {
    std::string u(w);
    for (char& c : u)
      c = static_cast<char>(c >= 'a' && c <= 'z' ? c - 'a' + 'A' : c);
    return u;
  };
  const std::string verb = upper(words[0]);
  // The word after the first `keyword` (the table), if any.
  const auto after = [&](std::string_view keyword) -> std::string {
    for (std::size_t i = 1; i + 1 < words.size(); ++i) {
      if (upper(words[i]) == keyword) return std::string(words[i + 1]);
    }
    return {};
  };
  std::string object;
  if (verb == "SELECT" || verb == "DELETE") {
    object = after("FROM");
    if (!object.empty()) object = "FROM " + object;
  } else if (verb == "INSERT") {
    object = after("INTO");
    if (!object.empty()) object = "INTO " + object;
  } else if ((verb == "UPDATE" || verb == "PRAGMA") && words.size() > 1) {
    object = words[1];
  } else if (verb == "CREATE" && words.size() > 2) {
    object = upper(words[1]) + " " + std::string(words[2]);
  } else if (verb == "BEGIN" && words.size() > 1) {
    object = upper(words[1]);
  }
  return object.empty() ? verb : verb + " " + object;
}

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch());
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  std::array<char, 32> text{};
  const std::size_t length = std::strftime(text.data(), text.size(), "%Y-%m-%dT%H:%M:%S", &utc);
  std::snprintf(text.data() + length, text.size() - length, ".%03dZ",
                static_cast<int>(ms.count() % 1000));
  return text.data();
}

Database::Database(const fs::path& file, bool read_only) : file_(file), read_only_(read_only) {
  // stat() follows a symbolic link: what counts is the file SQLite would open, and beside which
  // it would create its -wal and -shm files.
  struct stat st {};
  if (::stat(file.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    throw std::runtime_error(file.string() + ": is " + devices::file_kind(st.st_mode) +
                             ", not a store file (a store is a regular file)");
  }
  // A reader is never created and never writes (the store sets PRAGMA query_only), but is not
  // SQLITE_OPEN_READONLY: a read-only connection to a WAL store cannot remove the -wal and -shm
  // files it opened when it closes, and would leave them beside the store it only read.
  const int flags = read_only ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(file.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string reason = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    throw std::runtime_error(file.string() + ": cannot open: " + reason);
  }
  // A writer holds the lock for one commit (milliseconds); 5 s rides out a checkpoint or a
  // second process (a report) without failing.
  sqlite3_busy_timeout(db_, 5000);
}

Database::~Database() {
  sqlite3_close_v2(db_);
}

void Database::exec(const std::string& sql) const {
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) fail(sql);
}

std::int64_t Database::last_insert_rowid() const noexcept {
  return sqlite3_last_insert_rowid(db_);
}

int Database::changes() const noexcept {
  return sqlite3_changes(db_);
}

void Database::fail(std::string_view sql) const {
  const int code = sqlite3_errcode(db_);
  // Opening any file succeeds; one that is not SQLite shows up on the first read.
  if (code == SQLITE_NOTADB) {
    throw StoreError(file_.string() + ": not an SQLite database, so not a bench store", code);
  }
  throw StoreError(
      file_.string() + ": " + sqlite3_errmsg(db_) + " (in " + statement_name(sql) + ")", code);
}

Statement::Statement(const Database& db, const std::string& sql) : db_(db) {
  if (sqlite3_prepare_v2(db_.handle(), sql.c_str(), static_cast<int>(sql.size()), &stmt_,
                         nullptr) != SQLITE_OK) {
    db_.fail(sql);
  }
}

Statement::~Statement() {
  sqlite3_finalize(stmt_);
}

void Statement::reset() {
  sqlite3_reset(stmt_);
}

bool Statement::next() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc != SQLITE_DONE) db_.fail(sql());
  return false;
}

void Statement::run() {
  if (next()) {
    throw std::runtime_error(file().string() + ": unexpected row from " + statement_name(sql()));
  }
}

double Statement::real(int column) const {
  if (sqlite3_column_type(stmt_, column) == SQLITE_NULL) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return sqlite3_column_double(stmt_, column);
}

bool Statement::is_null(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}

std::string Statement::text(int column) const {
  // The blob accessor gives the text's bytes as char without a reinterpret_cast; it must come
  // before sqlite3_column_bytes.
  const auto* data = static_cast<const char*>(sqlite3_column_blob(stmt_, column));
  const int size = sqlite3_column_bytes(stmt_, column);
  if (data == nullptr) return {};
  return {data, static_cast<std::size_t>(size)};
}

void Statement::corrupt(const std::string& what, int column) const {
  throw std::runtime_error(file().string() + ": corrupt store: " + what + " in column " +
                           sqlite3_column_name(stmt_, column));
}

std::string Statement::sql() const {
  return sqlite3_sql(stmt_);
}

void Statement::bind_at(int index, double value) {
  check(sqlite3_bind_double(stmt_, index, value));
}

void Statement::bind_at(int index, std::string_view value) {
  // A null data pointer would bind NULL instead of an empty text.
  check(sqlite3_bind_text64(stmt_, index, value.empty() ? "" : value.data(), value.size(),
                            SQLITE_TRANSIENT, SQLITE_UTF8));
}

void Statement::bind_at(int index, const std::vector<double>& values) {
  std::string text;
  for (const double value : values) {
    // 17 significant digits give every double back exactly.
    std::array<char, 32> buffer{};
    const auto end = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                   std::chars_format::general, 17);
    text += (text.empty() ? "" : ",") + std::string(buffer.data(), end.ptr);
  }
  bind_at(index, std::string_view(text));
}

void Statement::bind_at(int index, std::nullopt_t) {
  check(sqlite3_bind_null(stmt_, index));
}

void Statement::bind_int64(int index, std::int64_t value) {
  check(sqlite3_bind_int64(stmt_, index, value));
}

std::int64_t Statement::int64(int column) const {
  return sqlite3_column_int64(stmt_, column);
}

void Statement::out_of_range(const std::string& value) const {
  throw std::runtime_error(file().string() + ": " + value + " is out of SQLite's integer range");
}

void Statement::check(int rc) const {
  if (rc != SQLITE_OK) db_.fail(sql());
}

std::vector<std::string> Row::items() {
  const std::string text = statement_.text(column_++);
  std::vector<std::string> out;
  if (text.empty()) return out;
  std::size_t begin = 0;
  for (std::size_t comma = text.find(',');; comma = text.find(',', begin)) {
    out.push_back(
        text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (comma == std::string::npos) return out;
    begin = comma + 1;
  }
}

void Row::read(std::vector<double>& values) {
  values.clear();
  for (const std::string& item : items()) {
    double value = 0.0;
    const auto end = std::from_chars(item.data(), item.data() + item.size(), value);
    if (end.ec != std::errc{} || end.ptr != item.data() + item.size()) {
      statement_.corrupt("'" + item + "' is not a number", column_ - 1);
    }
    values.push_back(value);
  }
}

Transaction::Transaction(const Database& db, Kind kind) : db_(db) {
  db_.exec(kind == Kind::write ? "BEGIN IMMEDIATE" : "BEGIN");
}

Transaction::~Transaction() {
  // SQLite may have rolled back already (I/O error, full disk): a failing ROLLBACK is fine.
  if (open_) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  db_.exec("COMMIT");
  open_ = false;
}

}  // namespace procedures::store
