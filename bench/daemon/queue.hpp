#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "procedures/enums.hpp"
#include "procedures/store.hpp"
#include "procedures/store/columns.hpp"

namespace bench::daemon {

/// Where a campaign submitted to the daemon is: `reporting` once its campaign has ended and
/// until its report is written (a restart writes the report, never runs the campaign again).
enum class QueueState { queued, running, reporting, finished };

}  // namespace bench::daemon

/// The queue states' names, as the queue table and the control API spell them.
template <>
struct procedures::EnumNames<bench::daemon::QueueState> {
  static constexpr std::array values{std::pair{bench::daemon::QueueState::queued, "queued"},
                                     std::pair{bench::daemon::QueueState::running, "running"},
                                     std::pair{bench::daemon::QueueState::reporting, "reporting"},
                                     std::pair{bench::daemon::QueueState::finished, "finished"}};
};
static_assert(procedures::names_cover(procedures::EnumNames<bench::daemon::QueueState>::values));

namespace bench::daemon {

/// A campaign submitted to the daemon (benchd), in submission order.
struct QueueEntry {
  std::int64_t id = 0;
  std::string file;  ///< the campaign file (absolute)
  /// The campaign's files as submitted, by path (JSON): what it runs. Kept while its campaign
  /// may run (emptied once it is reporting or finished: the campaign's store record keeps them),
  /// and read only where it is needed (Queue::text); the listings leave it empty.
  std::string text;
  std::string name;  ///< the campaign's name
  std::string submitted_utc;
  QueueState state = QueueState::queued;
  std::int64_t campaign_id = 0;  ///< its campaign once it started (0 before)
  std::string message;           ///< why it did not start, when it did not
  /// Starts of the entry that have not (yet) reached its running campaign: counted before each
  /// start, cleared once its campaign runs; an entry that took benchd down at its last
  /// max_entry_starts starts is ended instead of started again.
  std::int64_t starts = 0;
};

/// An entry started this often without reaching its running campaign (a benchd that crashed
/// each time while loading or opening it) is ended with the reason, never started again.
inline constexpr std::int64_t max_entry_starts = 3;

/// A queue entry as `list` shows it: the entry (without its text) and its campaign's outcome
/// and durations once it has one.
struct QueueListing {
  QueueEntry entry;
  std::optional<procedures::CampaignState> outcome;
  double bench_duration_s = 0.0;
  double wall_duration_s = 0.0;
};

/// The queue table's columns (its schema is the store's migrations 3 and 8: a change to it is
/// a store migration), all but the text first: the listings read those only.
inline constexpr std::array queue_keys{"id"};
inline constexpr std::array queue_columns{
    procedures::store::column<&QueueEntry::file>("file", "TEXT NOT NULL"),
    procedures::store::column<&QueueEntry::name>("name", "TEXT NOT NULL"),
    procedures::store::column<&QueueEntry::submitted_utc>("submitted_utc", "TEXT NOT NULL"),
    procedures::store::column<&QueueEntry::state>("state", "TEXT NOT NULL"),
    procedures::store::reference<&QueueEntry::campaign_id>("campaign_id", "INTEGER"),
    procedures::store::column<&QueueEntry::message>("message", "TEXT NOT NULL"),
    procedures::store::column<&QueueEntry::starts>("starts", "INTEGER NOT NULL", 8),
    procedures::store::column<&QueueEntry::text>("text", "TEXT NOT NULL"),
};
inline constexpr procedures::store::Table<QueueEntry> queue_table{"queue", queue_keys,
                                                                  queue_columns};
/// The same table less its text: what the listings read.
inline constexpr procedures::store::Table<QueueEntry> queue_listing_table{
    "queue", queue_keys, std::span(queue_columns).first(queue_columns.size() - 1)};

/// The daemon's persistent queue of campaigns, in the `queue` table of its store: a submission
/// survives a crash, and an entry left running is resumed first (docs/daemon.md).
class Queue {
 public:
  /// Works on `store`'s connection (the store outlives the queue).
  explicit Queue(procedures::Store& store) : db_(store.database()) {}

  /// Appends a campaign (state queued); returns its entry's id.
  std::int64_t enqueue(const std::string& file, const std::string& text, const std::string& name);
  /// The queue, oldest first, finished entries included, without their texts.
  std::vector<QueueEntry> entries() const;
  /// One entry without its text, if there is one.
  std::optional<QueueEntry> entry(std::int64_t id) const;
  /// The queue as `list` shows it: entries() with their campaigns' outcomes, in one query.
  std::vector<QueueListing> listing() const;
  /// The entries not finished yet.
  std::size_t waiting() const;
  /// An entry's submitted texts (QueueEntry::text); empty once its campaign has ended.
  /// \throws std::runtime_error for no such entry.
  std::string text(std::int64_t id) const;
  /// Moves an entry on (campaign_id 0: none yet); a reporting or finished one's text is dropped.
  /// \throws std::runtime_error for no such entry.
  void set_state(std::int64_t id, QueueState state, std::int64_t campaign_id,
                 const std::string& message);
  /// Counts a start of the entry (QueueEntry::starts), committed before the start is tried.
  /// \return the starts counted, this one included.
  std::int64_t count_start(std::int64_t id);
  /// Clears the entry's count of starts: its campaign runs.
  void clear_starts(std::int64_t id);
  /// Moves an entry on from state `from` only, in one conditional write: of two connections
  /// racing for the same queued entry (the worker starting it, the API cancelling it) one wins
  /// and the other changes nothing; a reporting or finished one's text is dropped. \return false
  /// when the entry is not (or no longer) in `from`, or there is none: nothing changed.
  bool take(std::int64_t id, QueueState from, QueueState to, std::int64_t campaign_id,
            const std::string& message);

 private:
  procedures::store::Database& db_;
};

}  // namespace bench::daemon
