#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "procedures/enums.hpp"
#include "procedures/store.hpp"
#include "procedures/store/columns.hpp"

namespace bench::daemon {

/// Where a campaign submitted to the daemon is.
enum class QueueState { queued, running, finished };

}  // namespace bench::daemon

/// The queue states' names, as the queue table and the control API spell them.
template <>
struct procedures::EnumNames<bench::daemon::QueueState> {
  static constexpr std::array values{std::pair{bench::daemon::QueueState::queued, "queued"},
                                     std::pair{bench::daemon::QueueState::running, "running"},
                                     std::pair{bench::daemon::QueueState::finished, "finished"}};
};
static_assert(procedures::names_cover(procedures::EnumNames<bench::daemon::QueueState>::values));

namespace bench::daemon {

/// A campaign submitted to the daemon (benchd), in submission order.
struct QueueEntry {
  std::int64_t id = 0;
  std::string file;  ///< the campaign file (absolute)
  std::string text;  ///< the campaign's files as submitted, by path (JSON): what it runs
  std::string name;  ///< the campaign's name
  std::string submitted_utc;
  QueueState state = QueueState::queued;
  std::int64_t campaign_id = 0;  ///< its campaign once it started (0 before)
  std::string message;           ///< why it did not start, when it did not
};

/// The queue table's columns (its schema is the store's migration 3: a change to it is a
/// store migration).
inline constexpr std::array queue_keys{"id"};
inline constexpr std::array queue_columns{
    procedures::store::column<&QueueEntry::file>("file", "TEXT NOT NULL"),
    procedures::store::column<&QueueEntry::text>("text", "TEXT NOT NULL"),
    procedures::store::column<&QueueEntry::name>("name", "TEXT NOT NULL"),
    procedures::store::column<&QueueEntry::submitted_utc>("submitted_utc", "TEXT NOT NULL"),
    procedures::store::column<&QueueEntry::state>("state", "TEXT NOT NULL"),
    procedures::store::reference<&QueueEntry::campaign_id>("campaign_id", "INTEGER"),
    procedures::store::column<&QueueEntry::message>("message", "TEXT NOT NULL"),
};
inline constexpr procedures::store::Table<QueueEntry> queue_table{"queue", queue_keys,
                                                                  queue_columns};

/// The daemon's persistent queue of campaigns, in the `queue` table of its store: a submission
/// survives a crash, and an entry left running is resumed first (docs/daemon.md).
class Queue {
 public:
  /// Works on `store`'s connection (the store outlives the queue).
  explicit Queue(procedures::Store& store) : db_(store.database()) {}

  /// Appends a campaign (state queued); returns its entry's id.
  std::int64_t enqueue(const std::string& file, const std::string& text, const std::string& name);
  /// The queue, oldest first, finished entries included.
  std::vector<QueueEntry> entries() const;
  /// Moves an entry on (campaign_id 0: none yet). \throws std::runtime_error for no such entry.
  void set_state(std::int64_t id, QueueState state, std::int64_t campaign_id,
                 const std::string& message);
  /// Moves an entry on from state `from` only, in one conditional write: of two connections
  /// racing for the same queued entry (the worker starting it, the API cancelling it) one wins
  /// and the other changes nothing. \return false when the entry is not (or no longer) in
  /// `from`, or there is none: nothing changed.
  bool take(std::int64_t id, QueueState from, QueueState to, std::int64_t campaign_id,
            const std::string& message);

 private:
  procedures::store::Database& db_;
};

}  // namespace bench::daemon
