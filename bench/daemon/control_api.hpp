#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include <asio/io_context.hpp>
#include <asio/thread_pool.hpp>
#include <nlohmann/json.hpp>

#include "bench/daemon/campaign_worker.hpp"
#include "bench/daemon/daemon_config.hpp"
#include "bench/daemon/queue.hpp"
#include "devices/config/bench_config.hpp"
#include "procedures/campaign.hpp"
#include "procedures/store.hpp"

namespace bench::daemon {

/// The control API's calls (docs/daemon.md), transport aside: one request line of JSON in, one
/// reply out. {"call": "submit" | "list" | "status" | "pause" | "resume" | "abort" | "results" |
/// "cancel", ...} gives {"ok": true, ...} or {"ok": false, "error": "..."}. A request that is
/// malformed, unknown, too long or without the token (over TCP) changes nothing.
///
/// A submission's campaign is validated on a thread of its own, so that a large or slow one
/// never holds up the other calls; everything else, the store included, is the event loop's.
class ControlApi {
 public:
  /// Where a reply goes: called once, on the event loop's thread.
  using Reply = std::function<void(std::string)>;

  /// Opens its own connection to the daemon's store (call from the thread that serves it).
  /// \param io  the event loop the calls are served on
  ControlApi(asio::io_context& io, const DaemonConfig& config,
             const devices::config::BenchConfig& bench, CampaignWorker& worker);
  /// Waits for a submission being validated.
  ~ControlApi();
  ControlApi(const ControlApi&) = delete;
  ControlApi& operator=(const ControlApi&) = delete;

  /// Answers one request, now or (a submission) once it is validated. \param over_tcp  it came
  /// over TCP: it must carry the configured token. Never throws: every fault is an error reply.
  void handle(std::string_view request, bool over_tcp, Reply reply);
  /// The reply to a request line longer than the config's max_request_bytes (`bytes` long, or
  /// longer: what was read of it); the refusal is logged as any other.
  std::string too_long(std::size_t bytes, bool over_tcp);
  /// A refusal: {"ok": false, "error": why}.
  static std::string error_reply(const std::string& why);

 private:
  nlohmann::json answer(const std::string& call, const nlohmann::json& request);
  /// Validates the submitted texts of `file` on the validator's thread, then queues it; for a
  /// dry run (`dry_run`: the coefficient kinds the store holds for the bench's IMU) answers its
  /// plan instead and queues nothing.
  void submit(const std::filesystem::path& file, procedures::SourceTexts texts,
              std::optional<std::set<procedures::CoefficientKind>> dry_run, std::size_t bytes,
              bool over_tcp, Reply reply);
  /// Logs a refused request: its size, where it came from and `reason`, never its bytes; at
  /// most refusals_logged_per_window lines a minute, the rest counted in the next line.
  void log_refusal(std::size_t bytes, bool over_tcp, const std::string& reason);
  nlohmann::json enqueue(const std::string& file, const std::string& name, const std::string& text);
  nlohmann::json list() const;
  nlohmann::json results(const nlohmann::json& request) const;
  /// Takes a queued entry out of the queue (finished, never started).
  nlohmann::json cancel(const nlohmann::json& request);

  asio::io_context& io_;
  const DaemonConfig& config_;
  procedures::BenchSetup bench_;  // what campaigns are checked against
  CampaignWorker& worker_;
  procedures::Store store_;
  Queue queue_{store_};
  // The refusals logged in the current minute, those only counted, and when it began.
  std::size_t refusals_logged_ = 0;
  std::size_t refusals_unlogged_ = 0;
  std::chrono::steady_clock::time_point refusal_window_start_{};
  /// Validates submissions one at a time (queued behind each other: each connection has at
  /// most one request in hand, so the queue is bounded by max_connections). Last: joined first.
  asio::thread_pool validator_{1};
};

/// Whether two tokens are equal, in time that does not depend on where they differ.
bool same_token(std::string_view a, std::string_view b) noexcept;

}  // namespace bench::daemon
