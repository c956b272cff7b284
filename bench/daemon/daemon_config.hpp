#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "procedures/runner.hpp"

/// The bench daemon `benchd`: its config, its services and its control API (docs/daemon.md).
namespace bench::daemon {

/// The optional TCP listener of the control API (benchd config `tcp`).
struct TcpConfig {
  std::string address = "127.0.0.1";
  std::uint16_t port = 0;  ///< 0: a free port (printed at start)
  std::string token;       ///< every request must carry it; required off loopback
};

/// The daemon's log (benchd config `log`): the console and a rotating file.
struct LogConfig {
  std::filesystem::path file;        ///< default DATA_DIR/benchd.log
  std::size_t max_bytes = 10 << 20;  ///< a file is rotated at this size
  std::size_t files = 5;             ///< rotated files kept
};

/// A benchd config (docs/daemon.md), paths resolved against the config file's folder.
struct DaemonConfig {
  std::filesystem::path file;
  std::filesystem::path bench;     ///< the bench config
  std::filesystem::path data_dir;  ///< bench.sqlite, recordings/, reports/
  std::filesystem::path socket;    ///< the Unix socket of the control API (mode 0660)
  std::optional<TcpConfig> tcp;
  LogConfig log;
  /// A bench served by `bench devsim --time-scale K` runs on a clock K times faster; 0: real time
  /// (hardware, or an in-process simulation, which has its own clock).
  double time_scale = 0.0;
  procedures::SuspendPolicy suspend;  ///< enabled
  std::string notify;                 ///< shell command run at every campaign's end; empty: none
  /// A longer request line is refused; it holds a submitted campaign's texts (at most
  /// procedures::max_campaign_bytes, a little longer as JSON).
  std::size_t max_request_bytes = std::size_t{4} << 20;
};

/// Loads and validates a benchd config. \throws devices::InputError naming file:line:key, also
/// for a TCP listener off loopback without a token.
DaemonConfig load_daemon_config(const std::filesystem::path& file);

/// Whether `address` is a loopback address (127.0.0.0/8, ::1, "localhost").
bool is_loopback(const std::string& address);

}  // namespace bench::daemon
