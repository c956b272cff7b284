#include "procedures/verdict.hpp"

#include <algorithm>
#include <cmath>

namespace procedures {

ErrorStatistics error_statistics(std::span<const double> errors_deg) {
  ErrorStatistics s;
  s.n = errors_deg.size();
  if (s.n == 0) return s;
  double sum = 0.0;
  for (const double e : errors_deg) {
    sum += e;
    s.max_abs_deg = std::max(s.max_abs_deg, std::abs(e));
  }
  s.mean_deg = sum / static_cast<double>(s.n);
  if (s.n < 2) return s;
  // Two passes: the sum of squares about the mean, not sum(e^2) - n mean^2, which loses digits
  // when the errors share an offset much larger than their spread.
  double squares = 0.0;
  for (const double e : errors_deg) {
    squares += (e - s.mean_deg) * (e - s.mean_deg);
  }
  s.precision_deg = std::sqrt(squares / static_cast<double>(s.n - 1));
  return s;
}

Outcome series_verdict(const ErrorStatistics& statistics, double accuracy_deg) {
  const bool pass = statistics.n > 0 && std::abs(statistics.mean_deg) <= accuracy_deg &&
                    (statistics.n < 2 || statistics.precision_deg <= accuracy_deg);
  return pass ? Outcome::pass : Outcome::fail;
}

Outcome row_outcome(const TrialRecord& trial, CompensationSet set) {
  if (trial.outcome == Outcome::error || trial.outcome == Outcome::aborted) return trial.outcome;
  const auto alignment = std::find_if(trial.alignments.begin(), trial.alignments.end(),
                                      [&](const auto& a) { return a.compensation == set; });
  return alignment == trial.alignments.end() ? Outcome::error : alignment->outcome;
}

Outcome series_verdict(std::span<const TrialRecord> trials, CompensationSet set,
                       double accuracy_deg) {
  std::vector<double> errors;
  for (const TrialRecord& trial : trials) {
    if (row_outcome(trial, set) != Outcome::pass) continue;
    for (const AlignmentRecord& a : trial.alignments) {
      if (a.compensation == set) {
        errors.push_back(a.heading_error_deg);
        break;
      }
    }
  }
  return series_verdict(error_statistics(errors), accuracy_deg);
}

}  // namespace procedures
