// What the libFuzzer harnesses share: the source tree's configs, a scratch folder of this
// process, and the rule that decides what is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include <unistd.h>

#include "tests/text.hpp"

namespace fuzz {

/// The source tree (configs/, tests/): the harnesses read its bench config and profiles.
inline std::filesystem::path source_dir() {
  return BENCH_SOURCE_DIR;
}

/// The fuzzer's bytes as text.
inline std::string text_of(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// A folder of this process, made once and removed at exit: in /dev/shm where there is one,
/// since the readers of files take a path and every input is written there first.
inline const std::filesystem::path& scratch_dir() {
  struct Dir {
    std::filesystem::path path;
    Dir() {
      const std::filesystem::path shm = "/dev/shm";
      const std::filesystem::path base =
          std::filesystem::is_directory(shm) ? shm : std::filesystem::temp_directory_path();
      path = base / ("bench-fuzz-" + std::to_string(::getpid()));
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

/// Writes the input to `name` in the scratch folder (replacing it) and returns its path.
inline std::filesystem::path input_file(std::string_view name, const std::uint8_t* data,
                                        std::size_t size) {
  const std::filesystem::path file = scratch_dir() / name;
  test_text::write_text(file, text_of(data, size));
  return file;
}

/// The most a refusal of a file says beside the file's name [bytes]: its reasons quote at most a
/// short excerpt of a field (devices::quoted_excerpt), never a line of the file.
inline constexpr std::size_t max_refusal_bytes = 400;

/// Whether a reader's refusal is what the operator may be shown: one line of bounded length
/// with no control character (C0, DEL), whatever bytes the file held.
inline bool fit_to_print(const std::string& location, const std::string& reason) {
  if (location.size() + reason.size() > max_refusal_bytes) return false;
  for (const std::string* text : {&location, &reason}) {
    for (const char c : *text) {
      const auto byte = static_cast<unsigned char>(c);
      if (byte < 0x20 || byte == 0x7F) return false;
    }
  }
  return true;
}

}  // namespace fuzz
