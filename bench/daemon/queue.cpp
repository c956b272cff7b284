#include "bench/daemon/queue.hpp"

#include <optional>
#include <stdexcept>

namespace bench::daemon {

namespace store = procedures::store;

std::int64_t Queue::enqueue(const std::string& file, const std::string& text,
                            const std::string& name) {
  store::Transaction transaction(db_, store::Transaction::Kind::write);
  const QueueEntry entry{0, file, text, name, store::utc_now(), QueueState::queued, 0, ""};
  store::Statement insert(db_, store::insert_sql(queue_table));
  insert.reset();
  store::bind_columns(insert, 1, queue_table, entry);
  insert.run();
  const std::int64_t id = db_.last_insert_rowid();
  transaction.commit();
  return id;
}

std::vector<QueueEntry> Queue::entries() const {
  store::Statement select(db_, store::select_sql(queue_table, {"id"}) + " ORDER BY id");
  std::vector<QueueEntry> out;
  while (select.next()) {
    store::Row row(select);
    QueueEntry& e = out.emplace_back();
    row.read(e.id);
    store::read_columns(row, queue_table, e);
  }
  return out;
}

namespace {

// campaign_id 0: none (NULL).
std::optional<std::int64_t> campaign_of(std::int64_t campaign_id) {
  return campaign_id == 0 ? std::nullopt : std::optional<std::int64_t>(campaign_id);
}

}  // namespace

void Queue::set_state(std::int64_t id, QueueState state, std::int64_t campaign_id,
                      const std::string& message) {
  store::Transaction transaction(db_, store::Transaction::Kind::write);
  store::Statement update(
      db_, "UPDATE queue SET state = ?2, campaign_id = ?3, message = ?4 WHERE id = ?1");
  update.bind(id, state, campaign_of(campaign_id), message).run();
  if (db_.changes() == 0) {
    throw std::runtime_error(db_.file().string() + ": no queue entry " + std::to_string(id));
  }
  transaction.commit();
}

bool Queue::take(std::int64_t id, QueueState from, QueueState to, std::int64_t campaign_id,
                 const std::string& message) {
  store::Transaction transaction(db_, store::Transaction::Kind::write);
  // The state is checked by the write itself, not read before it: the other connection may
  // move the entry in between.
  store::Statement update(db_,
                          "UPDATE queue SET state = ?3, campaign_id = ?4, message = ?5 "
                          "WHERE id = ?1 AND state = ?2");
  update.bind(id, from, to, campaign_of(campaign_id), message).run();
  const bool moved = db_.changes() != 0;
  transaction.commit();
  return moved;
}

}  // namespace bench::daemon
