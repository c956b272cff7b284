#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "alignment/warmup.hpp"

/// The enumerations that campaign files, the store, the reports and the command line spell out,
/// each with its one table of names: to_string() and from_name() read the same table, so a
/// name is written once and an enumerator without a name fails to compile (names_cover()).

namespace procedures {

/// How a series' trials start: the paper's two cases, and the short restart between them.
enum class Start {
  cold,     ///< IMU unpowered and soaked to ambient, then powered and aligned at once
  warm,     ///< IMU powered for a preheat time, then aligned
  restart,  ///< a warm IMU switched off for a while, then powered and aligned at once
};

/// What a trial's samples are corrected with before alignment (the columns of a report).
enum class CompensationSet {
  none,               ///< raw samples
  temperature,        ///< eq. 15
  temperature_slope,  ///< eq. 15 and eq. 16
};

/// Calibration kinds a campaign may need.
enum class CoefficientKind { temperature, slope, accelerometer_triad, gyro_triad };

/// Outcome of a trial or one of its alignments (OpenHTF's phase outcomes).
enum class Outcome {
  pass,     ///< aligned, with data of acceptable quality
  fail,     ///< aligned, but outside the accuracy the series asks for
  error,    ///< the bench or the data failed (device fault, frame loss, alignment refused)
  aborted,  ///< stopped by the operator or by the end of the process
};

/// State of a campaign in the store.
enum class CampaignState { running, complete, error, aborted };

/// The name table of an enumeration: `values`, an array of (enumerator, name) pairs in the
/// enumerators' order. Specialised once per enumeration (here, and in the daemon for its queue).
template <typename Enum>
struct EnumNames;

/// An enumeration that has a name table.
template <typename Enum>
concept NamedEnum = std::is_enum_v<Enum> && requires {
  EnumNames<Enum>::values;
};

/// Whether a table names every enumerator 0..n-1 in order (checked where each table stands).
template <typename Enum, std::size_t n>
constexpr bool names_cover(const std::array<std::pair<Enum, const char*>, n>& values) {
  for (std::size_t i = 0; i < n; ++i) {
    if (static_cast<std::size_t>(values[i].first) != i) return false;
  }
  return true;
}

template <>
struct EnumNames<Start> {
  static constexpr std::array values{std::pair{Start::cold, "cold"}, std::pair{Start::warm, "warm"},
                                     std::pair{Start::restart, "restart"}};
};
template <>
struct EnumNames<CompensationSet> {
  /// The names campaign files use.
  static constexpr std::array values{
      std::pair{CompensationSet::none, "none"},
      std::pair{CompensationSet::temperature, "temperature"},
      std::pair{CompensationSet::temperature_slope, "temperature+slope"}};
};
template <>
struct EnumNames<CoefficientKind> {
  static constexpr std::array values{
      std::pair{CoefficientKind::temperature, "temperature"},
      std::pair{CoefficientKind::slope, "slope"},
      std::pair{CoefficientKind::accelerometer_triad, "accelerometer-triad"},
      std::pair{CoefficientKind::gyro_triad, "gyro-triad"}};
};
template <>
struct EnumNames<Outcome> {
  static constexpr std::array values{
      std::pair{Outcome::pass, "PASS"}, std::pair{Outcome::fail, "FAIL"},
      std::pair{Outcome::error, "ERROR"}, std::pair{Outcome::aborted, "ABORTED"}};
};
template <>
struct EnumNames<CampaignState> {
  static constexpr std::array values{
      std::pair{CampaignState::running, "running"}, std::pair{CampaignState::complete, "complete"},
      std::pair{CampaignState::error, "error"}, std::pair{CampaignState::aborted, "aborted"}};
};
template <>
struct EnumNames<alignment::SlopeUse> {
  static constexpr std::array values{
      std::pair{alignment::SlopeUse::applied, "applied"},
      std::pair{alignment::SlopeUse::no_set, "no-set"},
      std::pair{alignment::SlopeUse::ambient_outside, "ambient-outside"},
      std::pair{alignment::SlopeUse::state_unknown, "state-unknown"}};
};
static_assert(names_cover(EnumNames<Start>::values));
static_assert(names_cover(EnumNames<alignment::SlopeUse>::values));
static_assert(names_cover(EnumNames<CompensationSet>::values));
static_assert(names_cover(EnumNames<CoefficientKind>::values));
static_assert(names_cover(EnumNames<Outcome>::values));
static_assert(names_cover(EnumNames<CampaignState>::values));

/// The name of `value` in its table ("?" for a value outside the enumeration).
template <NamedEnum Enum>
constexpr const char* to_string(Enum value) noexcept {
  for (const auto& [v, name] : EnumNames<Enum>::values) {
    if (v == value) return name;
  }
  return "?";
}

/// The enumerator named `text`; nullopt for any other text.
template <NamedEnum Enum>
constexpr std::optional<Enum> from_name(std::string_view text) noexcept {
  for (const auto& [v, name] : EnumNames<Enum>::values) {
    if (text == name) return v;
  }
  return std::nullopt;
}

/// Every name of the table, comma-separated ("cold, warm, restart"): what an error lists.
template <NamedEnum Enum>
std::string known_names() {
  std::string known;
  for (const auto& [v, name] : EnumNames<Enum>::values) {
    known += (known.empty() ? "" : ", ") + std::string(name);
  }
  return known;
}

/// The step kinds as campaign files name them, in the order of the alternatives of
/// procedures::Step (campaign.hpp checks the count).
constexpr std::array<const char*, 8> step_kind_names{"soak",
                                                     "align",
                                                     "series",
                                                     "calibrate-temperature",
                                                     "calibrate-slope",
                                                     "calibrate-static-multiposition",
                                                     "calibrate-rate",
                                                     "static-record"};

}  // namespace procedures
