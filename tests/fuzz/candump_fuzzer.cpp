// The candump log reader (devices::can::read_candump), through a file as recordings are read.
// A bad log must be refused with InputError; every frame it accepts must read back the same
// from its own notation (format_frame, the writer's), as canplayer and python-can rely on.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "devices/can/candump_log.hpp"
#include "devices/input_error.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = fuzz::input_file("log.candump", data, size);
  try {
    for (const devices::can::Frame& f : devices::can::read_candump(file)) {
      devices::can::Frame again;
      std::string reason;
      const std::string line = "(0.000000) can0 " + devices::can::format_frame(f);
      if (!devices::can::parse_candump_line(line, again, reason)) __builtin_trap();
      if (again.fd != f.fd || again.raw.can_id != f.raw.can_id || again.raw.len != f.raw.len ||
          (f.fd && again.raw.flags != f.raw.flags) ||
          std::memcmp(again.raw.data, f.raw.data, f.raw.len) != 0) {
        __builtin_trap();
      }
    }
  } catch (const devices::InputError& e) {
    // The expected refusal of a bad log, which must be fit to print.
    if (!fuzz::fit_to_print(e.location(), e.reason())) __builtin_trap();
  }
  return 0;
}
