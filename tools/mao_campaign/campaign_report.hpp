#pragma once
// A campaign's results table, as markdown (report.md) and CSV (report.csv):
// one row per scenario - its faults, each invariant's PASS / FAIL with the
// measured value and the bound, the recovery time - then, in the markdown,
// what each failure measured and where. Pure: strings in, strings out.

#include <string>
#include <vector>

#include "checkers.hpp"

namespace mao::campaign {

struct ScenarioOutcome {
  std::string name;
  std::string faults;  // the fault summaries, "; "-separated
  bool skipped = false;
  std::string skip_reason;  // e.g. a network fault: needs the multi-host harness
  std::string error;        // the run itself failed (a service would not start, no record)
  std::vector<Verdict> verdicts;
  std::vector<double> recovery_times_s;  // per fault, NaN: not back
  double wall_s = 0.0;
};

// The invariant names in table order (check_all's).
const std::vector<std::string>& invariant_names();

std::string markdown_report(const std::string& campaign, const std::string& description,
                            const std::vector<ScenarioOutcome>& outcomes);
std::string csv_report(const std::vector<ScenarioOutcome>& outcomes);

// True when no scenario failed an applicable invariant or had an error
// (skipped scenarios do not fail the campaign; they are listed as skipped).
bool campaign_passed(const std::vector<ScenarioOutcome>& outcomes);

}  // namespace mao::campaign
