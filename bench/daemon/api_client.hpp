#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace bench::daemon {

/// Where a benchd listens: its Unix socket, or HOST:PORT over TCP (with the token it wants).
struct DaemonAddress {
  std::string socket;
  std::string tcp;  ///< "HOST:PORT"; when set, used instead of the socket
  std::string token;
};

/// Sends one request to the daemon and returns its reply (any "ok"). \throws std::runtime_error
/// naming the address when it cannot connect or the connection ends before the reply.
nlohmann::json call_daemon(const DaemonAddress& to, nlohmann::json request);

}  // namespace bench::daemon
