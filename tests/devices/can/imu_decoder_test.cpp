#include "devices/can/imu_decoder.hpp"

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "devices/sim/frame_faults.hpp"

namespace {

using devices::can::DecodedSample;
using devices::can::Frame;
using devices::can::ImuDecoder;
using devices::can::ImuFraming;
using devices::can::RawImuSample;
namespace lsb = devices::can::imu_lsb;

constexpr double rate_hz = 200.0;

RawImuSample random_sample(std::mt19937_64& rng, std::uint32_t counter) {
  // The whole signed 28-bit range of every increment, and the whole temperature range.
  std::uniform_int_distribution<std::int32_t> field(-(1 << 27), (1 << 27) - 1);
  std::uniform_int_distribution<int> temp(-32768, 32767);
  RawImuSample s;
  s.counter = counter % devices::can::counter_modulus;
  for (auto& v : s.dtheta)
    v = field(rng);
  for (auto& v : s.dv)
    v = field(rng);
  s.temp = static_cast<std::int16_t>(temp(rng));
  s.status = devices::can::imu_status::powered_up | devices::can::imu_status::bit_passed;
  return s;
}

std::vector<DecodedSample> decode_all(ImuDecoder& decoder, const std::vector<Frame>& frames) {
  std::vector<DecodedSample> out;
  for (const Frame& f : frames) {
    if (auto s = decoder.feed(f)) out.push_back(*s);
  }
  return out;
}

// CRC-16/CCITT-FALSE bit by bit, as its definition reads: polynomial 0x1021, register 0xFFFF,
// no reflection, nothing xored out.
std::uint16_t crc16_ccitt_false(const std::uint8_t* bytes, std::size_t n) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (bytes[i] << 8));
    for (int b = 0; b < 8; ++b)
      crc = static_cast<std::uint16_t>((crc & 0x8000) != 0 ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

TEST(SampleCrc, IsCrc16CcittFalseOfTheBlocksFirstThirtyBytes) {
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  ASSERT_EQ(crc16_ccitt_false(check, sizeof check), 0x29B1);  // the catalogue's check value
  std::mt19937_64 rng(3);
  std::array<std::uint8_t, devices::can::sample_bytes> block{};
  for (int k = 0; k < 100'000; ++k) {
    for (auto& b : block)
      b = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(devices::can::sample_crc(block.data()), crc16_ccitt_false(block.data(), 30)) << k;
  }
  block.fill(0x00);
  EXPECT_EQ(devices::can::sample_crc(block.data()), crc16_ccitt_false(block.data(), 30));
  block.fill(0xFF);
  EXPECT_EQ(devices::can::sample_crc(block.data()), crc16_ccitt_false(block.data(), 30));
}

class Framings : public ::testing::TestWithParam<bool> {
 protected:
  ImuFraming framing() const {
    ImuFraming f;
    f.fd = GetParam();
    return f;
  }
};

TEST_P(Framings, RoundTripsEveryFieldAtFullResolution) {
  std::mt19937_64 rng(11);
  std::vector<RawImuSample> sent;
  std::vector<Frame> frames;
  for (std::uint32_t k = 1; k <= 5000; ++k) {
    sent.push_back(random_sample(rng, k));
    const auto encoded = devices::can::encode(sent.back(), framing());
    frames.insert(frames.end(), encoded.frames.begin(), encoded.frames.begin() + encoded.count);
  }
  ImuDecoder decoder(framing(), rate_hz);
  const auto got = decode_all(decoder, frames);
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    // Exact: the physical value is the integer times its LSB, the same product both ways.
    for (int k = 0; k < 3; ++k) {
      const auto j = static_cast<std::size_t>(k);
      ASSERT_EQ(got[i].sample.dtheta(k), sent[i].dtheta[j] * lsb::dtheta_rad);
      ASSERT_EQ(got[i].sample.dv(k), sent[i].dv[j] * lsb::dv_mps);
    }
    ASSERT_EQ(got[i].sample.temp_c, sent[i].temp * lsb::temp_c);
    ASSERT_EQ(got[i].status, sent[i].status);
    ASSERT_EQ(got[i].counter, i + 1);
    ASSERT_DOUBLE_EQ(got[i].sample.t_s, static_cast<double>(i + 1) / rate_hz);
  }
  EXPECT_EQ(decoder.counts().samples, sent.size());
  EXPECT_EQ(decoder.counts().lost_samples, 0u);
  EXPECT_EQ(decoder.counts().frames, frames.size());
}

TEST_P(Framings, UnwrapsTheTwentyFourBitCounter) {
  std::mt19937_64 rng(3);
  ImuDecoder decoder(framing(), rate_hz);
  const std::uint32_t first = devices::can::counter_modulus - 3;
  std::uint64_t expected = first;
  for (std::uint32_t k = first; k < first + 8; ++k, ++expected) {
    const auto e = devices::can::encode(random_sample(rng, k), framing());
    std::optional<DecodedSample> got;
    for (int i = 0; i < e.count; ++i)
      got = decoder.feed(e.frames[static_cast<std::size_t>(i)]);
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->counter, expected);
  }
}

TEST_P(Framings, CountsEveryInjectedFaultExactly) {
  // 20,000 samples with 2 % of each fault kind, then 10 clean samples so that the last fault's
  // consequence (an eviction, a gap) is seen by a later sample.
  struct Case {
    const char* name;
    devices::sim::FrameFaultRates rates;
  };
  const Case cases[] = {{"drop", {0.02, 0, 0, 0}},
                        {"flip", {0, 0.02, 0, 0}},
                        {"duplicate", {0, 0, 0.02, 0}},
                        {"reorder", {0, 0, 0, 0.02}},
                        {"all", {0.02, 0.02, 0.02, 0.02}}};
  for (const Case& c : cases) {
    std::mt19937_64 rng(5);
    devices::sim::FrameFaultInjector injector(c.rates, 99);
    std::vector<Frame> bus;
    constexpr std::uint32_t total = 20010;
    for (std::uint32_t k = 1; k <= total; ++k) {
      if (k == total - 9) injector.set_rates({});
      injector.apply(devices::can::encode(random_sample(rng, k), framing()), bus);
    }
    ImuDecoder decoder(framing(), rate_hz);
    decode_all(decoder, bus);
    const auto& in = injector.injected();
    const auto& n = decoder.counts();
    SCOPED_TRACE(c.name);
    EXPECT_GT(in.dropped + in.flipped + in.duplicated + in.reordered, 300u);
    EXPECT_EQ(n.crc_errors, in.flipped);
    EXPECT_EQ(n.duplicates, in.duplicated);
    EXPECT_EQ(n.out_of_order, in.reordered);
    if (GetParam()) {
      // FD: a dropped frame is a lost sample; a reordered one arrives after its successor, which
      // leaves a gap (lost) and then is refused as late (out of order).
      EXPECT_EQ(n.incomplete_samples, 0u);
      EXPECT_EQ(n.lost_samples, in.dropped + in.flipped + in.reordered);
    } else {
      EXPECT_EQ(n.incomplete_samples, in.dropped);
      EXPECT_EQ(n.lost_samples, in.dropped + in.flipped);
    }
    EXPECT_EQ(n.samples + n.lost_samples, total);
    EXPECT_EQ(n.malformed_frames, 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(ClassicAndFd, Framings, ::testing::Values(false, true),
                         [](const auto& p) { return p.param ? "Fd" : "Classic"; });

TEST(ImuDecoder, CountsForeignAndMalformedFramesWithoutShiftingASample) {
  ImuDecoder decoder(ImuFraming{}, rate_hz);
  std::mt19937_64 rng(1);
  auto e = devices::can::encode(random_sample(rng, 1), ImuFraming{});
  Frame foreign;
  foreign.raw.can_id = 0x321;
  foreign.raw.len = 8;
  Frame short_frame = e.frames[1];
  short_frame.raw.len = 7;
  Frame fd_at_classic_id = e.frames[2];
  fd_at_classic_id.fd = true;
  EXPECT_FALSE(decoder.feed(foreign));
  EXPECT_FALSE(decoder.feed(short_frame));
  EXPECT_FALSE(decoder.feed(fd_at_classic_id));
  for (int i = 0; i < 3; ++i)
    EXPECT_FALSE(decoder.feed(e.frames[static_cast<std::size_t>(i)]));
  EXPECT_TRUE(decoder.feed(e.frames[3]));
  EXPECT_EQ(decoder.counts().unknown_ids, 1u);
  EXPECT_EQ(decoder.counts().malformed_frames, 2u);
  EXPECT_EQ(decoder.counts().samples, 1u);
}

TEST(ImuDecoder, RestartsItsCounterAtPowerOn) {
  ImuDecoder decoder(ImuFraming{}, rate_hz);
  std::mt19937_64 rng(1);
  auto feed_sample = [&](std::uint32_t counter) {
    const auto e = devices::can::encode(random_sample(rng, counter), ImuFraming{});
    std::optional<DecodedSample> got;
    for (int i = 0; i < e.count; ++i)
      got = decoder.feed(e.frames[static_cast<std::size_t>(i)]);
    return got;
  };
  ASSERT_TRUE(feed_sample(500));
  EXPECT_FALSE(feed_sample(1));  // a counter that went back without a restart: refused
  EXPECT_EQ(decoder.counts().out_of_order, 1u);
  decoder.restart();
  const auto after = feed_sample(1);
  ASSERT_TRUE(after);
  EXPECT_EQ(after->counter, 1u);
}

TEST(IncrementQuantizer, CarriesTheRoundingSoThatSumsStayWithinOneLsb) {
  devices::can::IncrementQuantizer q;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> tiny(3.3e-11, 1e-11);  // well below one LSB per sample
  double true_sum = 0.0;
  std::int64_t sent_sum = 0;
  for (std::uint32_t k = 1; k <= 100000; ++k) {
    alignment::ImuSample s;
    s.dtheta.x() = tiny(rng);
    true_sum += s.dtheta.x();
    sent_sum += q.next(s, k, 0).dtheta[0];
  }
  EXPECT_NEAR(static_cast<double>(sent_sum) * lsb::dtheta_rad, true_sum, lsb::dtheta_rad);
}

}  // namespace
