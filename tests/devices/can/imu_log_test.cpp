#include "devices/can/imu_log.hpp"

#include <filesystem>

#include <gtest/gtest.h>

#include "alignment/fine_alignment.hpp"
#include "devices/can/imu_protocol.hpp"
#include "tests/alignment/simulated_recording.hpp"

namespace {

TEST(ImuLog, ADecodedRecordingAlignsToTheHeadingOfTheSamplesItCameFrom) {
  const alignment::Site site{bench_test::paper_latitude, 0.0};
  devices::sim::ImuModel imu(devices::sim::ImuErrorModel{}, site, 200.0, 21, 20.0);
  imu.set_power(true);
  const auto samples = bench_test::record_at_rest(imu, {123.4 * alignment::deg, 1.0, -2.0}, 300.0);
  const auto direct = alignment::align(samples, site);
  ASSERT_EQ(direct.status, alignment::Status::ok);
  for (const bool fd : {false, true}) {
    const auto file = std::filesystem::path(::testing::TempDir()) / (fd ? "fd.log" : "classic.log");
    devices::can::ImuFraming framing;
    framing.fd = fd;
    devices::can::write_imu_log(file, samples, framing, 200.0);
    const auto log = devices::can::read_imu_log(file, framing, 200.0);
    std::filesystem::remove(file);
    ASSERT_EQ(log.samples.size(), samples.size());
    EXPECT_EQ(log.counts.lost_samples, 0u);
    EXPECT_DOUBLE_EQ(log.samples.back().t_s, samples.back().t_s);
    const auto decoded = alignment::align(log.samples, site);
    ASSERT_EQ(decoded.status, alignment::Status::ok);
    // The only difference is the quantisation, 2e-10 rad and 4e-9 m/s per sample with the
    // rounding carried: the summed increments differ by at most one LSB, which moves the heading
    // by ~LSB / (omega_ie cos L * 300 s) = 1e-8 rad. 1e-6 deg is a hundred times that.
    EXPECT_NEAR(decoded.attitude.heading, direct.attitude.heading, 1e-6 * alignment::deg);
    EXPECT_NEAR(decoded.attitude.pitch, direct.attitude.pitch, 1e-6 * alignment::deg);
    EXPECT_NEAR(decoded.attitude.roll, direct.attitude.roll, 1e-6 * alignment::deg);
  }
}

}  // namespace
