#include "bench/recordings.hpp"

#include <charconv>
#include <cstdio>

#include <CLI/CLI.hpp>

#include "devices/can/imu_log.hpp"
#include "devices/can/imu_protocol.hpp"
#include "devices/input_error.hpp"
#include "devices/recording/sample_csv.hpp"

namespace bench {
namespace {

enum class Format { csv, can_log };

Format format_of(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".csv") return Format::csv;
  if (ext == ".log") return Format::can_log;
  throw devices::InputError(file.string(), "",
                            "unknown recording format '" + ext +
                                "' (expected .csv samples or a .log candump of CAN frames)");
}

devices::ImuFraming can_framing(const CanLogOptions& o) {
  devices::can::ImuFraming f;
  const std::string& text = o.base_id;
  const bool hex = text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X');
  const char* begin = text.data() + (hex ? 2 : 0);
  const char* end = text.data() + text.size();
  unsigned long id = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, id, hex ? 16 : 10);
  const unsigned long max =
      (o.extended ? CAN_EFF_MASK : CAN_SFF_MASK) - devices::can::fd_frame_offset;
  if (ec != std::errc{} || ptr != end || id > max) {
    throw devices::InputError("--can-id", text,
                              "not a CAN identifier with room for the IMU's 5 ids");
  }
  f.base_id = static_cast<canid_t>(id);
  f.extended = o.extended;
  f.fd = o.fd;
  return f;
}

}  // namespace

void add_can_log_options(CLI::App& cmd, CanLogOptions& options, bool writer) {
  cmd.add_option("--can-id", options.base_id, "Base CAN identifier of the IMU in .log files")
      ->capture_default_str();
  cmd.add_flag("--can-extended", options.extended, "29-bit CAN identifiers in .log files");
  if (writer) cmd.add_flag("--fd", options.fd, "Write one CAN FD frame per sample to .log files");
}

void add_site_options(CLI::App& cmd, double& latitude_deg, double& height_m) {
  cmd.add_option("--latitude", latitude_deg, "Site latitude [deg]")
      ->required()
      ->check(CLI::Range(-89.0, 89.0));
  cmd.add_option("--height", height_m, "Site height above the ellipsoid [m]")
      ->check(CLI::Range(-500.0, 10000.0))
      ->capture_default_str();
}

std::vector<alignment::ImuSample> read_recording(const std::filesystem::path& file,
                                                 const CanLogOptions& can, double rate_hz) {
  if (format_of(file) == Format::csv) return devices::recording::read_samples_csv(file);
  return read_recording(file, can_framing(can), rate_hz);
}

std::size_t read_recording(const std::filesystem::path& file, const CanLogOptions& can,
                           double rate_hz,
                           const std::function<void(const alignment::ImuSample&)>& on_sample) {
  if (format_of(file) == Format::csv) return devices::recording::read_samples_csv(file, on_sample);
  return read_recording(file, can_framing(can), rate_hz, on_sample);
}

std::vector<alignment::ImuSample> read_recording(const std::filesystem::path& file,
                                                 const devices::ImuFraming& framing,
                                                 double rate_hz) {
  std::vector<alignment::ImuSample> samples;
  read_recording(file, framing, rate_hz,
                 [&](const alignment::ImuSample& s) { samples.push_back(s); });
  return samples;
}

std::size_t read_recording(const std::filesystem::path& file, const devices::ImuFraming& framing,
                           double rate_hz,
                           const std::function<void(const alignment::ImuSample&)>& on_sample) {
  if (format_of(file) == Format::csv) return devices::recording::read_samples_csv(file, on_sample);
  std::size_t samples = 0;
  const devices::DecodeCounts n =
      devices::can::read_imu_log(file, framing, rate_hz, [&](const alignment::ImuSample& s) {
        ++samples;
        on_sample(s);
      });
  if (n.lost_samples + n.crc_errors + n.out_of_order + n.malformed_frames > 0) {
    throw devices::InputError(
        file.string(), "",
        std::to_string(n.lost_samples) + " of " + std::to_string(n.samples + n.lost_samples) +
            " samples lost (" + std::to_string(n.crc_errors) + " CRC errors, " +
            std::to_string(n.incomplete_samples) + " incomplete, " +
            std::to_string(n.out_of_order) + " out of order, " +
            std::to_string(n.malformed_frames) + " malformed frames): the recording has gaps");
  }
  if (samples == 0) {
    char id[16];
    std::snprintf(id, sizeof id, "0x%x", static_cast<unsigned>(framing.base_id));
    throw devices::InputError(file.string(), "",
                              std::string("no IMU frames at CAN id ") + id + " (see --can-id)");
  }
  return samples;
}

void write_recording(const std::filesystem::path& file,
                     std::span<const alignment::ImuSample> samples, const CanLogOptions& can,
                     double rate_hz) {
  if (format_of(file) == Format::csv) {
    devices::recording::write_samples_csv(file, samples);
  } else {
    devices::can::write_imu_log(file, samples, can_framing(can), rate_hz);
  }
}

}  // namespace bench
