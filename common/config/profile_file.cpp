#include "config/profile_file.hpp"

#include <limits>
#include <optional>

#include "config/parse_common.hpp"
#include "control/first_order_plant.hpp"
#include "control/homology.hpp"
#include "control/pseudo_inverse.hpp"

namespace mao::config {

using detail::TableReader;
using detail::parse_toml;
using Eigen::Index;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct AxisRead {
  std::string name;
  double time_constant_s, ki, kp, ka, saturation, travel, step_min, step_max, slew;
};

// sample_interval_s: the profile's nominal period, for the default slew limit.
AxisRead read_axis(TableReader& a, double sample_interval_s) {
  AxisRead out{};
  out.name = a.string("name");
  a.optional_string("description");
  out.time_constant_s = a.number("time_constant_s");
  detail::require_positive(a, "time_constant_s", out.time_constant_s);
  out.ki = a.number("integral_gain_per_s");
  detail::require_positive(a, "integral_gain_per_s", out.ki);
  out.kp = a.number("proportional_gain");
  detail::require_non_negative(a, "proportional_gain", out.kp);
  if (auto ka = a.optional_number("anti_windup_gain")) {
    detail::require_non_negative(a, "anti_windup_gain", *ka);
    out.ka = *ka;
  } else {
    if (!(out.kp > 0.0)) {
      a.fail("proportional_gain", a.raw().get("proportional_gain"),
             "anti_windup_gain defaults to 1/proportional_gain, which needs it > 0; "
             "give anti_windup_gain explicitly");
    }
    out.ka = 1.0 / out.kp;
  }
  out.saturation = a.number("saturation_limit");
  detail::require_positive(a, "saturation_limit", out.saturation);
  out.travel = a.optional_number_or_infinity("travel_limit").value_or(kInf);
  detail::require_positive(a, "travel_limit", out.travel);
  if (out.saturation > out.travel) {
    a.fail("saturation_limit", a.raw().get("saturation_limit"),
           "must not exceed travel_limit (" + detail::value_text(*a.raw().get("travel_limit")) + ")");
  }
  out.step_min = a.optional_number("step_min").value_or(0.0);
  detail::require_non_negative(a, "step_min", out.step_min);
  out.step_max = a.optional_number_or_infinity("step_max").value_or(kInf);
  if (!(out.step_max > out.step_min)) {
    a.fail("step_max", a.raw().get("step_max"), "must exceed step_min");
  }
  // Default: the per-command step limit at the nominal period, so a flood of
  // commands moves the drive no faster than the controller at its own rate.
  if (auto slew = a.optional_number_or_infinity("slew_limit_per_s")) {  // inf: no slew limit
    detail::require_positive(a, "slew_limit_per_s", *slew);
    out.slew = *slew;
  } else {
    out.slew = out.step_max / sample_interval_s;
  }
  a.finish();
  return out;
}


}  // namespace

control::TelescopeProfile parse_profile(const std::string& text, const std::string& source) {
  const toml::table root = parse_toml(text, source);
  TableReader top(root, source, "");
  control::TelescopeProfile p;
  p.source = source;
  p.name = top.string("name");
  p.description = top.optional_string("description").value_or("");
  p.length_unit = detail::read_length_unit(top);

  TableReader controller = top.table("controller");
  p.sample_interval_s = controller.number("sample_interval_s");
  detail::require_positive(controller, "sample_interval_s", p.sample_interval_s);
  if (controller.has("discretisation")) {
    p.discretisation = controller.choice("discretisation", {"exact-zoh", "forward-euler"}) == "exact-zoh"
                           ? control::Discretisation::kExactZoh
                           : control::Discretisation::kForwardEuler;
  }
  controller.finish();

  auto axes = top.array_of_tables("axis", true);
  const auto n = static_cast<Index>(axes.size());
  p.time_constant_s.resize(n);
  p.gains.integral.resize(n);
  p.gains.proportional.resize(n);
  p.gains.anti_windup.resize(n);
  p.saturation_limit.resize(n);
  p.travel_limit.resize(n);
  p.step_min.resize(n);
  p.step_max.resize(n);
  p.slew_limit_per_s.resize(n);
  for (Index i = 0; i < n; ++i) {
    const AxisRead a = read_axis(axes[static_cast<std::size_t>(i)], p.sample_interval_s);
    p.axis_names.push_back(a.name);
    p.time_constant_s(i) = a.time_constant_s;
    p.gains.integral(i) = a.ki;
    p.gains.proportional(i) = a.kp;
    p.gains.anti_windup(i) = a.ka;
    p.saturation_limit(i) = a.saturation;
    p.travel_limit(i) = a.travel;
    p.step_min(i) = a.step_min;
    p.step_max(i) = a.step_max;
    p.slew_limit_per_s(i) = a.slew;
  }
  detail::require_unique(top, p.axis_names, "axis");

  TableReader homology = top.table("homology");
  const std::string model = homology.choice("model", {"zero", "sine", "table"});
  p.homology_id = homology.string("id");
  Eigen::VectorXd table_elevation_rad;
  std::optional<double> calibration_rad;
  if (model == "table") {
    const Eigen::VectorXd deg = homology.vector("elevation_deg");
    table_elevation_rad = deg.unaryExpr([](double d) { return control::deg_to_rad(d); });
  }
  if (model == "sine") {
    if (auto cal = homology.optional_number("calibration_elevation_deg")) {
      calibration_rad = control::deg_to_rad(*cal);
    }
  }
  homology.finish();

  auto radiators = top.array_of_tables("radiator", true);
  const auto m = static_cast<Index>(radiators.size());
  if (m < n) {
    top.fail("radiator", top.raw().get("radiator"),
             "there are " + std::to_string(m) + " radiators for " + std::to_string(n) +
                 " axes: M needs at least as many radiators as axes");
  }
  p.measurement_matrix.resize(m, n);
  Eigen::VectorXd amplitude(m), phase_rad(m), offset(m);
  Eigen::MatrixXd table_values(m, std::max<Index>(table_elevation_rad.size(), 1));
  for (Index r = 0; r < m; ++r) {
    TableReader& rad = radiators[static_cast<std::size_t>(r)];
    p.radiator_names.push_back(rad.string("name"));
    rad.optional_string("description");
    p.measurement_matrix.row(r) = rad.vector("measurement_row", n).transpose();
    if (model == "sine") {
      amplitude(r) = rad.number("homology_amplitude");
      phase_rad(r) = rad.number("homology_phase_deg");
      phase_rad(r) = control::deg_to_rad(phase_rad(r));
      offset(r) = rad.number("homology_offset");
    } else if (model == "table") {
      table_values.row(r) = rad.vector("homology_values", table_elevation_rad.size()).transpose();
    }
    rad.finish();
  }
  detail::require_unique(top, p.radiator_names, "radiator");
  top.finish();

  try {
    control::require_full_column_rank(p.measurement_matrix, "measurement matrix M");
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source, "radiator[*].measurement_row", "", e.what());
  }
  try {
    if (model == "zero") {
      p.homology = std::make_shared<control::ZeroHomology>(m);
    } else if (model == "sine") {
      p.homology = std::make_shared<control::SineHomology>(amplitude, phase_rad, offset, calibration_rad);
    } else {
      p.homology = std::make_shared<control::TabulatedHomology>(table_elevation_rad, table_values);
    }
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source, "homology", "", e.what());
  }
  // The controller's own validation, so that a profile that loads also runs.
  try {
    control::AwpiController check(p.awpi_config());
    control::FirstOrderPlant plant(p.time_constant_s);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source, "", "", e.what());
  }
  return p;
}

control::TelescopeProfile load_profile(const std::string& name_or_path) {
  const detail::NamedText t = detail::read_named(name_or_path, detail::embedded_profiles(), "profile");
  return parse_profile(t.text, t.source);
}

}  // namespace mao::config
