#pragma once

#include <string_view>

namespace alignment {

/// Why an alignment or a fit could not give a result. The numerical code never throws for
/// these: it returns them, and the caller turns them into an error message.
enum class Status {
  ok,
  invalid_config,      ///< the configuration itself is inconsistent
  empty_input,         ///< no samples or points at all
  too_short,           ///< fewer samples than the window or the coarse split needs
  irregular_interval,  ///< the sample interval is not constant (a gap or a duplicate)
  non_finite,          ///< a NaN or an infinity in the input
  not_static,          ///< mean specific force or rate does not look like a base at rest
  no_heading,          ///< the horizontal Earth rate is too small (too close to a pole)
  too_few_distinct,    ///< fewer distinct points (or observations) than a fit or statistic needs
  ill_conditioned,     ///< a fit's normal matrix is too badly conditioned to trust
};

/// One-line English description of a status.
constexpr std::string_view describe(Status s) {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::invalid_config:
      return "the alignment configuration is inconsistent";
    case Status::empty_input:
      return "no input data";
    case Status::too_short:
      return "too few samples for the configured window";
    case Status::irregular_interval:
      return "the sample interval is not constant";
    case Status::non_finite:
      return "the input holds a NaN or an infinite value";
    case Status::not_static:
      return "the data does not look like a base at rest";
    case Status::no_heading:
      return "the horizontal Earth rate is too small to find north";
    case Status::too_few_distinct:
      return "too few distinct points or observations for the fit";
    case Status::ill_conditioned:
      return "the fit is ill-conditioned";
  }
  return "unknown status";
}

}  // namespace alignment
