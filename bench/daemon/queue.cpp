#include "bench/daemon/queue.hpp"

#include <optional>
#include <stdexcept>

namespace bench::daemon {

namespace store = procedures::store;

namespace {

// campaign_id 0: none (NULL).
std::optional<std::int64_t> campaign_of(std::int64_t campaign_id) {
  return campaign_id == 0 ? std::nullopt : std::optional<std::int64_t>(campaign_id);
}

// An entry's columns but its text, from a row whose first column is its id.
QueueEntry read_entry(store::Row& row) {
  QueueEntry e;
  row.read(e.id);
  store::read_columns(row, queue_listing_table, e);
  return e;
}

// The SET clause of a move to the state bound at `state`: an entry whose campaign has ended
// (reporting, finished) keeps no text: its campaign's record keeps what it ran, its report is
// the store's, and a cancelled one never needs it.
std::string moved_sql(const std::string& state) {
  return "state = " + state + ", text = CASE WHEN " + state + " IN ('" +
         procedures::to_string(QueueState::reporting) + "', '" +
         procedures::to_string(QueueState::finished) + "') THEN '' ELSE text END";
}

}  // namespace

std::int64_t Queue::enqueue(const std::string& file, const std::string& text,
                            const std::string& name) {
  store::Transaction transaction(db_, store::Transaction::Kind::write);
  const QueueEntry entry{0, file, text, name, store::utc_now(), QueueState::queued, 0, "", 0};
  store::Statement insert(db_, store::insert_sql(queue_table));
  insert.reset();
  store::bind_columns(insert, 1, queue_table, entry);
  insert.run();
  const std::int64_t id = db_.last_insert_rowid();
  transaction.commit();
  return id;
}

std::vector<QueueEntry> Queue::entries() const {
  store::Statement select(db_, store::select_sql(queue_listing_table, {"id"}) + " ORDER BY id");
  std::vector<QueueEntry> out;
  while (select.next()) {
    store::Row row(select);
    out.push_back(read_entry(row));
  }
  return out;
}

std::optional<QueueEntry> Queue::entry(std::int64_t id) const {
  store::Statement select(db_, store::select_sql(queue_listing_table, {"id"}) + " WHERE id = ?1");
  select.bind(id);
  if (!select.next()) return std::nullopt;
  store::Row row(select);
  return read_entry(row);
}

std::vector<QueueListing> Queue::listing() const {
  // The campaigns' outcomes joined in, so a list costs one query however long the queue is.
  std::string columns;
  for (const auto& c : queue_listing_table.columns)
    columns += std::string(", q.") + c.name;
  store::Statement select(db_, "SELECT q.id" + columns +
                                   ", c.state, c.bench_duration_s, c.wall_duration_s FROM queue q "
                                   "LEFT JOIN campaigns c ON c.id = q.campaign_id ORDER BY q.id");
  std::vector<QueueListing> out;
  while (select.next()) {
    store::Row row(select);
    QueueListing& l = out.emplace_back();
    l.entry = read_entry(row);
    row.read(l.outcome);
    if (l.outcome) {
      row.read(l.bench_duration_s);
      row.read(l.wall_duration_s);
    }
  }
  return out;
}

std::size_t Queue::waiting() const {
  store::Statement count(db_, "SELECT count(*) FROM queue WHERE state != ?1");
  count.bind(QueueState::finished);
  count.next();
  return count.integer<std::size_t>(0);
}

std::string Queue::text(std::int64_t id) const {
  store::Statement select(db_, "SELECT text FROM queue WHERE id = ?1");
  select.bind(id);
  if (!select.next()) {
    throw std::runtime_error(db_.file().string() + ": no queue entry " + std::to_string(id));
  }
  return select.text(0);
}

void Queue::set_state(std::int64_t id, QueueState state, std::int64_t campaign_id,
                      const std::string& message) {
  store::Transaction transaction(db_, store::Transaction::Kind::write);
  store::Statement update(db_, "UPDATE queue SET " + moved_sql("?2") +
                                   ", campaign_id = ?3, message = ?4 WHERE id = ?1");
  update.bind(id, state, campaign_of(campaign_id), message).run();
  if (db_.changes() == 0) {
    throw std::runtime_error(db_.file().string() + ": no queue entry " + std::to_string(id));
  }
  transaction.commit();
}

std::int64_t Queue::count_start(std::int64_t id) {
  store::Transaction transaction(db_, store::Transaction::Kind::write);
  store::Statement update(db_,
                          "UPDATE queue SET starts = starts + 1 WHERE id = ?1 RETURNING starts");
  update.bind(id);
  if (!update.next()) {
    throw std::runtime_error(db_.file().string() + ": no queue entry " + std::to_string(id));
  }
  const auto starts = update.integer<std::int64_t>(0);
  update.reset();
  transaction.commit();
  return starts;
}

void Queue::clear_starts(std::int64_t id) {
  store::Transaction transaction(db_, store::Transaction::Kind::write);
  store::Statement update(db_, "UPDATE queue SET starts = 0 WHERE id = ?1");
  update.bind(id).run();
  transaction.commit();
}

bool Queue::take(std::int64_t id, QueueState from, QueueState to, std::int64_t campaign_id,
                 const std::string& message) {
  store::Transaction transaction(db_, store::Transaction::Kind::write);
  // The state is checked by the write itself, not read before it: the other connection may
  // move the entry in between.
  store::Statement update(db_, "UPDATE queue SET " + moved_sql("?3") +
                                   ", campaign_id = ?4, message = ?5 WHERE id = ?1 AND state = ?2");
  update.bind(id, from, to, campaign_of(campaign_id), message).run();
  const bool moved = db_.changes() != 0;
  transaction.commit();
  return moved;
}

}  // namespace bench::daemon
