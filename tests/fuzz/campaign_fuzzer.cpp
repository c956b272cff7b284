// The campaign loader (procedures::parse_campaign, which load_campaign calls with a file's
// text), validated against the simulated bench (configs/bench.sim.yaml): every byte string as a
// campaign in configs/campaigns/, so that includes and calibrations find the shipped campaigns.
// A bad campaign must be refused with InputError.
#include <cstddef>
#include <cstdint>

#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "procedures/campaign.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const devices::config::BenchConfig bench =
      devices::config::load_bench_config(fuzz::source_dir() / "configs/bench.sim.yaml");
  static const std::filesystem::path file = fuzz::source_dir() / "configs/campaigns/fuzz.yaml";
  try {
    procedures::parse_campaign(fuzz::text_of(data, size), file, bench);
  } catch (const devices::InputError&) {
    // The expected refusal of a bad campaign.
  }
  return 0;
}
