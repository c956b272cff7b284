// The campaign loader from texts (procedures::load_campaign with SourceTexts, as benchd loads a
// submitted campaign), validated against the simulated bench (configs/bench.sim.yaml): every
// byte string as a campaign in configs/campaigns/, beside the texts of the shipped campaigns,
// which it may include or name as calibrations. A bad campaign must be refused with InputError.
//
// An input may carry more files of its own: from each line `#file NAME` on, the text is the
// file configs/campaigns/NAME (the lines before are the campaign's), so that chains and webs of
// includes and calibrations can be fuzzed.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "bench/bench_setup.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "procedures/campaign.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

namespace fs = std::filesystem;

struct Shipped {
  procedures::BenchSetup bench = bench::bench_setup(
      devices::config::load_bench_config(fuzz::source_dir() / "configs/bench.sim.yaml"));
  // paper-all.yaml names the other campaigns: their texts, read once.
  procedures::SourceTexts texts =
      procedures::read_campaign_files(fuzz::source_dir() / "configs/campaigns/paper-all.yaml");
  fs::path dir = fuzz::source_dir() / "configs/campaigns";
  fs::path file = dir / "fuzz.yaml";
};

// The shipped texts with the input's files: the campaign first, then each `#file NAME` part.
procedures::SourceTexts texts_of(const Shipped& shipped, std::string_view input) {
  procedures::SourceTexts texts = shipped.texts;
  constexpr std::string_view marker = "#file ";
  fs::path file = shipped.file;
  for (;;) {
    const std::size_t next =
        input.starts_with(marker) ? 0 : input.find(std::string("\n") += marker);
    texts[file.string()] = std::string(input.substr(0, next));
    if (next == std::string_view::npos) break;
    input.remove_prefix(next + (next == 0 ? 0 : 1) + marker.size());
    const std::size_t end = input.find('\n');
    file = (shipped.dir / input.substr(0, end)).lexically_normal();
    input.remove_prefix(end == std::string_view::npos ? input.size() : end + 1);
  }
  return texts;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Shipped shipped;
  const std::string input = fuzz::text_of(data, size);
  try {
    procedures::load_campaign(shipped.file, shipped.bench, texts_of(shipped, input));
  } catch (const devices::InputError&) {
    // The expected refusal of a bad campaign.
  }
  return 0;
}
