#include "devices/can/imu_log.hpp"

#include <cmath>

#include "devices/can/candump_log.hpp"
#include "devices/can/imu_decoder.hpp"
#include "devices/can/imu_protocol.hpp"

namespace devices::can {

ImuLog read_imu_log(const std::filesystem::path& file, const ImuFraming& framing, double rate_hz) {
  ImuLog log;
  log.counts = read_imu_log(file, framing, rate_hz,
                            [&](const alignment::ImuSample& s) { log.samples.push_back(s); });
  return log;
}

DecodeCounts read_imu_log(const std::filesystem::path& file, const ImuFraming& framing,
                          double rate_hz,
                          const std::function<void(const alignment::ImuSample&)>& on_sample) {
  ImuDecoder decoder(framing, rate_hz);
  read_candump(file, [&](const Frame& f) {
    if (auto s = decoder.feed(f)) on_sample(s->sample);
  });
  return decoder.counts();
}

void write_imu_log(const std::filesystem::path& file, std::span<const alignment::ImuSample> samples,
                   const ImuFraming& framing, double rate_hz) {
  CandumpWriter writer(file);
  IncrementQuantizer quantizer;
  const std::uint8_t status = imu_status::powered_up | imu_status::bit_passed;
  for (const alignment::ImuSample& s : samples) {
    const auto counter = static_cast<std::uint32_t>(std::llround(s.t_s * rate_hz));
    const SampleFrames e = encode(quantizer.next(s, counter, status), framing);
    for (int i = 0; i < e.count; ++i) {
      Frame f = e.frames[static_cast<std::size_t>(i)];
      f.timestamp_ns = std::llround(s.t_s * 1e9);
      writer.write(f);
    }
  }
  writer.finish();
}

}  // namespace devices::can
