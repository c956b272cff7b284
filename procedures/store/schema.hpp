#pragma once

#include "procedures/store/sqlite.hpp"

/// The store's schema: its versions and the migrations between them (docs/store.md).
namespace procedures::store {

/// The schema version of this build: the released migrations, then one for each later version
/// that a column of a record table names as its `since` (record_columns.hpp).
int schema_version() noexcept;

/// Turns on WAL mode, full syncs and foreign keys. \throws std::runtime_error when WAL is refused.
void configure(const Database& db);

/// The file's schema version, after refusing a file that is not a store, of a newer version or
/// of a negative one.
/// \throws std::runtime_error naming the file.
int checked_version(const Database& db);

/// Runs the migrations after `version`, each in its own transaction that also sets
/// user_version. A failed one leaves the store as the previous one left it.
void migrate(const Database& db, int version);

}  // namespace procedures::store
