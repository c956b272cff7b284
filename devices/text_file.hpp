#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

/// Reading a config-like text file (a bench config, a device profile, a campaign, its includes,
/// a coefficients file, the daemon's config) in one place, with the same limits everywhere.
namespace devices {

/// The most one config-like file may hold [bytes]. The largest file the project ships is under
/// 2 KiB; a megabyte is far beyond any hand-written config and small enough to hold in memory.
constexpr std::size_t max_text_file_bytes = std::size_t{1} << 20;

/// What a file of stat()'s `mode` is when it is not a regular file, for a refusal: "a
/// directory", "a FIFO (named pipe)", "a character device", "a block device", "a socket".
const char* file_kind(unsigned int mode) noexcept;

/// The whole text of `file`, read without blocking on what is not a regular file.
///
/// Refuses at once, naming the path and what it is, anything but a regular file (a FIFO, a
/// device such as /dev/zero, a directory, a socket), and a file longer than `max_bytes` (also
/// one that grows past it while it is read, as /proc files report no size).
/// \throws InputError(file, "", reason); the reason never holds any of the file's content.
std::string read_text_file(const std::filesystem::path& file,
                           std::size_t max_bytes = max_text_file_bytes);

}  // namespace devices
