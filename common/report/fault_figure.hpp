#pragma once
// The figure of one fault-campaign scenario: (1) the recorded command u per
// axis against the batch simulator's, (2) the largest |u - u_sim| on a log
// scale with the recovery tolerance, each with the fault windows shaded and
// named. Written as a gnuplot script beside its data file, whose
// whitespace-separated columns are t, u_1..u_n, u_sim_1..u_sim_n, |du|max.

#include <filesystem>
#include <string>
#include <vector>

#include "control/length_unit.hpp"

namespace mao::report {

struct FaultWindowBox {
  double start_s = 0.0, end_s = 0.0;
  std::string label;  // e.g. "process-kill service:controller"
};

struct FaultFigure {
  std::string title;
  control::LengthUnit length_unit = control::LengthUnit::kArbitrary;  // of the values in the data file (kArbitrary: no unit shown)
  std::vector<std::string> axis_names;
  std::vector<FaultWindowBox> windows;
  double tolerance = 0.0;         // drawn in panel (2) when > 0
  double t_min = 0.0, t_max = 0.0;
};

// Throws std::runtime_error when the script cannot be written.
void write_fault_figure_script(const std::filesystem::path& script, const std::string& data_name,
                               const std::string& png_name, const FaultFigure& figure);

}  // namespace mao::report
