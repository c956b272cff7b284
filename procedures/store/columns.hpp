#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <type_traits>

#include "procedures/store/sqlite.hpp"

/// Column tables: one table per record type lists its stored columns (name, SQL declaration,
/// the schema version that added it, the member it holds), and that one table makes the
/// migration that adds a column, the INSERT, the SELECT and row read, and the tests' round trip
/// (README.md). A new field is one line in the record's table.
namespace procedures::store {

/// One stored column of `Record`.
template <typename Record>
struct Column {
  const char* name;         ///< the column's name
  const char* declaration;  ///< its SQL type and constraints, as in the schema ("ANY", ...)
  int since;                ///< the schema version whose migration added it
  /// Binds the record's value at a statement's parameter `index`.
  void (*bind)(Statement& statement, int index, const Record& record);
  /// Reads the row's next column into the record.
  void (*read)(Row& row, Record& record);
  /// Whether two records hold the same value here (doubles bit for bit; NaN is NaN).
  bool (*same)(const Record& a, const Record& b);
};

namespace detail {

template <typename R, typename T>
R record_of(T R::*);

template <typename T>
bool same_value(const T& a, const T& b) {
  if constexpr (std::is_same_v<T, double>) {
    // The store keeps a double's 8 bytes (ANY column) except NaN, which comes back as NULL.
    return (std::isnan(a) && std::isnan(b)) ||
           std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
  } else {
    return a == b;
  }
}

}  // namespace detail

/// The record type of a member pointer.
template <auto member>
using RecordOf = decltype(detail::record_of(member));

/// A column holding the value that `get` gives of a record (a reference to a double, text,
/// count, flag or named enumeration in it): what column() and element() are made of, and what
/// a member of a member needs.
template <typename Record, auto get>
constexpr Column<Record> field(const char* name, const char* declaration, int since = 1) {
  return {name,
          declaration,
          since,
          [](Statement& s, int index, const Record& r) { s.bind_at(index, get(r)); },
          [](Row& row, Record& r) { row.read(get(r)); },
          [](const Record& a, const Record& b) { return detail::same_value(get(a), get(b)); }};
}

/// A column holding `member`.
template <auto member>
constexpr Column<RecordOf<member>> column(const char* name, const char* declaration,
                                          int since = 1) {
  return field < RecordOf<member>, [](auto& r) -> auto& {
    return r.*member;
  }
  > (name, declaration, since);
}

/// A column holding element `i` of the array `member` (a position's three angles ...).
template <auto member, std::size_t i>
constexpr Column<RecordOf<member>> element(const char* name, const char* declaration,
                                           int since = 1) {
  return field < RecordOf<member>, [](auto& r) -> auto& {
    return (r.*member)[i];
  }
  > (name, declaration, since);
}

/// A column holding the row id `member` refers to, 0 in the record for none: NULL in the store,
/// so that its foreign key holds.
template <auto member>
constexpr Column<RecordOf<member>> reference(const char* name, const char* declaration,
                                             int since = 1) {
  using R = RecordOf<member>;
  return {name,
          declaration,
          since,
          [](Statement& s, int index, const R& r) {
            if (r.*member == 0) {
              s.bind_at(index, std::nullopt);
            } else {
              s.bind_at(index, r.*member);
            }
          },
          [](Row& row, R& r) {
            if (row.is_null()) {
              row.skip();
              r.*member = 0;
            } else {
              row.read(r.*member);
            }
          },
          [](const R& a, const R& b) { return a.*member == b.*member; }};
}

/// A stored table: its name, the columns of its key that the record does not hold (bound or
/// read apart by the store), and the record's columns.
template <typename Record>
struct Table {
  const char* name;
  std::span<const char* const> keys;
  std::span<const Column<Record>> columns;
};

/// "a, b, c": the names of the table's columns after `keys` (what the statement binds or reads
/// before them).
template <typename Record>
std::string column_list(const Table<Record>& table, std::initializer_list<const char*> keys) {
  std::string list;
  for (const char* key : keys)
    list += (list.empty() ? "" : ", ") + std::string(key);
  for (const Column<Record>& c : table.columns)
    list += (list.empty() ? "" : ", ") + std::string(c.name);
  return list;
}

/// "INSERT INTO table (keys..., columns...) VALUES (?1, ...)": bind the keys first.
template <typename Record>
std::string insert_sql(const Table<Record>& table, std::initializer_list<const char*> keys = {}) {
  std::string values;
  for (std::size_t i = 1; i <= keys.size() + table.columns.size(); ++i)
    values += (i == 1 ? "?" : ", ?") + std::to_string(i);
  return std::string("INSERT INTO ") + table.name + " (" + column_list(table, keys) + ") VALUES (" +
         values + ")";
}

/// "SELECT keys..., columns... FROM table": read the keys, then read_columns().
template <typename Record>
std::string select_sql(const Table<Record>& table, std::initializer_list<const char*> keys = {}) {
  return "SELECT " + column_list(table, keys) + " FROM " + table.name;
}

/// Binds the record's columns from parameter `first` on (after bind() of the keys).
template <typename Record>
void bind_columns(Statement& statement, int first, const Table<Record>& table,
                  const Record& record) {
  for (const Column<Record>& c : table.columns)
    c.bind(statement, first++, record);
}

/// Reads the record's columns from the row's current column on.
template <typename Record>
void read_columns(Row& row, const Table<Record>& table, Record& record) {
  for (const Column<Record>& c : table.columns)
    c.read(row, record);
}

}  // namespace procedures::store
