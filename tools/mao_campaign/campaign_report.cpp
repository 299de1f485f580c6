#include "campaign_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace mao::campaign {

namespace {

std::string seconds(double s) {
  if (std::isnan(s)) return "not back";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g s", s);
  return buf;
}

std::string recovery_text(const ScenarioOutcome& o) {
  std::string out;
  for (const double t : o.recovery_times_s) {
    if (!out.empty()) out += ", ";
    out += seconds(t);
  }
  return out.empty() ? "-" : out;
}

std::string cell(const Verdict& v) {
  if (!v.applicable) return "n/a";
  return std::string(v.pass ? "PASS " : "**FAIL** ") + v.measured_text + " (bound " + v.bound_text + ")";
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string number(double v) {
  if (std::isnan(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

const std::vector<std::string>& invariant_names() {
  static const std::vector<std::string> names{"limits", "freshness", "hold",    "jump",
                                              "recovery", "accounting", "honesty", "end_state"};
  return names;
}

bool campaign_passed(const std::vector<ScenarioOutcome>& outcomes) {
  for (const auto& o : outcomes) {
    if (o.skipped) continue;
    if (!o.error.empty()) return false;
    for (const auto& v : o.verdicts) {
      if (v.applicable && !v.pass) return false;
    }
  }
  return true;
}

std::string markdown_report(const std::string& campaign, const std::string& description,
                            const std::vector<ScenarioOutcome>& outcomes) {
  std::ostringstream md;
  md << "# Campaign " << campaign << "\n\n";
  if (!description.empty()) md << description << "\n\n";
  std::size_t failed = 0, skipped = 0;
  for (const auto& o : outcomes) {
    bool bad = !o.error.empty();
    for (const auto& v : o.verdicts) bad |= v.applicable && !v.pass;
    failed += (!o.skipped && bad) ? 1 : 0;
    skipped += o.skipped ? 1 : 0;
  }
  md << "Result: **" << (campaign_passed(outcomes) ? "PASS" : "FAIL") << "** - " << outcomes.size() << " scenarios, "
     << failed << " failed, " << skipped << " skipped.\n\n";
  md << "| scenario | faults |";
  for (const auto& n : invariant_names()) md << " " << n << " |";
  md << " recovery time |\n|---|---|";
  for (std::size_t i = 0; i < invariant_names().size(); ++i) md << "---|";
  md << "---|\n";
  for (const auto& o : outcomes) {
    md << "| " << o.name << " | " << o.faults << " |";
    if (o.skipped || !o.error.empty()) {
      const std::string why = o.skipped ? "SKIPPED: " + o.skip_reason : "**ERROR**: " + o.error;
      for (std::size_t i = 0; i < invariant_names().size(); ++i) md << " " << (i == 0 ? why : "") << " |";
      md << " - |\n";
      continue;
    }
    for (const auto& v : o.verdicts) md << " " << cell(v) << " |";
    md << " " << recovery_text(o) << " |\n";
  }
  md << "\n## Details\n\n";
  for (const auto& o : outcomes) {
    if (o.skipped) continue;
    md << "- **" << o.name << "**" << (o.wall_s > 0 ? " (" + seconds(o.wall_s) + " wall)" : "") << "\n";
    if (!o.error.empty()) md << "  - error: " << o.error << "\n";
    for (const auto& v : o.verdicts) {
      md << "  - " << v.invariant << ": " << (v.applicable ? (v.pass ? "pass" : "FAIL") : "n/a") << " - " << v.detail
         << "\n";
    }
  }
  return md.str();
}

std::string csv_report(const std::vector<ScenarioOutcome>& outcomes) {
  std::ostringstream csv;
  csv << "scenario,faults,status";
  for (const auto& n : invariant_names()) csv << "," << n << "," << n << "_measured," << n << "_bound";
  csv << ",recovery_time_s\n";
  for (const auto& o : outcomes) {
    csv << csv_field(o.name) << "," << csv_field(o.faults) << ","
        << (o.skipped ? "skipped" : (!o.error.empty() ? "error" : "run"));
    for (std::size_t i = 0; i < invariant_names().size(); ++i) {
      if (i >= o.verdicts.size()) {
        csv << ",,,";
        continue;
      }
      const auto& v = o.verdicts[i];
      csv << "," << (v.applicable ? (v.pass ? "pass" : "fail") : "n/a") << "," << number(v.measured) << ","
          << number(v.bound);
    }
    std::string rec;
    for (const double t : o.recovery_times_s) {
      if (!rec.empty()) rec += ";";
      rec += number(t);
    }
    csv << "," << csv_field(rec) << "\n";
  }
  return csv.str();
}

}  // namespace mao::campaign
