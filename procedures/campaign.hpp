#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "procedures/bench_setup.hpp"
#include "procedures/enums.hpp"

/// Campaign files (configs/campaigns/*.yaml, docs/campaigns.md): what a campaign asks the bench
/// to do, in SI units after loading, validated against the bench config before anything moves.
namespace procedures {

/// A turntable attitude: the three axis angles [rad], outer (heading) first.
struct Position {
  double outer_rad = 0.0;
  double middle_rad = 0.0;
  double inner_rad = 0.0;
};

/// The alignment of one trial (campaign key `align`).
struct AlignSettings {
  double duration_s = 300.0;  ///< recorded and aligned window [s]
  double coarse_s = 60.0;     ///< leading part used by the analytic coarse alignment [s]
};

/// `soak`: set the chamber, switch the IMU, wait.
struct SoakStep {
  std::string name;
  std::optional<double> set_point_c;  ///< absent: leave the chamber as it is
  std::optional<bool> imu_power;      ///< absent: leave the IMU as it is
  bool wait_stable = true;            ///< first wait until the chamber is stable (bench band/time)
  double duration_s = 0.0;            ///< then wait this long [s]
};

/// `align`: one alignment at a position (the IMU as it is: powered by an earlier step).
struct AlignStep {
  std::string name;
  Position position;
  AlignSettings align;
  std::vector<CompensationSet> compensation{CompensationSet::none};
};

/// `series`: repeated cold or warm starts at a fixed point or over a list of positions.
/// Trials run position by position, `repeats` times at each: trial i is at
/// positions[i / repeats].
struct SeriesStep {
  std::string name;
  std::string table;  ///< the report table it is shown in, beside the other series of that
                      ///< table (the paper's cold and warm columns); default: its name
  Start start = Start::warm;
  std::vector<Position> positions;  ///< at least one
  std::size_t repeats = 1;          ///< trials per position
  AlignSettings align;
  std::vector<CompensationSet> compensation{CompensationSet::none};  ///< at least one
  double ambient_c = 20.0;      ///< chamber set point for the whole series [deg C]
  double cold_soak_s = 14400;   ///< cold: unpowered soak once the chamber is stable [s]
  double preheat_s = 1800.0;    ///< warm, restart: powered time before the alignment, or before
                                ///< the restart's switch-off [s]
  double restart_off_s = 10.0;  ///< warm: the IMU is switched off this long before each trial [s]
  double off_s = 10.0;          ///< restart: unpowered time before the aligned power-on [s]
};

/// `calibrate-temperature`: eq. 15 from a chamber profile, IMU powered and level.
struct TemperatureCalibrationStep {
  std::string name;
  Position position;                                 ///< level by default
  double ambient_c = 20.0;                           ///< where the profile starts [deg C]
  double preheat_s = 3600.0;                         ///< powered before recording starts [s]
  std::vector<double> profile_c{60.0, -40.0, 60.0};  ///< set points after ambient [deg C]
  double dwell_s = 1800.0;  ///< recorded time at each set point once stable [s]
};

/// `calibrate-slope`: eq. 16 from repeated cold starts at several chamber temperatures.
struct SlopeCalibrationStep {
  std::string name;
  Position position;                                    ///< level by default
  std::vector<double> temperatures_c{0.0, 20.0, 40.0};  ///< chamber set points [deg C]
  std::size_t starts_per_temperature = 2;
  double cold_soak_s = 14400.0;  ///< unpowered soak once the chamber is stable [s]
  double record_s = 1800.0;      ///< recorded time from power-on of a cold start [s]
  /// After the cold starts at each temperature, one restart per off time [s]: the IMU, on since
  /// the record before, is switched off for it and recorded from power-on again. Restarts after
  /// several off times make the inner state's time constants identifiable (docs/alignment.md).
  std::vector<double> restart_off_s{10.0, 300.0, 1200.0, 3600.0};
  double restart_record_s = 600.0;  ///< recorded time from power-on of a restart [s]
};

/// `calibrate-static-multiposition`: the accelerometer triad's bias, scale factors and
/// misalignments (alignment::SensorModel) from a static tumble of the table, IMU powered and
/// warm (docs/characterisation.md).
struct MultipositionCalibrationStep {
  std::string name;
  /// The scheme: 6 (each body axis up and down), 18 (and the 12 diagonals between them) or 24
  /// (the six at four headings each).
  std::size_t positions = 6;
  double ambient_c = 20.0;    ///< chamber set point [deg C]
  double preheat_s = 3600.0;  ///< powered before the first position [s]
  double dwell_s = 300.0;     ///< recorded at each position once settled [s]
};

/// `calibrate-rate`: the gyro triad's bias, scale factors and misalignments from rate runs of
/// the outer (vertical) axis in both directions, with each body axis up in turn.
struct RateCalibrationStep {
  std::string name;
  double rate_dps = 10.0;       ///< table rate of every run [deg/s]
  std::size_t revolutions = 2;  ///< whole turns recorded per run
  double ambient_c = 20.0;      ///< chamber set point [deg C]
  double preheat_s = 3600.0;    ///< powered before the first run [s]
};

/// `static-record`: a long record at rest for the Allan deviation, the in-run bias stability
/// and, from a cold start, the warm-up time.
struct StaticRecordStep {
  std::string name;
  Position position;
  Start start = Start::warm;     ///< cold: recorded from power-on after an unpowered soak
  double ambient_c = 20.0;       ///< chamber set point [deg C]
  double cold_soak_s = 14400.0;  ///< cold: unpowered soak once the chamber is stable [s]
  double preheat_s = 1800.0;     ///< warm: powered before the record [s]
  double duration_s = 3600.0;    ///< recorded [s]
  /// Cluster times the record must resolve [s]: each at most duration_s / 9 (nine clusters, a
  /// 25 % error of the deviation there).
  std::vector<double> cluster_times_s;
  double warmup_band_ug = 10.0;  ///< cold: the accelerometer band of the warm-up time [micro-g]
  double averaging_s = 100.0;    ///< the means of the in-run bias stability [s]
};

/// The table positions of a multi-position scheme of 6, 18 or 24 positions (empty for another
/// count): each body axis up and down; with 18, the twelve diagonals between them; with 24, the
/// six at headings 0, 90, 180 and 270 deg.
std::vector<Position> multiposition_scheme(std::size_t positions);
/// The orientations of a rate calibration's runs, z, y and x up: each is run at +rate and
/// -rate about the outer axis.
std::vector<Position> rate_scheme();

/// One step of a campaign.
using Step =
    std::variant<SoakStep, AlignStep, SeriesStep, TemperatureCalibrationStep, SlopeCalibrationStep,
                 MultipositionCalibrationStep, RateCalibrationStep, StaticRecordStep>;

/// The kind of a step as campaign files name it: "soak", "align", "series",
/// "calibrate-temperature", "calibrate-slope", "calibrate-static-multiposition",
/// "calibrate-rate" or "static-record".
const char* step_kind(const Step& step) noexcept;
/// The step's name (unique in its campaign).
const std::string& step_name(const Step& step) noexcept;

/// The texts of the files a campaign reads, by path as the campaign names them (the file as
/// given, the others relative to it and lexically normal).
using SourceTexts = std::map<std::string, std::string>;

/// The most all the files of one campaign may hold together [bytes] (each file is limited to
/// devices::max_text_file_bytes too).
constexpr std::size_t max_campaign_bytes = std::size_t{2} << 20;

/// A loaded campaign. `include:` steps are expanded in place (relative to the including
/// file), so `steps` holds only the kinds above.
struct Campaign {
  std::filesystem::path file;
  std::string name;
  std::string description;
  std::vector<Step> steps;
  /// `coefficients`: an exported coefficients file to import before the first step.
  std::optional<std::filesystem::path> coefficients_file;
  /// `calibrations.temperature` / `calibrations.slope`: campaign files whose steps run first
  /// when the series need those coefficients and neither the store nor an earlier step nor
  /// the coefficients file provides them.
  std::optional<std::filesystem::path> temperature_calibration;
  std::optional<std::filesystem::path> slope_calibration;
  /// Every file it read, with its text: the campaign file, its includes, its calibration
  /// campaigns (and theirs) and its coefficients file. A run uses these texts, never the disk
  /// again, and stores them (docs/store.md, `campaigns.text`).
  SourceTexts files;
};

/// The bounds of one campaign (docs/campaigns.md), checked while it is read, before anything is
/// expanded: a campaign of more trials than a bench runs in a year is a slip (a step of 1e-9 deg,
/// a missing decimal point), and expanding it would take the memory and the time of the caller.
/// Trials and calibration records of one campaign file, includes expanded.
inline constexpr std::size_t max_campaign_units = 10000;
/// Positions of one series (`positions` or `full_circle`).
inline constexpr std::size_t max_series_positions = 1000;
/// The smallest `full_circle.step_deg`: 360 headings, finer than any heading error the paper
/// resolves over the circle.
inline constexpr double min_full_circle_step_deg = 1.0;

/// Files nested in one another in one campaign: the campaign file, its includes and its
/// calibration campaigns, each level inside the one before (a chain of 16 is far beyond any
/// campaign written by hand; the reader recurses once per level).
inline constexpr std::size_t max_campaign_depth = 16;
/// The shortest `dwell_s` of a `calibrate-static-multiposition` step [s], and the fewest samples
/// it must hold at the IMU's rate: what a position's mean needs to be judged against its input.
inline constexpr double min_multiposition_dwell_s = 10.0;
inline constexpr double min_multiposition_dwell_samples = 100.0;

/// Loads and validates a campaign for a bench: every key known, of its type and unit, and
/// every set point, angle and duration inside the bench's limits (chamber set point range,
/// turntable axis ranges), step names unique, the bounds above kept, its coefficients file read
/// as a run imports it (with a set for the bench's IMU). Each file is loaded once. \throws
/// devices::InputError naming the file, line and key
/// ("configs/campaigns/x.yaml:12:steps[2].positions[1]: ..."). The files are read by
/// devices::read_text_file() (regular files up to its limit), at most max_campaign_bytes together.
Campaign load_campaign(const std::filesystem::path& file, const BenchSetup& bench);

/// The same from `texts` alone, never the disk (a campaign sent to the daemon): a file the
/// campaign names that is not among them is refused like a missing one.
Campaign load_campaign(const std::filesystem::path& file, const BenchSetup& bench,
                       const SourceTexts& texts);

/// Reads the files `file` names as a campaign (includes, calibration campaigns, coefficients
/// file) without checking its steps against a bench: what `bench submit` sends to the daemon.
/// \throws devices::InputError for a file that cannot be read, a cycle or a file beyond the
/// limits.
SourceTexts read_campaign_files(const std::filesystem::path& file);

/// `texts` as one JSON object from path to text: how they are sent to the daemon and stored.
std::string texts_json(const SourceTexts& texts);
/// The texts of a texts_json() value; nothing when `json` is not one.
std::optional<SourceTexts> texts_from_json(const std::string& json);

/// What a run stores as its text and compares when it resumes: the campaign's files and the
/// bench config's (config and profiles), as one JSON object from path to text.
std::string stored_text(const Campaign& campaign, const BenchSetup& bench);

/// The first file whose text differs between two stored_text() values (one missing on a side
/// counts), or nothing when they are the same; a text that is not stored_text()'s form (a store
/// of an older build) differs in `campaign_file`.
std::optional<std::string> changed_file(const std::string& stored, const std::string& current,
                                        const std::string& campaign_file);

}  // namespace procedures
