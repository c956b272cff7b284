// The bench config loader (devices::config::parse_bench_config, which load_bench_config calls
// with a file's text): every byte string as a bench config in configs/, so that its profiles
// are the shipped ones (configs/devices/). A bad config must be refused with InputError.
#include <cstddef>
#include <cstdint>

#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file = fuzz::source_dir() / "configs/fuzz-bench.yaml";
  try {
    devices::config::parse_bench_config(file, fuzz::text_of(data, size));
  } catch (const devices::InputError&) {
    // The expected refusal of a bad config.
  }
  return 0;
}
