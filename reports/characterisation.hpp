#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "alignment/allan.hpp"
#include "alignment/bias_figures.hpp"
#include "alignment/earth.hpp"
#include "alignment/imu_sample.hpp"
#include "alignment/units.hpp"
#include "procedures/bench_setup.hpp"
#include "procedures/campaign.hpp"
#include "procedures/store.hpp"

/// The figures of an IMU characterisation's records (docs/characterisation.md).
namespace reports {

/// What to compute from a static record, and what the IMU truly sensed during it.
struct StaticRecordOptions {
  /// The means of the in-run bias stability: their 1-sigma spread is the figure [s].
  double averaging_s = 100.0;
  /// Cold records: the accelerometer band of the warm-up time [m/s^2] (10 s means against the
  /// mean of the record's last quarter). No warm-up figure without it.
  std::optional<double> warmup_band_mps2;
  /// Cluster times the record must resolve [s]: a warning for each it cannot
  /// (alignment::check_cluster_time).
  std::vector<double> cluster_times_s;
  /// What the accelerometers sense at rest, body axes [m/s^2]: the bias is the mean output less
  /// this (C_n^b g^n; zero gives the mean output itself).
  Eigen::Vector3d specific_force_b = Eigen::Vector3d::Zero();
  /// The Earth rate in body axes [rad/s], taken off the gyros' mean output likewise.
  Eigen::Vector3d rate_b = Eigen::Vector3d::Zero();
};

/// The figures of one static record; every figure that could not be read, or should not be
/// trusted, has its line in `warnings`.
struct StaticRecordFigures {
  std::size_t samples = 0;   ///< samples used (finite ones)
  double hours = 0.0;        ///< their span, samples x interval [h]
  std::size_t rejected = 0;  ///< samples left out for a NaN or an infinity
  /// Overlapping Allan deviations, octave-spaced, [rad/s] and [m/s^2].
  std::vector<alignment::AllanPoint> gyro_adev;
  std::vector<alignment::AllanPoint> accel_adev;
  /// The noise terms per axis read off them (alignment::noise_terms, its units).
  std::array<alignment::NoiseTerms, 3> gyro_terms;
  std::array<alignment::NoiseTerms, 3> accel_terms;
  /// Mean output less rate_b [rad/s] and less specific_force_b [m/s^2].
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  /// In-run bias stability: the 1-sigma spread (n - 1) of consecutive averaging_s means
  /// [rad/s], [m/s^2]; zero with fewer than two means.
  Eigen::Vector3d gyro_in_run_sigma = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_in_run_sigma = Eigen::Vector3d::Zero();
  std::size_t in_run_means = 0;  ///< the means behind them
  /// The accelerometers' warm-up time from 10 s means, when warmup_band_mps2 was given.
  std::optional<alignment::WarmupTime> warmup;
  /// The requested cluster times the record cannot resolve [s], each also in `warnings`.
  std::vector<double> unresolved_cluster_times_s;
  /// Every flagged figure, in words a technician reads.
  std::vector<std::string> warnings;
};

/// The figures of a static record at `rate_hz`: its Allan deviations and noise terms, biases,
/// in-run stability and (cold) warm-up time. Samples with a NaN or an infinity are left out and
/// counted; steps of t_s that are not 1 / rate_hz (lost or repeated samples) are warned of, and
/// the figures computed as if the samples were contiguous. Never throws for the data: an empty
/// or useless record gives empty curves and warnings. rate_hz must be positive and finite
/// (otherwise a warning and nothing else).
StaticRecordFigures static_record_figures(std::span<const alignment::ImuSample> samples,
                                          double rate_hz, const StaticRecordOptions& options);

/// static_record_figures() of a record given sample by sample, as it is read, so that a record
/// of any length is never held in memory: what is kept is the Allan sums (at most
/// alignment::AllanAccumulator's cap, 100 MB a triad, after which they halve their resolution),
/// running sums for the biases and the in-run stability, and the warm-up's 10 s means (32 bytes
/// each, 0.3 MB a day of record). The figures are those static_record_figures() gives for the
/// same samples in memory.
class StaticRecordAccumulator {
 public:
  StaticRecordAccumulator(double rate_hz, const StaticRecordOptions& options);
  ~StaticRecordAccumulator();
  StaticRecordAccumulator(const StaticRecordAccumulator&) = delete;
  StaticRecordAccumulator& operator=(const StaticRecordAccumulator&) = delete;

  /// Takes the record's next sample.
  void add(const alignment::ImuSample& sample);
  /// The figures of the samples added so far.
  StaticRecordFigures figures() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// The units a data sheet quotes a triad's figures in, as factors from SI.
struct SensorUnits {
  const char* name;         ///< "gyro", "accel"
  const char* adev_unit;    ///< of the deviation, the bias and its instability
  double adev_scale;        ///< SI per unit
  const char* random_walk;  ///< "ARW", "VRW"
  const char* random_walk_unit;
  double random_walk_scale;
  const char* rate_random_walk;  ///< "RRW", and the accelerometers' analogue
  const char* rate_random_walk_unit;
  double rate_random_walk_scale;
};
inline constexpr double deg_per_hour = alignment::deg / alignment::hour;  ///< [rad/s]
inline constexpr double micro_g = 1e-6 * alignment::g0;                   ///< [m/s^2]
/// Gyros: deg/h, ARW in deg/sqrt(h), RRW in deg/h/sqrt(h).
inline constexpr SensorUnits gyro_units{"gyro", "deg/h",         deg_per_hour,
                                        "ARW",  "deg/sqrt(h)",   alignment::deg / 60.0,
                                        "RRW",  "deg/h/sqrt(h)", deg_per_hour / 60.0};
/// Accelerometers: micro-g, VRW in micro-g/sqrt(Hz), its random walk in micro-g/sqrt(h).
inline constexpr SensorUnits accel_units{"accel", "micro-g",          micro_g,
                                         "VRW",   "micro-g/sqrt(Hz)", micro_g,
                                         "AcRW",  "micro-g/sqrt(h)",  micro_g / 60.0};

/// A noise term as "0.0010 ±0.6 % at 1.3 s" in `scale`'s unit, or "not found".
std::string term_text(const alignment::NoiseTerm& term, double scale);

/// The figures as JSON in the units above (docs/characterisation.md "JSON"): the deviations and
/// noise terms per sensor, the biases (null unless `biases`: they need the attitude), the in-run
/// stability, the warm-up and the warnings.
nlohmann::ordered_json static_record_json(const StaticRecordFigures& figures,
                                          const StaticRecordOptions& options, bool biases);

/// A campaign's `static-record` step and the figures of its recording.
struct StaticRecordReport {
  std::string step;
  procedures::Start start = procedures::Start::warm;
  std::string recording;  ///< its file name in DIR/recordings/
  StaticRecordOptions options;
  StaticRecordFigures figures;
};

/// The two-sided confidence of the repeatability's interval.
inline constexpr double repeatability_confidence = 0.95;
/// The fewest power-ons a repeatability is given for: with two, one degree of freedom, the 95 %
/// interval of the spread runs from 0.45 to 32 times it, which is no figure (with three, 0.52
/// to 6.3 times).
inline constexpr std::size_t min_power_ons = 3;

/// Turn-on-to-turn-on bias repeatability (IEEE Std 952 / 1293) of a warm series' power-ons:
/// the spread of each trial's mean bias over its window, the output less what the IMU senses at
/// the table's attitude (raw: no compensation).
struct RepeatabilityReport {
  std::string series;              ///< the step's name
  double window_s = 0.0;           ///< what each bias is the mean over [s]
  alignment::Repeatability gyro;   ///< [rad/s]
  alignment::Repeatability accel;  ///< [m/s^2]
};

/// The static records of a campaign's `steps`: each committed one's recording (in
/// DIR/recordings/, decoded as `imu` frames it), with the options of `campaign`'s step of that
/// name when it has one, else the defaults (said in `missing`), and the truth at the step's
/// stored position on `site`. A recording that is not there is skipped and named in `missing`.
/// \throws devices::InputError for a recording that cannot be read.
std::vector<StaticRecordReport> static_record_reports(
    const std::vector<procedures::StepRecord>& steps, std::int64_t campaign_id,
    const std::filesystem::path& dir, const procedures::ImuSetup& imu, const alignment::Site& site,
    const procedures::Campaign* campaign, std::vector<std::string>& missing);

/// The repeatability of every warm series of `steps` from its trials' recordings (those not
/// ERROR or ABORTED; a series of fewer than min_power_ons trials has none, and its recordings are
/// not read). A recording that is not there is skipped and named in
/// `missing`. \throws devices::InputError for a recording that cannot be read.
std::vector<RepeatabilityReport> repeatability_reports(
    const std::vector<procedures::StepRecord>& steps,
    const std::vector<procedures::TrialRecord>& trials, const std::filesystem::path& dir,
    const procedures::ImuSetup& imu, const alignment::Site& site,
    std::vector<std::string>& missing);

}  // namespace reports
