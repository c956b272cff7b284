// Campaign files are checked before anything moves: the shipped ones load with the steps the
// paper asks for, defaults fill what a file leaves out, and every kind of malformed file is
// refused with its file, line and key named.
#include "procedures/campaign.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include "alignment/attitude.hpp"
#include "bench/bench_setup.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "devices/text_file.hpp"
#include "procedures/characterisation.hpp"
#include "procedures/plan.hpp"
#include "tests/text.hpp"

namespace {

namespace fs = std::filesystem;
using devices::InputError;
using procedures::AlignStep;
using procedures::Campaign;
using procedures::CompensationSet;
using procedures::load_campaign;
using procedures::MultipositionCalibrationStep;
using procedures::Position;
using procedures::RateCalibrationStep;
using procedures::SeriesStep;
using procedures::SlopeCalibrationStep;
using procedures::SoakStep;
using procedures::Start;
using procedures::StaticRecordStep;
using procedures::TemperatureCalibrationStep;
using testing::ElementsAre;
using testing::HasSubstr;

constexpr double deg = std::numbers::pi / 180.0;
// Degrees are converted by one multiplication, so the radians agree to a few ulps of 2 pi.
constexpr double angle_tolerance_rad = 1e-12;

const fs::path source_dir = BENCH_SOURCE_DIR;
const fs::path shipped = source_dir / "configs" / "campaigns";

/// The simulated bench (chamber -45..65 C, outer axis continuous, middle -90..90 deg).
const procedures::BenchSetup& sim_bench() {
  static const procedures::BenchSetup bench = bench::bench_setup(
      devices::config::load_bench_config(source_dir / "configs" / "bench.sim.yaml"));
  return bench;
}

/// A scratch directory for campaign files, removed afterwards.
class CampaignFiles : public testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("campaign-test-" + std::to_string(::getpid()) + "-" +
                                     testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) {
    fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }

  /// The message of the InputError that loading `file` throws (fails the test otherwise).
  static std::string error_of(const fs::path& file,
                              const procedures::BenchSetup& bench = sim_bench()) {
    try {
      load_campaign(file, bench);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError for " << file;
    return {};
  }

  fs::path dir_;
};

template <class T>
const T& step(const Campaign& c, std::size_t i) {
  return std::get<T>(c.steps.at(i));
}

TEST(ShippedCampaigns, TemperatureCalibrationIsTheChamberProfileOfEq15) {
  const Campaign c = load_campaign(shipped / "temperature-calibration.yaml", sim_bench());
  EXPECT_EQ(c.name, "temperature-calibration");
  ASSERT_EQ(c.steps.size(), 1u);
  const auto& t = step<TemperatureCalibrationStep>(c, 0);
  EXPECT_DOUBLE_EQ(t.ambient_c, 20.0);
  EXPECT_THAT(t.profile_c, ElementsAre(60.0, -40.0, 60.0));
  EXPECT_DOUBLE_EQ(t.dwell_s, 1800.0);
  EXPECT_DOUBLE_EQ(t.preheat_s, 3600.0);
  EXPECT_DOUBLE_EQ(t.position.middle_rad, 0.0);
  EXPECT_DOUBLE_EQ(t.position.inner_rad, 0.0);
  EXPECT_FALSE(c.temperature_calibration);
  EXPECT_FALSE(c.slope_calibration);
}

TEST(ShippedCampaigns, SlopeCalibrationNeedsTheTemperatureCalibrationFirst) {
  const Campaign c = load_campaign(shipped / "slope-calibration.yaml", sim_bench());
  ASSERT_EQ(c.steps.size(), 1u);
  const auto& s = step<SlopeCalibrationStep>(c, 0);
  EXPECT_THAT(s.temperatures_c, ElementsAre(0.0, 20.0, 40.0));
  EXPECT_EQ(s.starts_per_temperature, 2u);
  EXPECT_DOUBLE_EQ(s.cold_soak_s, 14400.0);
  EXPECT_DOUBLE_EQ(s.record_s, 1800.0);
  EXPECT_EQ(c.temperature_calibration, shipped / "temperature-calibration.yaml");
  EXPECT_FALSE(c.slope_calibration);
}

TEST(ShippedCampaigns, Table1IsSixColdAndSixWarmStartsAtZero) {
  const Campaign c = load_campaign(shipped / "paper-table1.yaml", sim_bench());
  ASSERT_EQ(c.steps.size(), 2u);
  const auto& cold = step<SeriesStep>(c, 0);
  const auto& warm = step<SeriesStep>(c, 1);
  EXPECT_EQ(cold.name, "table1-cold");
  EXPECT_EQ(cold.start, Start::cold);
  EXPECT_EQ(warm.name, "table1-warm");
  EXPECT_EQ(warm.start, Start::warm);
  for (const SeriesStep* s : {&cold, &warm}) {
    EXPECT_EQ(s->table, "Table 1");
    EXPECT_EQ(s->repeats, 6u);
    ASSERT_EQ(s->positions.size(), 1u);
    EXPECT_DOUBLE_EQ(s->positions[0].outer_rad, 0.0);
    // As the paper ran it, with eq. 15, and raw beside it.
    EXPECT_THAT(s->compensation, ElementsAre(CompensationSet::none, CompensationSet::temperature));
    EXPECT_DOUBLE_EQ(s->align.duration_s, 300.0);
  }
  EXPECT_TRUE(c.temperature_calibration);
  EXPECT_FALSE(c.slope_calibration);
}

TEST(ShippedCampaigns, Table2IsCompensatedAtNinety) {
  const Campaign c = load_campaign(shipped / "paper-table2.yaml", sim_bench());
  ASSERT_EQ(c.steps.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& s = step<SeriesStep>(c, i);
    EXPECT_EQ(s.start, i == 0 ? Start::cold : Start::warm);
    EXPECT_EQ(s.table, "Table 2");
    EXPECT_EQ(s.repeats, 6u);
    ASSERT_EQ(s.positions.size(), 1u);
    EXPECT_NEAR(s.positions[0].outer_rad, std::numbers::pi / 2, angle_tolerance_rad);
    EXPECT_THAT(s.compensation, ElementsAre(CompensationSet::none, CompensationSet::temperature,
                                            CompensationSet::temperature_slope));
  }
  EXPECT_EQ(c.temperature_calibration, shipped / "temperature-calibration.yaml");
  EXPECT_EQ(c.slope_calibration, shipped / "slope-calibration.yaml");
}

TEST(ShippedCampaigns, Table3IsAFullCircleInSixtyDegreeSteps) {
  const Campaign c = load_campaign(shipped / "paper-table3.yaml", sim_bench());
  ASSERT_EQ(c.steps.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& s = step<SeriesStep>(c, i);
    EXPECT_EQ(s.table, "Table 3");
    EXPECT_EQ(s.repeats, 1u);
    ASSERT_EQ(s.positions.size(), 6u);
    for (std::size_t k = 0; k < 6; ++k) {
      EXPECT_NEAR(s.positions[k].outer_rad, static_cast<double>(k) * std::numbers::pi / 3,
                  angle_tolerance_rad);
      EXPECT_DOUBLE_EQ(s.positions[k].middle_rad, 0.0);
    }
    EXPECT_EQ(s.compensation.size(), 3u);
  }
  EXPECT_EQ(c.slope_calibration, shipped / "slope-calibration.yaml");
}

TEST(ShippedCampaigns, PaperAllIsBothCalibrationsThenTheThreeTables) {
  const Campaign c = load_campaign(shipped / "paper-all.yaml", sim_bench());
  EXPECT_EQ(c.name, "paper-all");
  std::vector<std::string> names;
  std::vector<std::string> kinds;
  for (const auto& s : c.steps) {
    names.emplace_back(procedures::step_name(s));
    kinds.emplace_back(procedures::step_kind(s));
  }
  EXPECT_THAT(names, ElementsAre("temperature-calibration", "slope-calibration", "table1-cold",
                                 "table1-warm", "table2-cold", "table2-warm", "table3-cold",
                                 "table3-warm"));
  EXPECT_THAT(kinds, ElementsAre("calibrate-temperature", "calibrate-slope", "series", "series",
                                 "series", "series", "series", "series"));
  // 6 + 6 + 6 + 6 + 6 + 6 trials: 12 per table.
  std::size_t trials = 0;
  for (const auto& s : c.steps) {
    if (const auto* series = std::get_if<SeriesStep>(&s))
      trials += series->positions.size() * series->repeats;
  }
  EXPECT_EQ(trials, 36u);
  // The included files' calibrations are not the including campaign's.
  EXPECT_FALSE(c.temperature_calibration);
  EXPECT_FALSE(c.slope_calibration);
}

TEST_F(CampaignFiles, DefaultsFillWhatTheFileLeavesOut) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: series, name: cold, start: cold, position: {outer_deg: 45}}
  - {kind: series, name: warm, start: warm, positions: [{middle_deg: -10}, {inner_deg: 170}]}
  - {kind: soak, name: off, imu_power: false}
  - {kind: align, name: here}
  - {kind: calibrate-temperature, name: t}
  - {kind: calibrate-slope, name: s}
)");
  const Campaign c = load_campaign(p, sim_bench());
  EXPECT_EQ(c.file, p);
  EXPECT_EQ(c.description, "");
  EXPECT_FALSE(c.coefficients_file);
  ASSERT_EQ(c.steps.size(), 6u);

  const auto& cold = step<SeriesStep>(c, 0);
  EXPECT_EQ(cold.table, "cold");
  EXPECT_EQ(cold.repeats, 1u);
  EXPECT_DOUBLE_EQ(cold.align.duration_s, 300.0);
  EXPECT_DOUBLE_EQ(cold.align.coarse_s, 60.0);
  EXPECT_THAT(cold.compensation, ElementsAre(CompensationSet::none));
  EXPECT_DOUBLE_EQ(cold.ambient_c, 20.0);
  EXPECT_DOUBLE_EQ(cold.cold_soak_s, 14400.0);
  EXPECT_NEAR(cold.positions.at(0).outer_rad, 45 * deg, angle_tolerance_rad);
  EXPECT_DOUBLE_EQ(cold.positions.at(0).middle_rad, 0.0);

  const auto& warm = step<SeriesStep>(c, 1);
  EXPECT_DOUBLE_EQ(warm.preheat_s, 1800.0);
  EXPECT_DOUBLE_EQ(warm.restart_off_s, 10.0);
  ASSERT_EQ(warm.positions.size(), 2u);
  EXPECT_NEAR(warm.positions[0].middle_rad, -10 * deg, angle_tolerance_rad);
  EXPECT_NEAR(warm.positions[1].inner_rad, 170 * deg, angle_tolerance_rad);

  const auto& soak = step<SoakStep>(c, 2);
  EXPECT_FALSE(soak.set_point_c);
  EXPECT_EQ(soak.imu_power, false);
  EXPECT_TRUE(soak.wait_stable);
  EXPECT_DOUBLE_EQ(soak.duration_s, 0.0);

  const auto& align = step<AlignStep>(c, 3);
  EXPECT_DOUBLE_EQ(align.position.outer_rad, 0.0);
  EXPECT_THAT(align.compensation, ElementsAre(CompensationSet::none));

  EXPECT_THAT(step<TemperatureCalibrationStep>(c, 4).profile_c, ElementsAre(60.0, -40.0, 60.0));
  EXPECT_EQ(step<SlopeCalibrationStep>(c, 5).starts_per_temperature, 2u);
}

TEST_F(CampaignFiles, ContinuousAxisTakesAnyFiniteAngleAsWritten) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: align, name: a, position: {outer_deg: -450}}
)");
  EXPECT_NEAR(step<AlignStep>(load_campaign(p, sim_bench()), 0).position.outer_rad, -450 * deg,
              angle_tolerance_rad);
}

TEST_F(CampaignFiles, IncludesAreSplicedInPlaceRelativeToTheIncludingFile) {
  fs::create_directories(dir_ / "sub");
  write("sub/inner.yaml", R"(name: inner
description: ignored
calibrations:
  temperature: t.yaml
steps:
  - {kind: soak, name: two, duration_s: 5}
  - {kind: soak, name: three, duration_s: 6}
)");
  write("sub/t.yaml", "name: t\nsteps:\n  - {kind: calibrate-temperature, name: t}\n");
  const fs::path p = write("outer.yaml", R"(name: outer
steps:
  - {kind: soak, name: one, duration_s: 4}
  - include: sub/inner.yaml
  - {kind: soak, name: four, duration_s: 7}
)");
  const Campaign c = load_campaign(p, sim_bench());
  ASSERT_EQ(c.steps.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_DOUBLE_EQ(step<SoakStep>(c, i).duration_s, 4.0 + static_cast<double>(i));
  EXPECT_EQ(c.name, "outer");
  EXPECT_EQ(c.description, "");
  EXPECT_FALSE(c.temperature_calibration);
}

TEST_F(CampaignFiles, UnknownKeyIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: series
    name: s
    start: cold
    position: {outer_deg: 0}
    repeat: 6
)");
  const std::string msg = error_of(p);
  EXPECT_THAT(msg, HasSubstr(p.string() + ":7:steps[0].repeat: unknown key"));
  EXPECT_THAT(msg, HasSubstr("repeats"));
}

TEST_F(CampaignFiles, UnknownKeyInAPositionIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: align
    name: a
    position: {outer_deg: 0, azimuth_deg: 3}
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":5:steps[0].position.azimuth_deg: unknown key"));
}

TEST_F(CampaignFiles, UnknownStepKindIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: soak
    name: a
  - kind: seriess
    name: b
)");
  const std::string msg = error_of(p);
  EXPECT_THAT(msg, HasSubstr(p.string() + ":5:steps[1].kind: unknown step kind 'seriess'"));
  EXPECT_THAT(msg, HasSubstr("soak, align, series, calibrate-temperature, calibrate-slope"));
}

TEST_F(CampaignFiles, StringForANumberIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: calibrate-temperature
    name: t
    dwell_s: half an hour
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":5:steps[0].dwell_s: 'half an hour' is not a number"));
}

TEST_F(CampaignFiles, NotANumberIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: align
    name: a
    position: {outer_deg: .nan}
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":5:steps[0].position.outer_deg: '.nan' is not a number"));
}

TEST_F(CampaignFiles, NegativeDurationIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: series
    name: s
    start: cold
    position: {outer_deg: 0}
    cold_soak_s: -3600
)");
  EXPECT_THAT(
      error_of(p),
      HasSubstr(p.string() + ":7:steps[0].cold_soak_s: -3600 s is not a positive duration"));
}

TEST_F(CampaignFiles, SetPointOutsideTheChamberRangeIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: calibrate-temperature
    name: t
    profile_c: [60, -60, 60]
)");
  const std::string msg = error_of(p);
  EXPECT_THAT(msg, HasSubstr(p.string() + ":5:steps[0].profile_c[1]: chamber: set point -60 deg C "
                                          "is outside [-45, 65] deg C"));
}

TEST_F(CampaignFiles, SoakSetPointOutsideTheChamberRangeIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: soak
    name: hot
    set_point_c: 70
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":5:steps[0].set_point_c: chamber: set point 70"));
}

TEST_F(CampaignFiles, MiddleAxisAngleOutsideItsRangeIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: series
    name: s
    start: warm
    positions:
      - {outer_deg: 0}
      - {outer_deg: 0, middle_deg: 95}
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":8:steps[0].positions[1].middle_deg: turntable: middle "
                                     "angle 95 deg is outside [-90, 90] deg"));
}

TEST_F(CampaignFiles, DuplicateStepNameIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: soak, name: wait}
  - {kind: soak, name: wait}
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() +
                                     ":4:steps[1].name: step name 'wait' is used "
                                     "twice (first at " +
                                     p.string() + ":3)"));
}

TEST_F(CampaignFiles, DuplicateStepNameFromAnIncludeIsRefused) {
  const fs::path inner = write("inner.yaml", R"(name: inner
steps:
  - {kind: soak, name: wait}
)");
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: soak, name: wait}
  - include: inner.yaml
)");
  EXPECT_THAT(error_of(p), HasSubstr(inner.string() +
                                     ":3:steps[0].name: step name 'wait' is used "
                                     "twice (first at " +
                                     p.string() + ":3)"));
}

TEST_F(CampaignFiles, IncludeCycleIsRefusedWithItsChain) {
  const fs::path a = write("a.yaml", R"(name: a
steps:
  - include: b.yaml
)");
  const fs::path b = write("b.yaml", R"(name: b
steps:
  - {kind: soak, name: s}
  - include: a.yaml
)");
  EXPECT_THAT(error_of(a), HasSubstr(b.string() + ":4:steps[1].include: include cycle: " +
                                     a.string() + " -> " + b.string() + " -> " + a.string()));
}

TEST_F(CampaignFiles, MissingIncludeFileIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: soak, name: s}
  - include: nowhere.yaml
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":4:steps[1].include: no campaign file " +
                                     (dir_ / "nowhere.yaml").string()));
}

TEST_F(CampaignFiles, EmptyStepsAreRefused) {
  const fs::path p = write("c.yaml", "name: c\nsteps: []\n");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":2:steps: needs at least one step"));
}

TEST_F(CampaignFiles, DuplicateCompensationSetIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: align
    name: a
    compensation: [none, temperature, temperature]
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":5:steps[0].compensation[2]: 'temperature' is listed twice"));
}

TEST_F(CampaignFiles, UnknownCompensationSetIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: align
    name: a
    compensation: [slope]
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":5:steps[0].compensation[0]: 'slope' is not one "
                                                  "of none, temperature, temperature+slope"));
}

TEST_F(CampaignFiles, CoarseWindowMustBeShorterThanTheAlignment) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: align
    name: a
    align:
      duration_s: 120
      coarse_s: 120
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":7:steps[0].align.coarse_s: coarse_s 120 s must "
                                                  "be positive and below duration_s 120 s"));
}

TEST_F(CampaignFiles, AlignmentShorterThanAMinuteIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: align, name: a, align: {duration_s: 30, coarse_s: 10}}
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":3:steps[0].align.duration_s: 30 s is outside 60..3600 s"));
}

TEST_F(CampaignFiles, SeriesNeedsExactlyOneWayOfGivingPositions) {
  const fs::path none = write("none.yaml", R"(name: c
steps:
  - kind: series
    name: s
    start: warm
)");
  EXPECT_THAT(error_of(none),
              HasSubstr(none.string() + ":3:steps[0]: missing key: one of position, positions"));
  const fs::path two = write("two.yaml", R"(name: c
steps:
  - kind: series
    name: s
    start: warm
    position: {outer_deg: 0}
    full_circle: {step_deg: 60}
)");
  EXPECT_THAT(error_of(two), HasSubstr(two.string() + ":7:steps[0].full_circle: give only one of"));
}

TEST_F(CampaignFiles, FullCircleStepMustDivideTheCircle) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: series, name: s, start: warm, full_circle: {step_deg: 70}}
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":3:steps[0].full_circle.step_deg: 70 deg does "
                                                  "not divide 360 deg"));
}

// The plan's bounds are checked as the campaign is read, before anything is expanded: a step of
// 1e-9 deg (3.6e11 positions) is refused in no time, naming the key.
TEST_F(CampaignFiles, FullCircleStepFinerThanADegreeIsRefused) {
  for (const auto& [step, shown] :
       {std::pair{"1e-9", "1e-09"}, {"0.0001", "0.0001"}, {"0.5", "0.5"}}) {
    const fs::path p = write("c.yaml",
                             "name: c\nsteps:\n  - {kind: series, name: s, start: warm, "
                             "full_circle: {step_deg: " +
                                 std::string(step) + "}}\n");
    EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":3:steps[0].full_circle.step_deg: " + shown +
                                       " deg is outside [1, 180] deg"))
        << step;
  }
  const fs::path finest = write("finest.yaml", R"(name: c
steps:
  - {kind: series, name: s, start: warm, full_circle: {step_deg: 1}}
)");
  const Campaign c = load_campaign(finest, sim_bench());
  EXPECT_EQ(std::get<SeriesStep>(c.steps.at(0)).positions.size(), 360U);
}

TEST_F(CampaignFiles, MoreTrialsThanACampaignHoldsAreRefusedAtTheStepThatPassesTheCap) {
  // 360 x 27 = 9,720 trials fit; 280 more in the next step do not (10,000 at most).
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: series, name: circle, start: warm, full_circle: {step_deg: 1}, repeats: 27}
  - {kind: series, name: more, start: warm, position: {outer_deg: 0}, repeats: 281}
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":4:steps[1]: the campaign would have 10001 "
                                                  "trials and calibration records with this "
                                                  "step; at most 10000 in one campaign"));
  std::string list =
      "name: c\nsteps:\n  - kind: series\n    name: s\n    start: warm\n"
      "    positions:\n";
  for (int i = 0; i <= 1000; ++i)
    list += "      - {outer_deg: 0}\n";
  const fs::path many = write("many.yaml", list);
  EXPECT_THAT(error_of(many), HasSubstr(many.string() + ":7:steps[0].positions: 1001 positions; a "
                                                        "series has at most 1000"));
}

TEST_F(CampaignFiles, KeyOfTheOtherStartIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: series
    name: s
    start: cold
    position: {outer_deg: 0}
    preheat_s: 1800
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":7:steps[0].preheat_s: a cold start has no preheat"));
}

TEST_F(CampaignFiles, StepNeedingADeviceTheBenchLacksIsRefused) {
  auto bench = sim_bench();
  bench.has_chamber = false;
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: align, name: a}
  - {kind: series, name: s, start: warm, position: {outer_deg: 0}}
)");
  EXPECT_THAT(error_of(p, bench),
              HasSubstr(p.string() +
                        ":4:steps[1].kind: a series needs the chamber, and the bench "
                        "config " +
                        sim_bench().file + " has none"));
}

TEST_F(CampaignFiles, CalibrationFileMustHoldThatCalibration) {
  write("t.yaml", "name: t\nsteps:\n  - {kind: calibrate-slope, name: s}\n");
  const fs::path p = write("c.yaml", R"(name: c
calibrations:
  temperature: t.yaml
steps:
  - {kind: align, name: a}
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":3:calibrations.temperature: " + (dir_ / "t.yaml").string() +
                        " has no calibrate-temperature step"));
}

TEST_F(CampaignFiles, CalibrationCycleIsRefused) {
  const fs::path t = write("t.yaml", R"(name: t
calibrations:
  temperature: t.yaml
steps:
  - {kind: calibrate-temperature, name: t}
)");
  EXPECT_THAT(error_of(t), HasSubstr(t.string() +
                                     ":3:calibrations.temperature: calibration "
                                     "cycle: " +
                                     t.string() + " -> " + t.string()));
}

TEST_F(CampaignFiles, MissingNameIsRefused) {
  const fs::path p = write("c.yaml", "name: c\nsteps:\n  - kind: soak\n    duration_s: 5\n");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":3:steps[0].name: missing key"));
}

// A lab editor's Latin-1 default ("étape" as 0xe9): refused at load with the file's line and the
// byte's offset, before anything is stored or run.
TEST_F(CampaignFiles, Latin1StepNameIsRefusedWithItsLineAndOffset) {
  const fs::path p = write("c.yaml", "name: c\nsteps:\n  - kind: soak\n    name: \xE9tape\n");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":line 4: an invalid UTF-8 byte 0xe9 at byte offset 40"));
}

TEST_F(CampaignFiles, Latin1TableTitleIsRefusedAtLoad) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: series
    name: s
    table: "Tabla 2, posici)"
                                     "\xF3"
                                     R"(n 90"
    start: warm
    position: {outer_deg: 90}
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":line 5: an invalid UTF-8 byte 0xf3"));
}

TEST_F(CampaignFiles, TableTitleWithAControlCharacterIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: series
    name: s
    table: "Table\t2"
    start: warm
    position: {outer_deg: 90}
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":5:steps[0].table: the table's title holds a control "
                                     "character at byte offset 5"));
}

// A 300-character name used to pass and then fail at the first recording ("File name too long").
TEST_F(CampaignFiles, StepNameLongerThan64CharactersIsRefused) {
  const fs::path p =
      write("c.yaml", "name: c\nsteps:\n  - kind: soak\n    name: " + std::string(300, 'x') + "\n");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":4:steps[0].name: a name of 300 characters, longer "
                                     "than 64"));
  const fs::path ok =
      write("ok.yaml", "name: c\nsteps:\n  - kind: soak\n    name: " + std::string(64, 'x') + "\n");
  EXPECT_EQ(load_campaign(ok, sim_bench()).steps.size(), 1U);
}

TEST_F(CampaignFiles, KeyGivenTwiceInAFlowMapIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - kind: align
    name: a
    position: {outer_deg: 0, outer_deg: 5}
)");
  EXPECT_THAT(error_of(p),
              HasSubstr(p.string() + ":5:steps[0].position.outer_deg: key given twice in one "
                                     "map (first at line 5)"));
}

TEST_F(CampaignFiles, SecondDocumentIsRefused) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: soak, name: wait}
---
name: other
)");
  EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":4: a second YAML document"));
}

// A coefficients file of one temperature set for IMU `serial`, with axis x's range `x_range`.
std::string coefficients_text(const std::string& serial = "SIM-0001",
                              const std::string& x_range = "x_min_c: -40, x_max_c: 60") {
  std::string text = "format: bench-coefficients\nversion: 3\nsets:\n  - imu_serial: \"" + serial +
                     "\"\n    kind: temperature\n    source: \"\"\n    axes:\n";
  for (const std::string axis : {"x", "y", "z"}) {
    text += "      - {axis: " + axis + ", k: [1.0e-3, 0, 0, 0], " +
            (axis == "x" ? x_range : "x_min_c: -40, x_max_c: 60") +
            ", rms_residual_mps2: 1.0e-5, max_residual_mps2: 3.0e-5, points: 100}\n";
  }
  return text;
}

// What `bench submit` sends is what the daemon loads: the texts alone, with the files gone.
TEST_F(CampaignFiles, LoadsFromTheTextsItReadWithoutTheDisk) {
  write("coefficients.yaml", coefficients_text());
  write("inc.yaml", "name: inc\nsteps:\n  - kind: soak\n    name: settle\n    duration_s: 60\n");
  const fs::path top = write("top.yaml",
                             "name: top\ncoefficients: coefficients.yaml\nsteps:\n"
                             "  - include: inc.yaml\n");
  const procedures::SourceTexts texts = procedures::read_campaign_files(top);
  EXPECT_EQ(texts.size(), 3U);
  EXPECT_EQ(texts.at((dir_ / "inc.yaml").string()),
            "name: inc\nsteps:\n  - kind: soak\n    name: settle\n    duration_s: 60\n");
  EXPECT_EQ(load_campaign(top, sim_bench()).files, texts);
  fs::remove_all(dir_);
  const Campaign c = load_campaign(top, sim_bench(), texts);
  ASSERT_EQ(c.steps.size(), 1U);
  EXPECT_EQ(procedures::step_name(c.steps[0]), "settle");
  EXPECT_EQ(c.files, texts);

  procedures::SourceTexts missing = texts;
  missing.erase((dir_ / "inc.yaml").string());
  try {
    load_campaign(top, sim_bench(), missing);
    ADD_FAILURE() << "loaded without its include";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no campaign file " + (dir_ / "inc.yaml").string() +
                                    " among the files sent"));
  }
}

// The coefficients file is checked where the campaign is validated (a dry run, benchd's
// submission), as the run would import it, not at the first step of the night.
TEST_F(CampaignFiles, ACoefficientsFileIsCheckedAsTheRunWouldImportIt) {
  const fs::path good = write("good.yaml", coefficients_text());
  const std::string campaign =
      "coefficients: COEFFICIENTS\nsteps:\n  - kind: soak\n"
      "    name: s\n    wait_stable: false\n";
  const auto with = [&](const std::string& name, const std::string& coefficients) {
    std::string text = "name: " + name + "\n" + campaign;
    text.replace(text.find("COEFFICIENTS"), 12, coefficients);
    return write("campaign-" + name + ".yaml", text);
  };
  EXPECT_EQ(load_campaign(with("good", "good.yaml"), sim_bench()).coefficients_file,
            dir_ / "good.yaml");

  // A reversed range: the coefficients file's own line and key.
  write("reversed.yaml", coefficients_text("SIM-0001", "x_min_c: 60, x_max_c: -40"));
  EXPECT_THAT(
      error_of(with("r", "reversed.yaml")),
      HasSubstr((dir_ / "reversed.yaml").string() + ":4:sets[0]: temperature coefficients "
                                                    "of IMU 'SIM-0001': axis x: range 60..-40 "
                                                    "is empty or reversed"));
  write("syntax.yaml", "format: bench-coefficients\nversion: [\n");
  EXPECT_THAT(error_of(with("s", "syntax.yaml")), HasSubstr((dir_ / "syntax.yaml").string() + ":"));
  // Sets of another IMU only: nothing the run could import, named at the campaign's key.
  write("other.yaml", coefficients_text("IMU-0042"));
  const fs::path other = with("o", "other.yaml");
  EXPECT_THAT(error_of(other),
              HasSubstr(other.string() + ":2:coefficients: " + (dir_ / "other.yaml").string() +
                        " holds no coefficients for IMU SIM-0001"));
  // From the texts (benchd's submission) the same.
  procedures::SourceTexts texts = procedures::read_campaign_files(other);
  try {
    load_campaign(other, sim_bench(), texts);
    ADD_FAILURE() << "loaded coefficients of another IMU from texts";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("holds no coefficients for IMU SIM-0001"));
  }
}

// A chain of includes is bounded (the reader recurses once per file): one file beyond the bound is
// refused naming where, one at the bound loads; from texts (benchd's submission) the same.
TEST_F(CampaignFiles, IncludesNestAtMostTheBound) {
  const std::size_t depth = procedures::max_campaign_depth;
  const auto chain = [&](const std::string& prefix, std::size_t files) {
    for (std::size_t i = 1; i < files; ++i) {
      write(prefix + std::to_string(i) + ".yaml", "name: n" + std::to_string(i) +
                                                      "\nsteps:\n  - include: " + prefix +
                                                      std::to_string(i + 1) + ".yaml\n");
    }
    write(prefix + std::to_string(files) + ".yaml",
          "name: leaf\nsteps:\n  - {kind: soak, name: s, wait_stable: false}\n");
    return dir_ / (prefix + "1.yaml");
  };
  const fs::path at_bound = chain("a", depth);
  EXPECT_EQ(load_campaign(at_bound, sim_bench()).steps.size(), 1U);
  EXPECT_EQ(
      load_campaign(at_bound, sim_bench(), procedures::read_campaign_files(at_bound)).steps.size(),
      1U);

  const fs::path beyond = chain("b", depth + 1);
  const std::string last = (dir_ / ("b" + std::to_string(depth) + ".yaml")).string();
  const std::string message = last + ":3:steps[0].include: include of " +
                              (dir_ / ("b" + std::to_string(depth + 1) + ".yaml")).string() +
                              " nested 17 files deep; a campaign nests at most 16 files";
  EXPECT_THAT(error_of(beyond), HasSubstr(message));
  try {
    procedures::read_campaign_files(beyond);
    ADD_FAILURE() << "read a chain beyond the bound";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(message));
  }
}

// Calibration campaigns that share files (each level names the next as both calibrations) are
// loaded once each: 2^15 paths through the web would otherwise be loaded, each file padded to
// 30 kB (minutes); once each, the sixteen files take a moment.
TEST_F(CampaignFiles, CalibrationsThatShareFilesAreLoadedOnce) {
  const std::size_t levels = procedures::max_campaign_depth - 1;
  const std::string padding = "description: \"" + std::string(30000, 'x') + "\"\n";
  const std::string steps =
      "steps:\n  - {kind: calibrate-temperature, name: t}\n  - {kind: calibrate-slope, name: l}\n";
  for (std::size_t i = 1; i <= levels; ++i) {
    const std::string next = "w" + std::to_string(i + 1) + ".yaml";
    write(
        "w" + std::to_string(i) + ".yaml",
        "name: w" + std::to_string(i) + "\n" + padding +
            (i < levels ? "calibrations: {temperature: " + next + ", slope: " + next + "}\n" : "") +
            steps);
  }
  const fs::path top = write("web.yaml",
                             "name: web\ncalibrations: {temperature: w1.yaml, slope: w1.yaml}\n"
                             "steps:\n  - {kind: soak, name: s, wait_stable: false}\n");
  const Campaign c = load_campaign(top, sim_bench());
  EXPECT_EQ(c.files.size(), levels + 1);
  EXPECT_EQ(load_campaign(top, sim_bench(), c.files).files.size(), levels + 1);
  EXPECT_EQ(procedures::read_campaign_files(top).size(), levels + 1);
}

TEST_F(CampaignFiles, AnIncludeThatIsNoFileOrTooLongIsRefused) {
  const fs::path fifo = dir_ / "fifo.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THAT(error_of(write("a.yaml", "name: a\nsteps:\n  - include: fifo.yaml\n")),
              HasSubstr(fifo.string() + ": is a FIFO"));
  // Each file under its own limit, the first two together over the campaign's.
  const std::string padding(devices::max_text_file_bytes - 100, '#');
  std::string steps = "name: big\nsteps:\n";
  for (const char* name : {"b1.yaml", "b2.yaml", "b3.yaml"}) {
    write(name, padding + "\nname: part\nsteps:\n  - kind: soak\n    name: " + name +
                    "\n    wait_stable: false\n");
    steps += std::string("  - include: ") + name + "\n";
  }
  EXPECT_THAT(error_of(write("big.yaml", steps)),
              HasSubstr("b2.yaml: takes the campaign's files over their limit of 2097152 bytes"));
}

// A file that is no campaign (a password file, a key) is refused without a line of it in the
// message: the message names the place and what was expected. The same for a device profile.
TEST_F(CampaignFiles, ErrorsQuoteNoLineOfAFileThatIsNoCampaign) {
  const std::vector<std::pair<std::string, std::string>> secrets{
      {"root:$6$salt$secrethash1:20228:0:99999:7:::\ndaemon:*:20228:0:99999:7:::\n", "secrethash1"},
      {"root: $6$salt$secrethash2:20228:0:99999:7:::\n", "secrethash2"},
      {"api_key: 9f8e7d6c5b4a39281706\n", "9f8e7d6c5b4a39281706"},
      {"-----BEGIN OPENSSH PRIVATE KEY-----\nb3BlbnNzaC1rZXktdjEAAAAA\n",
       "b3BlbnNzaC1rZXktdjEAAAAA"},
      {"name: top\nsteps:\n  - kind: 'root:$6$salt$secrethash3'\n", "secrethash3"},
  };
  std::string bench = test_text::read_text(source_dir / "configs" / "bench.sim.yaml");
  const auto at = bench.find("profile: turntable-3axis");
  ASSERT_NE(at, std::string::npos);
  fs::create_directory_symlink(source_dir / "configs" / "devices", dir_ / "devices");
  for (std::size_t i = 0; i < secrets.size(); ++i) {
    const auto& [text, secret] = secrets[i];
    const fs::path file = write("secret" + std::to_string(i) + ".yaml", text);
    ::chmod(file.c_str(), 0600);
    const std::string campaign_error = error_of(file);
    EXPECT_THAT(campaign_error, HasSubstr(file.string() + ":"));
    EXPECT_THAT(campaign_error, testing::Not(HasSubstr(secret))) << campaign_error;
    EXPECT_THAT(campaign_error, testing::Not(HasSubstr("root:"))) << campaign_error;

    std::string with_profile = bench;
    with_profile.replace(at, 24, "profile: " + file.string());
    const fs::path bench_file = write("bench" + std::to_string(i) + ".yaml", with_profile);
    try {
      devices::config::load_bench_config(bench_file);
      ADD_FAILURE() << "a profile of " << text;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(file.string() + ":"));
      EXPECT_THAT(e.what(), testing::Not(HasSubstr(secret))) << e.what();
    }
  }
}

// --- The characterisation steps (docs/campaigns.md, docs/characterisation.md) ---

/// The body axis that is up at a table position: C_n^b times the ENU up.
Eigen::Vector3d up_of(const Position& p) {
  return alignment::dcm_from_euler({p.outer_rad, p.middle_rad, p.inner_rad}).transpose() *
         Eigen::Vector3d::UnitZ();
}

// The table angles are multiples of 45 deg converted once, so an up direction is its exact
// value to a few ulps of the products of sines and cosines.
constexpr double direction_tolerance = 1e-12;

/// How many of `positions` have `direction` up.
std::size_t count_up(const std::vector<Position>& positions, const Eigen::Vector3d& direction) {
  return static_cast<std::size_t>(std::count_if(
      positions.begin(), positions.end(),
      [&](const Position& p) { return (up_of(p) - direction).norm() < direction_tolerance; }));
}

/// The six body axes, + and -.
std::vector<Eigen::Vector3d> axis_directions() {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < 3; ++i) {
    for (const double sign : {1.0, -1.0})
      out.push_back(sign * Eigen::Vector3d::Unit(i));
  }
  return out;
}

TEST(CharacterisationSchemes, SixPositionsPutEachAxisUpAndDownOnce) {
  const std::vector<Position> six = procedures::multiposition_scheme(6);
  ASSERT_EQ(six.size(), 6U);
  for (const Eigen::Vector3d& d : axis_directions())
    EXPECT_EQ(count_up(six, d), 1U) << d.transpose();
}

TEST(CharacterisationSchemes, EighteenPositionsAddTheTwelveDiagonalsBetweenTheAxes) {
  const std::vector<Position> scheme = procedures::multiposition_scheme(18);
  ASSERT_EQ(scheme.size(), 18U);
  std::vector<Eigen::Vector3d> expected = axis_directions();
  // (+-1, +-1, 0) / sqrt 2 and its permutations: the midpoints of the cube's twelve edges.
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      for (const double si : {1.0, -1.0}) {
        for (const double sj : {1.0, -1.0}) {
          expected.push_back((si * Eigen::Vector3d::Unit(i) + sj * Eigen::Vector3d::Unit(j)) /
                             std::sqrt(2.0));
        }
      }
    }
  }
  ASSERT_EQ(expected.size(), 18U);
  // Each expected direction once among 18 positions: all distinct, none missing.
  for (const Eigen::Vector3d& d : expected)
    EXPECT_EQ(count_up(scheme, d), 1U) << d.transpose();
}

TEST(CharacterisationSchemes, TwentyFourPositionsAreTheSixAtFourHeadings) {
  const std::vector<Position> scheme = procedures::multiposition_scheme(24);
  ASSERT_EQ(scheme.size(), 24U);
  for (const Eigen::Vector3d& d : axis_directions()) {
    EXPECT_EQ(count_up(scheme, d), 4U) << d.transpose();
    std::vector<double> headings_deg;
    for (const Position& p : scheme) {
      if ((up_of(p) - d).norm() < direction_tolerance)
        headings_deg.push_back(std::round(p.outer_rad / deg));
    }
    std::sort(headings_deg.begin(), headings_deg.end());
    EXPECT_THAT(headings_deg, ElementsAre(0.0, 90.0, 180.0, 270.0)) << d.transpose();
  }
}

TEST(CharacterisationSchemes, OtherCountsHaveNoScheme) {
  for (const std::size_t n : {0, 1, 5, 7, 12, 19, 25})
    EXPECT_TRUE(procedures::multiposition_scheme(n).empty()) << n;
}

TEST(CharacterisationSchemes, RateRunsPutZThenYThenXUp) {
  const std::vector<Position> scheme = procedures::rate_scheme();
  ASSERT_EQ(scheme.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    const Eigen::Vector3d expected = Eigen::Vector3d::Unit(static_cast<Eigen::Index>(2 - i));
    EXPECT_LT((up_of(scheme[i]) - expected).norm(), direction_tolerance) << i;
  }
}

TEST(ShippedCampaigns, ImuCalibrationIsTheTumbleTheRateRunsTwoRecordsAndTurnOns) {
  const Campaign c = load_campaign(shipped / "imu-calibration.yaml", sim_bench());
  ASSERT_EQ(c.steps.size(), 5U);
  const auto& tumble = step<MultipositionCalibrationStep>(c, 0);
  EXPECT_EQ(tumble.positions, 18U);
  EXPECT_DOUBLE_EQ(tumble.preheat_s, 3600.0);
  EXPECT_DOUBLE_EQ(tumble.dwell_s, 300.0);
  const auto& rate = step<RateCalibrationStep>(c, 1);
  EXPECT_DOUBLE_EQ(rate.rate_dps, 10.0);
  EXPECT_EQ(rate.revolutions, 4U);
  EXPECT_DOUBLE_EQ(rate.preheat_s, 0.0);
  const auto& allan = step<StaticRecordStep>(c, 2);
  EXPECT_EQ(allan.start, Start::warm);
  EXPECT_DOUBLE_EQ(allan.duration_s, 14400.0);
  EXPECT_THAT(allan.cluster_times_s, ElementsAre(1.0, 100.0, 1000.0));
  const auto& warmup = step<StaticRecordStep>(c, 3);
  EXPECT_EQ(warmup.start, Start::cold);
  EXPECT_DOUBLE_EQ(warmup.cold_soak_s, 14400.0);
  EXPECT_DOUBLE_EQ(warmup.warmup_band_ug, 20.0);
  const auto& turn_on = step<SeriesStep>(c, 4);
  EXPECT_EQ(turn_on.repeats, 6U);

  const procedures::BenchSetup& bench = sim_bench();
  const procedures::Plan plan = procedures::make_plan(c, bench);
  ASSERT_EQ(plan.steps.size(), 5U);
  std::vector<std::size_t> units;
  for (const auto& s : plan.steps)
    units.push_back(s.units);
  EXPECT_THAT(units, ElementsAre(18U, 6U, 1U, 1U, 6U));
  EXPECT_EQ(plan.units, 32U);

  // The duration from the steps, with the plan's model of the bench (procedures/plan.hpp): a
  // move takes its slowest axis' distance at the rate limit, a ramp to it and back, and the
  // settle time; the chamber ramps at its limit from the safe set point and is stable after its
  // stable time, once per step (all five at 20 C).
  const devices::TurntableLimits& table = bench.turntable_limits;
  const devices::ChamberLimits& chamber = bench.chamber_limits;
  Position at;
  const auto move = [&](const Position& to) {
    const std::array<double, 3> from{at.outer_rad, at.middle_rad, at.inner_rad};
    const std::array<double, 3> target{to.outer_rad, to.middle_rad, to.inner_rad};
    double slowest = 0.0;
    for (std::size_t i = 0; i < 3; ++i) {
      const devices::AxisLimits& a = table.axes[i];
      double d = std::abs(target[i] - from[i]);
      if (a.continuous) d = std::abs(std::remainder(target[i] - from[i], 2.0 * std::numbers::pi));
      if (d > 0.0) {
        slowest = std::max(slowest, d / a.max_rate + a.max_rate / a.max_accel +
                                        std::chrono::duration<double>(a.settle_time).count());
      }
    }
    at = to;
    return slowest;
  };
  const double stable_s = std::chrono::duration<double>(chamber.stable_time).count();
  double expected_s =
      std::abs(20.0 - chamber.safe_set_point_c) / (chamber.max_ramp_c_per_min / 60.0) +
      5.0 * stable_s;
  expected_s += tumble.preheat_s;
  for (const Position& p : procedures::multiposition_scheme(tumble.positions))
    expected_s += move(p) + tumble.dwell_s;
  expected_s += rate.preheat_s;
  for (std::size_t run = 0; run < 6; ++run) {
    // Whole turns, and the ramp up and down at the outer axis' acceleration with 1 s to drain.
    expected_s += move(procedures::rate_scheme()[run / 2]) +
                  static_cast<double>(rate.revolutions) * 360.0 / rate.rate_dps +
                  2.0 * rate.rate_dps * deg / table.axes[0].max_accel + 1.0;
  }
  expected_s += move(allan.position) + allan.preheat_s + allan.duration_s;
  expected_s += move(warmup.position) + warmup.cold_soak_s + warmup.duration_s;
  for (std::size_t trial = 0; trial < 6; ++trial) {
    expected_s += move(turn_on.positions[0]) + turn_on.restart_off_s + turn_on.preheat_s +
                  turn_on.align.duration_s;
  }
  // The same sums in another order: a few ulps of 15 h.
  EXPECT_NEAR(plan.estimated_s, expected_s, 1e-6);
  // The waits alone are 54,924 s; moves, ramps and the chamber's stable times come on top.
  EXPECT_GT(plan.estimated_s, 54924.0);
  EXPECT_THAT(procedures::format_plan(plan),
              HasSubstr("total: 32 trials and records, about " +
                        procedures::format_duration(expected_s) + " on the bench\n"));
}

TEST_F(CampaignFiles, CharacterisationStepsLoadInSiUnits) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: calibrate-static-multiposition, name: m, positions: 24, ambient_c: 25, preheat_s: 600, dwell_s: 120}
  - {kind: calibrate-rate, name: r, rate_dps: 15, revolutions: 3, ambient_c: 30, preheat_s: 0}
  - kind: static-record
    name: warm
    start: warm
    position: {outer_deg: 30, middle_deg: 10}
    ambient_c: 25
    preheat_s: 900
    duration_s: 7200
    cluster_times_s: [1, 10, 800]
    averaging_s: 60
  - {kind: static-record, name: cold, start: cold, cold_soak_s: 3600, duration_s: 1800, warmup_band_ug: 15}
)");
  const Campaign c = load_campaign(p, sim_bench());
  ASSERT_EQ(c.steps.size(), 4U);
  const auto& m = step<MultipositionCalibrationStep>(c, 0);
  EXPECT_EQ(m.name, "m");
  EXPECT_EQ(m.positions, 24U);
  EXPECT_DOUBLE_EQ(m.ambient_c, 25.0);
  EXPECT_DOUBLE_EQ(m.preheat_s, 600.0);
  EXPECT_DOUBLE_EQ(m.dwell_s, 120.0);
  const auto& r = step<RateCalibrationStep>(c, 1);
  EXPECT_DOUBLE_EQ(r.rate_dps, 15.0);
  EXPECT_EQ(r.revolutions, 3U);
  EXPECT_DOUBLE_EQ(r.ambient_c, 30.0);
  EXPECT_DOUBLE_EQ(r.preheat_s, 0.0);
  const auto& w = step<StaticRecordStep>(c, 2);
  EXPECT_EQ(w.start, Start::warm);
  EXPECT_NEAR(w.position.outer_rad, 30 * deg, angle_tolerance_rad);
  EXPECT_NEAR(w.position.middle_rad, 10 * deg, angle_tolerance_rad);
  EXPECT_DOUBLE_EQ(w.position.inner_rad, 0.0);
  EXPECT_DOUBLE_EQ(w.ambient_c, 25.0);
  EXPECT_DOUBLE_EQ(w.preheat_s, 900.0);
  EXPECT_DOUBLE_EQ(w.duration_s, 7200.0);
  EXPECT_THAT(w.cluster_times_s, ElementsAre(1.0, 10.0, 800.0));
  EXPECT_DOUBLE_EQ(w.averaging_s, 60.0);
  const auto& k = step<StaticRecordStep>(c, 3);
  EXPECT_EQ(k.start, Start::cold);
  EXPECT_DOUBLE_EQ(k.cold_soak_s, 3600.0);
  EXPECT_DOUBLE_EQ(k.duration_s, 1800.0);
  EXPECT_DOUBLE_EQ(k.warmup_band_ug, 15.0);
}

TEST_F(CampaignFiles, CharacterisationStepDefaults) {
  const fs::path p = write("c.yaml", R"(name: c
steps:
  - {kind: calibrate-static-multiposition, name: m}
  - {kind: calibrate-rate, name: r}
  - {kind: static-record, name: s}
)");
  const Campaign c = load_campaign(p, sim_bench());
  ASSERT_EQ(c.steps.size(), 3U);
  const auto& m = step<MultipositionCalibrationStep>(c, 0);
  EXPECT_EQ(m.positions, 6U);
  EXPECT_DOUBLE_EQ(m.ambient_c, 20.0);
  EXPECT_DOUBLE_EQ(m.preheat_s, 3600.0);
  EXPECT_DOUBLE_EQ(m.dwell_s, 300.0);
  const auto& r = step<RateCalibrationStep>(c, 1);
  EXPECT_DOUBLE_EQ(r.rate_dps, 10.0);
  EXPECT_EQ(r.revolutions, 2U);
  EXPECT_DOUBLE_EQ(r.ambient_c, 20.0);
  EXPECT_DOUBLE_EQ(r.preheat_s, 3600.0);
  const auto& s = step<StaticRecordStep>(c, 2);
  EXPECT_EQ(s.start, Start::warm);
  EXPECT_DOUBLE_EQ(s.position.outer_rad, 0.0);
  EXPECT_DOUBLE_EQ(s.position.middle_rad, 0.0);
  EXPECT_DOUBLE_EQ(s.position.inner_rad, 0.0);
  EXPECT_DOUBLE_EQ(s.ambient_c, 20.0);
  EXPECT_DOUBLE_EQ(s.preheat_s, 1800.0);
  EXPECT_DOUBLE_EQ(s.duration_s, 3600.0);
  EXPECT_TRUE(s.cluster_times_s.empty());
  EXPECT_DOUBLE_EQ(s.warmup_band_ug, 10.0);
  EXPECT_DOUBLE_EQ(s.averaging_s, 100.0);
}

TEST_F(CampaignFiles, BadCharacterisationKeysAreRefusedNamingTheKey) {
  // Each case: the step (on line 3), then where and what the message says after "FILE:3:steps[0]".
  const std::vector<std::pair<std::string, std::string>> cases{
      {"{kind: calibrate-static-multiposition, name: m, positions: 5}",
       ".positions: 5 positions: the schemes are 6 (each axis up and down), 18 and 24; fewer than "
       "six cannot separate the twelve parameters"},
      {"{kind: calibrate-static-multiposition, name: m, positions: 7}",
       ".positions: 7 positions: the schemes are 6"},
      {"{kind: calibrate-static-multiposition, name: m, positions: 12}",
       ".positions: 12 positions: the schemes are 6"},
      {"{kind: calibrate-static-multiposition, name: m, dwell: 300}", ".dwell: unknown key"},
      // A dwell of less than a sample (and one of a few) would pass here and fail at night.
      {"{kind: calibrate-static-multiposition, name: m, dwell_s: 0.001}",
       ".dwell_s: dwell_s 0.001 s is shorter than 10 s: a position's mean needs at least 10 s and "
       "100 samples (the IMU's 200 Hz)"},
      {"{kind: calibrate-static-multiposition, name: m, dwell_s: 9.9}",
       ".dwell_s: dwell_s 9.9 s is shorter than 10 s"},
      {"{kind: calibrate-static-multiposition, name: m, revolutions: 2}",
       ".revolutions: unknown key"},
      {"{kind: calibrate-rate, name: r, rate_dps: 0.5}",
       ".rate_dps: 0.5 deg/s is outside 1..20 deg/s (the outer axis' rate limit)"},
      {"{kind: calibrate-rate, name: r, rate_dps: 25}",
       ".rate_dps: 25 deg/s is outside 1..20 deg/s (the outer axis' rate limit)"},
      {"{kind: calibrate-rate, name: r, revolutions: 0}", ".revolutions: 0 is out of range 1..100"},
      {"{kind: calibrate-rate, name: r, rate: 10}", ".rate: unknown key"},
      {"{kind: static-record, name: s, duration_s: 900, cluster_times_s: [10, 101]}",
       ".cluster_times_s[1]: a cluster time of 101 s needs a record of at least 909 s (nine "
       "clusters); duration_s is 900 s"},
      {"{kind: static-record, name: s, duration_s: 1000, averaging_s: 600}",
       ".averaging_s: averaging_s 600 s needs a record of at least two means: duration_s is "
       "1000 s"},
      // The default averaging_s (100 s) with a record too short for two means: at the step.
      {"{kind: static-record, name: s, duration_s: 150}",
       ": averaging_s 100 s needs a record of at least two means: duration_s is 150 s"},
      {"{kind: static-record, name: s, start: warm, warmup_band_ug: 20}",
       ".warmup_band_ug: the warm-up time is read from a cold record (start: cold)"},
      // A record is warm by default.
      {"{kind: static-record, name: s, warmup_band_ug: 20}",
       ".warmup_band_ug: the warm-up time is read from a cold record (start: cold)"},
      {"{kind: static-record, name: s, start: cold, warmup_band_ug: 0}",
       ".warmup_band_ug: 0 micro-g is outside (0, 10000]"},
      {"{kind: static-record, name: s, start: cold, preheat_s: 600}",
       ".preheat_s: a cold record starts at power-on, without a preheat"},
      {"{kind: static-record, name: s, start: warm, cold_soak_s: 600}",
       ".cold_soak_s: a warm record has no unpowered soak"},
      {"{kind: static-record, name: s, start: restart}",
       ".start: a static record starts cold or warm"},
      {"{kind: static-record, name: s, cluster_time_s: [1]}", ".cluster_time_s: unknown key"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& [text, expected] = cases[i];
    const fs::path p =
        write("c" + std::to_string(i) + ".yaml", "name: c\nsteps:\n  - " + text + "\n");
    EXPECT_THAT(error_of(p), HasSubstr(p.string() + ":3:steps[0]" + expected)) << text;
  }
}

TEST_F(CampaignFiles, CharacterisationStepsNeedTheChamberTheTurntableAndThePower) {
  const std::vector<std::pair<std::string, std::string>> kinds{
      {"calibrate-static-multiposition", "a multi-position calibration"},
      {"calibrate-rate", "a rate calibration"},
      {"static-record", "a static record"},
  };
  const std::vector<std::pair<bool procedures::BenchSetup::*, std::string>> devices{
      {&procedures::BenchSetup::has_chamber, "the chamber"},
      {&procedures::BenchSetup::has_turntable, "the turntable"},
      {&procedures::BenchSetup::has_power, "the IMU power switch (devices.power)"},
  };
  for (const auto& [kind, what] : kinds) {
    const fs::path p =
        write(kind + ".yaml", "name: c\nsteps:\n  - {kind: " + kind + ", name: s}\n");
    for (const auto& [present, device] : devices) {
      procedures::BenchSetup bench = sim_bench();
      bench.*present = false;
      EXPECT_THAT(error_of(p, bench),
                  HasSubstr(p.string() + ":3:steps[0].kind: " + what + " needs " + device +
                            ", and the bench config " + bench.file + " has none"))
          << kind << " without " << device;
    }
  }
}

TEST_F(CampaignFiles, ASchemeBeyondTheTableRangeIsRefusedAtItsStep) {
  // The six-position scheme pitches to +-90 deg: a middle axis of +-60 deg cannot reach it.
  procedures::BenchSetup bench = sim_bench();
  bench.turntable_limits.axes[1].min_rad = -60 * deg;
  bench.turntable_limits.axes[1].max_rad = 60 * deg;
  const fs::path p =
      write("c.yaml", "name: c\nsteps:\n  - {kind: calibrate-static-multiposition, name: m}\n");
  const std::string msg = error_of(p, bench);
  EXPECT_THAT(msg, HasSubstr(p.string() + ":3:steps[0].kind: "));
  EXPECT_THAT(msg, HasSubstr("middle"));
}

}  // namespace

// A characterisation record whose mean input is not the nominal one is refused, never fitted:
// a base that moved, a table that did not reach its position or its rate.
TEST(CharacterisationRecords, AnInputOffItsNominalIsAFaultThatSaysWhy) {
  const Eigen::Vector3d g(0.0, 0.0, alignment::g0);
  const double tolerance = procedures::max_static_force_error_g * alignment::g0;
  // The triad's own errors (k ~ 6e-5: 60 micro-g) are far inside the tolerance.
  EXPECT_EQ(
      procedures::input_fault(g * (1.0 + 6e-5), g, tolerance, "specific force", "g", alignment::g0),
      "");
  // A tilt does not change the magnitude; a base accelerating by 2 milli-g does.
  const std::string fault =
      procedures::input_fault(g + Eigen::Vector3d(0.0, 0.0, 2e-3 * alignment::g0), g, tolerance,
                              "specific force", "g", alignment::g0);
  EXPECT_THAT(fault, testing::HasSubstr("specific force is 0.002 g from the"));
  EXPECT_THAT(fault, testing::HasSubstr("the base moved"));
  // A rate run at 9.9 deg/s instead of 10 is a table that did not reach its rate.
  const Eigen::Vector3d w(0.0, 0.0, 10.0 * alignment::deg);
  EXPECT_NE(procedures::input_fault(w * 0.99, w, procedures::max_rate_run_error * w.norm(), "rate",
                                    "deg/s", alignment::deg),
            "");
  EXPECT_EQ(procedures::input_fault(w * (1.0 + 3e-5), w, procedures::max_rate_run_error * w.norm(),
                                    "rate", "deg/s", alignment::deg),
            "");
}
