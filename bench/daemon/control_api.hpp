#pragma once

#include <map>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "bench/daemon/campaign_worker.hpp"
#include "bench/daemon/daemon_config.hpp"
#include "devices/config/bench_config.hpp"
#include "procedures/store.hpp"

namespace bench::daemon {

/// The control API's calls (docs/daemon.md), transport aside: one request line of JSON in, one
/// reply out. {"call": "submit" | "list" | "status" | "pause" | "resume" | "abort" | "results",
/// ...} gives {"ok": true, ...} or {"ok": false, "error": "..."}. A request that is malformed,
/// unknown, too long or without the token (where one is needed) changes nothing.
class ControlApi {
 public:
  /// Opens its own connection to the daemon's store (call from the thread that serves it).
  ControlApi(const DaemonConfig& config, const devices::config::BenchConfig& bench,
             CampaignWorker& worker);

  /// Answers one request. \param over_tcp  it came over TCP: it must carry the configured
  /// token, if there is one. Never throws: every fault is an error reply.
  std::string handle(std::string_view request, bool over_tcp);
  /// The reply to a request line longer than the config's max_request_bytes.
  std::string too_long() const;

 private:
  nlohmann::json answer(const nlohmann::json& request);
  nlohmann::json submit(const nlohmann::json& request);
  nlohmann::json list() const;
  nlohmann::json results(const nlohmann::json& request) const;

  const DaemonConfig& config_;
  const devices::config::BenchConfig& bench_;
  CampaignWorker& worker_;
  procedures::Store store_;
};

/// Whether two tokens are equal, in time that does not depend on where they differ.
bool same_token(std::string_view a, std::string_view b) noexcept;

}  // namespace bench::daemon
