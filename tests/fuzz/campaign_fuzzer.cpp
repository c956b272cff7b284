// The campaign loader from texts (procedures::load_campaign with SourceTexts, as benchd loads a
// submitted campaign), validated against the simulated bench (configs/bench.sim.yaml): every
// byte string as a campaign in configs/campaigns/, beside the texts of the shipped campaigns,
// which it may include or name as calibrations. A bad campaign must be refused with InputError.
#include <cstddef>
#include <cstdint>

#include "bench/bench_setup.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "procedures/campaign.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

struct Shipped {
  procedures::BenchSetup bench = bench::bench_setup(
      devices::config::load_bench_config(fuzz::source_dir() / "configs/bench.sim.yaml"));
  // paper-all.yaml names the other campaigns: their texts, read once.
  procedures::SourceTexts texts =
      procedures::read_campaign_files(fuzz::source_dir() / "configs/campaigns/paper-all.yaml");
  std::filesystem::path file = fuzz::source_dir() / "configs/campaigns/fuzz.yaml";
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Shipped shipped;
  shipped.texts[shipped.file.string()] = fuzz::text_of(data, size);
  try {
    procedures::load_campaign(shipped.file, shipped.bench, shipped.texts);
  } catch (const devices::InputError&) {
    // The expected refusal of a bad campaign.
  }
  return 0;
}
