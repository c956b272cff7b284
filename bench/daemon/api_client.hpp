#pragma once

#include <chrono>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace bench::daemon {

/// Where a benchd listens: its Unix socket, or HOST:PORT over TCP (with the token it wants).
struct DaemonAddress {
  std::string socket;
  std::string tcp;  ///< "HOST:PORT"; when set, used instead of the socket
  std::string token;
};

/// How long a call waits for its reply by default: benchd answers every call on its event loop
/// (a submission after its validation, bounded to a few seconds), so a minute means it is stuck.
inline constexpr std::chrono::milliseconds default_call_timeout{60000};

/// Sends one request to the daemon and returns its reply (any "ok"). \throws std::runtime_error
/// naming the address when it cannot connect, the connection ends before the reply, or no reply
/// came within `timeout` (a daemon that is stopped or hung).
nlohmann::json call_daemon(const DaemonAddress& to, nlohmann::json request,
                           std::chrono::milliseconds timeout = default_call_timeout);

/// The submit request of the campaign `file` (absolute): its path and the texts of every file it
/// reads, read here with the caller's own rights (procedures::read_campaign_files, docs/daemon.md
/// "submit"). \throws devices::InputError naming the file that cannot be read.
nlohmann::json submit_request(const std::filesystem::path& file);

/// "the Unix socket PATH" or "tcp HOST:PORT": how messages name a daemon.
std::string describe(const DaemonAddress& address);

}  // namespace bench::daemon
