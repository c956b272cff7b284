#include "bench/bench_setup.hpp"

namespace bench {

procedures::BenchSetup bench_setup(const devices::config::BenchConfig& config) {
  procedures::BenchSetup setup;
  setup.file = config.file;
  setup.latitude_rad = config.latitude_rad;
  setup.height_m = config.height_m;
  setup.has_turntable = config.turntable.has_value();
  setup.has_chamber = config.chamber.has_value();
  setup.has_power = config.power.has_value();
  setup.turntable_limits = config.turntable_limits;
  setup.chamber_limits = config.chamber_limits;
  setup.imu.serial = config.imu.serial;
  setup.imu.rate_hz = config.imu.rate_hz;
  setup.imu.framing = config.imu.framing;
  setup.imu.max_loss_fraction = config.imu.max_loss_fraction;
  setup.imu.heading_accuracy_deg = config.imu.heading_accuracy_deg;
  setup.sources = config.sources;
  return setup;
}

}  // namespace bench
