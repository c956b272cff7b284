#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

#include "bench/web/web_config.hpp"

namespace bench::web {

/// The console's tokens when its config gives none: kept in a file that only its owner and the
/// daemons' group may read, made with new random tokens on the first start and read again at
/// every later one (docs/web-console.md "Access").
///
/// The file is YAML with the config's keys (`viewer_token`, `operator_token`). It is made with
/// O_EXCL, mode 0640 with the group of the daemons' sockets when that group is known (and the
/// console's user is in it), 0600 otherwise. An existing file is used only when it is a regular
/// file (not a symbolic link), owned by the console's user, and neither writable by its group
/// nor readable or writable by others: the file must give no account more than benchd's socket
/// gives it.
struct TokenFile {
  std::filesystem::path file;
  bool created = false;  ///< made by this start (its tokens are new)
};

/// The group that may read the tokens: the one group of the benches' Unix sockets, or none when
/// a bench is reached over TCP (its token is not the group's to use), a socket is not there (no
/// daemon yet) or not writable by its group, or the sockets' groups differ.
std::optional<gid_t> socket_group(const std::vector<BenchLink>& benches);

/// Fills the config's tokens from its token file (config.token_file, or default_token_file()),
/// making the file first when there is none. \throws std::runtime_error naming the file and what
/// is wrong with it (a symbolic link, not a regular file, not the user's, readable by others), or
/// why it could not be made; devices::InputError for a file whose tokens are bad.
TokenFile load_token_file(WebConfig& config, std::optional<gid_t> group);

}  // namespace bench::web
