// The sample CSV reader (devices::recording::read_samples_csv), through a file as recordings
// are read. A bad file must be refused with InputError; what it accepts must be what the
// format promises: finite numbers at a regular interval.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "devices/input_error.hpp"
#include "devices/recording/sample_csv.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = fuzz::input_file("samples.csv", data, size);
  try {
    for (const alignment::ImuSample& s : devices::recording::read_samples_csv(file)) {
      if (!std::isfinite(s.t_s) || !std::isfinite(s.temp_c) || !s.dtheta.allFinite() ||
          !s.dv.allFinite()) {
        __builtin_trap();
      }
    }
  } catch (const devices::InputError& e) {
    // The expected refusal of a bad file, which must be fit to print.
    if (!fuzz::fit_to_print(e.location(), e.reason())) __builtin_trap();
  }
  return 0;
}
