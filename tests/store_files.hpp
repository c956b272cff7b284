// Bad store files made for real: a read-only one and one with a corrupted page, for the tests of
// the store's own checks and of benchd refusing to start on them; and one statement run on a
// store behind its back, to read what it holds or to change it as another build would have, and
// the columns of a fresh store taken back to an older version's.
#pragma once

#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fcntl.h>
#include <linux/fs.h>
#include <sqlite3.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include "procedures/store/record_columns.hpp"

namespace test_store {

/// Runs `sql` on the SQLite file `file` and returns the first column of its first row as text
/// ("" for NULL or no row). \throws std::runtime_error naming the file and SQLite's reason.
inline std::string sql_text(const std::filesystem::path& file, const std::string& sql) {
  sqlite3* db = nullptr;
  if (sqlite3_open(file.c_str(), &db) != SQLITE_OK) {
    const std::string why = db != nullptr ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw std::runtime_error(file.string() + ": " + why);
  }
  sqlite3_stmt* stmt = nullptr;
  std::string value;
  int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr);
  if (rc == SQLITE_OK) rc = sqlite3_step(stmt);
  if (rc == SQLITE_ROW && sqlite3_column_text(stmt, 0) != nullptr)
    value = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  const std::string why = sqlite3_errmsg(db);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) throw std::runtime_error(file.string() + ": " + why);
  return value;
}

/// Makes a file read-only for as long as it lives: mode 0444, and for root (whom no mode stops,
/// as CI runs) the immutable attribute too, which also fails writes through descriptors already
/// open. ok() is false where neither holds (a filesystem without the attribute), and the test
/// should skip then; immutable() says whether the attribute is set.
class ReadOnlyFile {
 public:
  explicit ReadOnlyFile(std::filesystem::path file) : file_(std::move(file)) {
    std::filesystem::permissions(file_, std::filesystem::perms::owner_read |
                                            std::filesystem::perms::group_read |
                                            std::filesystem::perms::others_read);
    immutable_ = ::geteuid() == 0 && set_immutable(true);
    ok_ = ::geteuid() != 0 || immutable_;
  }
  ~ReadOnlyFile() {
    if (immutable_) set_immutable(false);
    std::error_code ec;
    std::filesystem::permissions(file_, std::filesystem::perms::owner_write,
                                 std::filesystem::perm_options::add, ec);
  }
  ReadOnlyFile(const ReadOnlyFile&) = delete;
  ReadOnlyFile& operator=(const ReadOnlyFile&) = delete;
  bool ok() const { return ok_; }
  bool immutable() const { return immutable_; }

 private:
  bool set_immutable(bool on) const {
    const int fd = ::open(file_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return false;
    int flags = 0;
    bool done = ::ioctl(fd, FS_IOC_GETFLAGS, &flags) == 0;
    if (done) {
      flags = on ? (flags | FS_IMMUTABLE_FL) : (flags & ~FS_IMMUTABLE_FL);
      done = ::ioctl(fd, FS_IOC_SETFLAGS, &flags) == 0;
    }
    ::close(fd);
    return done;
  }

  std::filesystem::path file_;
  bool ok_ = false;
  bool immutable_ = false;
};

/// Overwrites the root page of `table` in a closed SQLite file with garbage, as a failing disk
/// would: the header and the schema (page 1) stay whole, so the file still opens.
inline void corrupt_table_page(const std::filesystem::path& file, const std::string& table) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    throw std::runtime_error("cannot open " + file.string());
  }
  sqlite3_stmt* stmt = nullptr;
  const std::string sql =
      "SELECT rootpage, (SELECT page_size FROM pragma_page_size) FROM "
      "sqlite_master WHERE name = ?1";
  sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr);
  sqlite3_bind_text(stmt, 1, table.c_str(), -1, SQLITE_TRANSIENT);
  std::int64_t page = 0;
  std::int64_t size = 0;
  if (sqlite3_step(stmt) == SQLITE_ROW) {
    page = sqlite3_column_int64(stmt, 0);
    size = sqlite3_column_int64(stmt, 1);
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  if (page < 2) throw std::runtime_error("no table " + table + " in " + file.string());
  std::fstream out(file, std::ios::in | std::ios::out | std::ios::binary);
  out.seekp((page - 1) * size);
  const std::vector<char> garbage(static_cast<std::size_t>(size), '\xA5');
  out.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

/// The SQL that takes the columns of a fresh store back to what schema version `version` had:
/// an ALTER TABLE ... DROP COLUMN for every column of the record tables that a later version
/// added (procedures/store/record_columns.hpp). The tables and CHECKs of later scripts are the
/// caller's to take back.
inline std::string drop_columns_after(int version) {
  namespace store = procedures::store;
  std::string sql;
  const auto drop = [&](const auto& table) {
    for (const auto& c : table.columns) {
      if (c.since > version)
        sql += std::string("ALTER TABLE ") + table.name + " DROP COLUMN " + c.name + ";";
    }
  };
  drop(store::campaigns_table);
  drop(store::steps_table);
  drop(store::trials_table);
  drop(store::alignments_table);
  drop(store::calibration_records_table);
  drop(store::calibration_points_table);
  drop(store::coefficient_sets_table);
  drop(store::coefficients_table);
  drop(store::events_table);
  drop(store::monitor_table);
  return sql;
}

}  // namespace test_store
