// The results CSV reader (reports::read_results_csv, `bench report --csv`), through a file as
// the command reads it. A bad file must be refused with InputError.
#include <cstddef>
#include <cstdint>

#include "devices/input_error.hpp"
#include "reports/results_csv.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path file = fuzz::input_file("results.csv", data, size);
  try {
    reports::read_results_csv(file);
  } catch (const devices::InputError& e) {
    // The expected refusal of a bad file, which must be fit to print.
    if (!fuzz::fit_to_print(e.location(), e.reason())) __builtin_trap();
  }
  return 0;
}
