#pragma once
// The paper's figure for a run CSV: five stacked panels against time -
// (1) w, (2) q, (3) v, (4) u with +-u_bar dotted, (5) xi_hat - as a gnuplot
// script written beside the CSV.

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "control/length_unit.hpp"

namespace mao::report {

// " [mm]" after an axis label; "" for kArbitrary.
std::string axis_unit(control::LengthUnit unit);

struct RunFigure {
  std::string title;
  control::LengthUnit length_unit = control::LengthUnit::kArbitrary;  // kArbitrary: no unit on the axes
  std::vector<std::string> radiator_names;  // m
  std::vector<std::string> axis_names;      // n
  Eigen::VectorXd saturation_limit;         // u_bar, n
};

// Writes `script` that reads `csv_name` and draws `png_name` (both relative
// to the script's folder). Throws std::runtime_error when it cannot write.
void write_run_figure_script(const std::filesystem::path& script, const std::string& csv_name,
                             const std::string& png_name, const RunFigure& figure);

}  // namespace mao::report
