#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include <nlohmann/json.hpp>

#include "bench/web/web_config.hpp"

namespace bench::web {

/// `text` with each absolute path (a '/' that starts a word, up to a blank, a quote, a colon or a
/// closing bracket) replaced by its last name: what the console relays of a daemon's text
/// (refusals, messages, errors) says what failed without the server's folders.
std::string without_paths(std::string_view text);
/// Every string in `value` (at any depth) through without_paths().
void without_paths(nlohmann::json& value);

/// Watches one daemon for every page that shows it: one thread reads its status every poll_s
/// (and its queue, and the running campaign's trials when they change), keeps the plots'
/// history, and wakes the pages' event streams. However many browsers look, the daemon sees one
/// client. A daemon that does not answer is retried at every poll and shown unreachable since
/// the first failure.
class BenchMonitor {
 public:
  /// What one page has been sent so far: the next update holds only what is new to it.
  struct Cursor {
    std::uint64_t queue_version = 0;
    std::uint64_t trials_version = 0;
    std::uint64_t temperature_seq = 0;  ///< the last temperature point sent
    std::uint64_t window_seq = 0;       ///< the last accelerometer point sent
    std::string window;                 ///< the window those points belong to
  };

  /// Starts watching (the thread starts at once).
  BenchMonitor(BenchLink link, const WebConfig& config);
  /// Stops watching and waits for the thread.
  ~BenchMonitor();
  BenchMonitor(const BenchMonitor&) = delete;
  BenchMonitor& operator=(const BenchMonitor&) = delete;

  const BenchLink& link() const noexcept { return link_; }

  /// Stops polling and wakes every stream waiting on this bench: wait_for() returns false from
  /// now on. The monitor stays usable (its last state) until it is destroyed.
  void stop();

  /// The page's next update (docs/web-console.md "Events"): the bench's reachability and
  /// status always; its queue and trials when they changed since `cursor`; the plot points
  /// after it. Moves `cursor` on.
  nlohmann::json update(Cursor& cursor) const;
  /// The number of polls so far: it grows with every new status.
  std::uint64_t version() const;
  /// Waits until version() passes `seen`, `timeout` passes, or the monitor stops. \return
  /// whether it passed.
  bool wait_for(std::uint64_t seen, std::chrono::milliseconds timeout) const;

  /// A call to the daemon on the caller's thread (control, history). \throws std::runtime_error
  /// when the daemon cannot be reached or does not answer within `timeout`.
  nlohmann::json call(const nlohmann::json& request, std::chrono::milliseconds timeout) const;

 private:
  struct TemperaturePoint {
    std::uint64_t seq;
    double wall_ms;  ///< Unix time [ms]
    nlohmann::json air_c, set_point_c, imu_c;
  };
  struct WindowPoint {
    std::uint64_t seq;
    double bench_s;
    nlohmann::json error_mg;  ///< [x, y, z]
  };

  void run();
  void poll();
  void take_status(nlohmann::json status, double wall_ms);
  void refresh_trials(const nlohmann::json& status);

  const BenchLink link_;
  const std::chrono::milliseconds poll_period_;
  const double temperature_period_ms_;
  const std::size_t temperature_points_;
  const double history_ms_;  ///< the temperature plot's span [ms]

  mutable std::mutex mutex_;  // everything below
  mutable std::condition_variable changed_;
  bool stopping_ = false;
  std::uint64_t version_ = 0;
  bool reachable_ = false;
  std::string unreachable_why_ = "not yet asked";
  double unreachable_since_ms_ = 0.0;
  nlohmann::json status_ = nlohmann::json::object();
  nlohmann::json queue_ = nlohmann::json::array();
  std::uint64_t queue_version_ = 0;
  nlohmann::json trials_ = nlohmann::json::object();  ///< the last campaign's heading errors
  std::uint64_t trials_version_ = 0;
  std::string trials_key_;  // campaign and units done when trials_ was read
  std::deque<TemperaturePoint> temperatures_;
  double last_temperature_ms_ = 0.0;
  double last_temperature_bench_s_ = 0.0;
  std::deque<WindowPoint> window_points_;
  std::string window_;  ///< "campaign/step/trial" of the window being recorded
  std::uint64_t seq_ = 0;
  double last_queue_ms_ = 0.0;

  std::thread thread_;
};

}  // namespace bench::web
