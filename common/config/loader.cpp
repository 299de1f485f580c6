#include "config/loader.hpp"

#include <cmath>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "config/embedded.hpp"
#include "config/toml_reader.hpp"
#include "control/first_order_plant.hpp"
#include "control/homology.hpp"
#include "control/pseudo_inverse.hpp"
#include "scenario/von_karman.hpp"

namespace mao::config {

using detail::TableReader;
using detail::parse_toml;
using detail::read_regular_file;
using Eigen::Index;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const std::vector<std::string> kLengthUnits{"m", "mm", "um", "arbitrary"};

double unit_in_metres(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "mm") return 1e-3;
  if (unit == "um") return 1e-6;
  return 0.0;  // arbitrary
}

bool is_name(const std::string& name_or_path) {
  return name_or_path.find('/') == std::string::npos &&
         (name_or_path.size() < 5 || name_or_path.substr(name_or_path.size() - 5) != ".toml");
}

struct Text {
  std::string text;
  std::string source;
};

Text read_named(const std::string& name_or_path, const std::vector<detail::EmbeddedFile>& embedded,
                const char* kind) {
  if (is_name(name_or_path)) {
    for (const auto& f : embedded) {
      if (f.name == name_or_path) return {std::string(f.text), "embedded:" + name_or_path};
    }
    std::string known;
    for (const auto& f : embedded) known += (known.empty() ? "" : ", ") + std::string(f.name);
    throw ConfigError(name_or_path, "", "",
                      std::string("no ") + kind + " of that name (known: " + known +
                          "); give a path to a .toml file for others");
  }
  return {read_regular_file(name_or_path, kind), name_or_path};
}

void require_unique(TableReader& reader, const std::vector<std::string>& names,
                    const std::string& what) {
  std::set<std::string> seen;
  for (const auto& n : names) {
    if (!seen.insert(n).second) reader.fail_table(what + " name \"" + n + "\" is used twice");
  }
}

// ---------------------------------------------------------------- profiles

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
  p.length_unit = top.choice("length_unit", kLengthUnits);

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
  require_unique(top, p.axis_names, "axis");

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
  require_unique(top, p.radiator_names, "radiator");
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
  const Text t = read_named(name_or_path, detail::embedded_profiles(), "profile");
  return parse_profile(t.text, t.source);
}

// ---------------------------------------------------------------- scenarios

namespace {

struct ScenarioContext {
  Index m;
  double length_scale;  // scenario length unit -> profile length unit
  double duration_s;
  std::map<std::string, Eigen::VectorXd> directions;
};

Eigen::VectorXd read_direction(TableReader& d, const ScenarioContext& ctx, bool required) {
  const toml::node* n = d.node("direction");
  if (n == nullptr) {
    if (required) d.fail("direction", nullptr, "missing required key");
    return {};
  }
  if (const auto* s = n->as_string()) {
    const auto it = ctx.directions.find(s->get());
    if (it == ctx.directions.end()) {
      std::string known;
      for (const auto& [name, v] : ctx.directions) known += (known.empty() ? "" : ", ") + name;
      d.fail("direction", n, "no such entry in [directions]" +
                                 (known.empty() ? std::string() : " (known: " + known + ")"));
    }
    return it->second;
  }
  return d.vector_from(*n, "direction", ctx.m);
}

std::string default_label(const scenario::DisturbanceComponent& c, const TableReader& d) {
  std::ostringstream s;
  const toml::node* dir = d.raw().get("direction");
  const std::string dir_text =
      dir != nullptr ? (dir->is_string() ? dir->as_string()->get() : std::string("direction")) : "";
  switch (c.kind) {
    case scenario::ComponentKind::kConstant: s << c.amplitude << ' ' << dir_text; break;
    case scenario::ComponentKind::kRamp: s << "ramp " << c.rate_per_s << "/s " << dir_text; break;
    case scenario::ComponentKind::kSine:
      s << "sine " << c.amplitude << " @ " << c.frequency_hz << " Hz " << dir_text;
      break;
    case scenario::ComponentKind::kVonKarman: s << "von Karman"; break;
  }
  return s.str();
}

scenario::DisturbanceComponent read_component(TableReader& d, const ScenarioContext& ctx) {
  scenario::DisturbanceComponent c;
  const std::string kind = d.choice("kind", {"constant", "step", "ramp", "sine", "von-karman"});
  // Times are finite, except an end_s of inf: the component never ends.
  auto read_time = [&d](std::string_view key, double fallback) {
    if (!d.has(key)) return fallback;
    return key == "end_s" ? d.number_or_infinity(key) : d.number(key);
  };
  if (kind == "constant") {
    c.kind = scenario::ComponentKind::kConstant;
    c.start_s = read_time("start_s", 0.0);
    c.end_s = d.number_or_infinity("end_s");
    c.amplitude = d.number("amplitude") * ctx.length_scale;
    c.direction = read_direction(d, ctx, true);
  } else if (kind == "step") {
    c.kind = scenario::ComponentKind::kConstant;
    c.start_s = d.number("start_s");
    c.end_s = read_time("end_s", kInf);
    c.amplitude = d.number("amplitude") * ctx.length_scale;
    c.direction = read_direction(d, ctx, true);
  } else if (kind == "ramp") {
    c.kind = scenario::ComponentKind::kRamp;
    c.start_s = d.number("start_s");
    c.end_s = d.number_or_infinity("end_s");
    c.rate_per_s = d.number("rate_per_s") * ctx.length_scale;
    c.hold_after_end = d.boolean("hold_after_end", true);
    c.direction = read_direction(d, ctx, true);
  } else if (kind == "sine") {
    c.kind = scenario::ComponentKind::kSine;
    c.start_s = read_time("start_s", 0.0);
    c.end_s = read_time("end_s", kInf);
    c.amplitude = d.number("amplitude") * ctx.length_scale;
    c.frequency_hz = d.number("frequency_hz");
    detail::require_positive(d, "frequency_hz", c.frequency_hz);
    c.phase_rad = control::deg_to_rad(d.optional_number("phase_deg").value_or(0.0));
    c.direction = read_direction(d, ctx, true);
  } else {
    c.kind = scenario::ComponentKind::kVonKarman;
    c.start_s = read_time("start_s", 0.0);
    c.end_s = read_time("end_s", kInf);
    scenario::VonKarmanParameters vk;
    vk.rms = 1.0;  // unit series, scaled by `rms` through the direction below
    const double rms = d.number("rms") * ctx.length_scale;
    detail::require_non_negative(d, "rms", rms);
    vk.corner_frequency_hz = d.number("corner_frequency_hz");
    detail::require_positive(d, "corner_frequency_hz", vk.corner_frequency_hz);
    vk.sample_interval_s = d.optional_number("sample_interval_s").value_or(0.01);
    detail::require_positive(d, "sample_interval_s", vk.sample_interval_s);
    const std::uint64_t components = d.unsigned_integer("components", 256);
    if (components > kMaxSeriesComponents) {
      d.fail("components", d.raw().get("components"), "must be at most 100000 sinusoids");
    }
    vk.components = static_cast<int>(components);
    const std::uint64_t seed = d.unsigned_integer("seed", 1);
    vk.duration_s = std::min(c.end_s, ctx.duration_s) - c.start_s;
    if (!(vk.duration_s > 0.0)) d.fail("start_s", d.raw().get("start_s"), "must be before the scenario ends");
    if (vk.duration_s / vk.sample_interval_s > kMaxSeriesSamples) {
      std::ostringstream reason;
      reason << "gives a series of " << vk.duration_s / vk.sample_interval_s << " samples over " << vk.duration_s
             << " s (duration / sample_interval_s): at most 1e7";
      d.fail("sample_interval_s", d.raw().get("sample_interval_s"), reason.str());
    }
    Eigen::VectorXd direction = read_direction(d, ctx, false);
    try {
      if (direction.size() == 0) {
        // Independent series per radiator, each with standard deviation rms.
        c.direction = Eigen::VectorXd::Constant(ctx.m, rms);
        for (Index i = 0; i < ctx.m; ++i) {
          vk.seed = seed + static_cast<std::uint64_t>(i);
          c.series.push_back(scenario::synthesize_von_karman(vk));
        }
      } else {
        c.direction = rms * direction;
        vk.seed = seed;
        c.series.push_back(scenario::synthesize_von_karman(vk));
      }
    } catch (const std::invalid_argument& e) {
      d.fail_table(e.what());
    }
  }
  if (!(c.end_s > c.start_s)) d.fail("end_s", d.raw().get("end_s"), "must be after start_s");
  if (!c.direction.allFinite()) d.fail("direction", d.raw().get("direction"), "must be finite");
  // The largest entry of w this component adds, in the profile's unit.
  const double direction_peak = c.direction.cwiseAbs().maxCoeff();
  switch (c.kind) {
    case scenario::ComponentKind::kConstant:
    case scenario::ComponentKind::kSine:
      detail::require_magnitude(d, "amplitude", std::abs(c.amplitude) * direction_peak,
                                "its largest entry of w (amplitude x direction, in the profile's unit)");
      break;
    case scenario::ComponentKind::kRamp:
      detail::require_magnitude(
          d, "rate_per_s",
          std::abs(c.rate_per_s) * std::max(0.0, std::min(c.end_s, ctx.duration_s) - c.start_s) * direction_peak,
          "its largest entry of w (rate_per_s x time ramped x direction, in the profile's unit)");
      break;
    case scenario::ComponentKind::kVonKarman:
      detail::require_magnitude(d, "rms", direction_peak, "its largest rms entry of w (rms x direction, in the profile's unit)");
      break;
  }
  c.label = d.optional_string("label").value_or(default_label(c, d));
  d.finish();
  return c;
}

// One [[fault]] entry (scenario/fault.hpp): kind, target, window, the kind's
// parameters (kind_spec), an optional id, seed and description.
scenario::Fault read_fault(TableReader& f, std::size_t index, const ScenarioContext& ctx,
                           const control::TelescopeProfile& profile) {
  scenario::Fault fault;
  const std::string kind_name = f.string("kind");
  const auto kind = scenario::fault_kind_from(kind_name);
  if (!kind) f.fail("kind", f.raw().get("kind"), "unknown fault kind (known: " + scenario::known_fault_kinds() + ")");
  fault.kind = *kind;
  const scenario::KindSpec& spec = scenario::kind_spec(fault.kind);
  fault.id = f.optional_string("id").value_or("fault[" + std::to_string(index) + "]");
  if (fault.id.empty() || fault.id.size() > 31) {
    f.fail("id", f.raw().get("id"), "must have 1 to 31 characters (it is the key of its mao_fault instance)");
  }
  fault.description = f.optional_string("description").value_or("");

  // The target: required where it names something; else it may be left out.
  const bool named = spec.target == scenario::TargetClass::kRadiator || spec.target == scenario::TargetClass::kAxis ||
                     spec.target == scenario::TargetClass::kService || spec.target == scenario::TargetClass::kHost;
  const std::string target_text =
      named ? f.string("target") : f.optional_string("target").value_or(scenario::to_string(spec.target));
  try {
    fault.target = scenario::parse_target(target_text, spec.target, profile.radiator_names, profile.axis_names);
  } catch (const std::invalid_argument& e) {
    f.fail("target", f.raw().get("target"), std::string(e.what()) + " (kind " + spec.name + ")");
  }

  // The window on the scenario's clock.
  fault.start_s = f.number("start_s");
  detail::require_non_negative(f, "start_s", fault.start_s);
  if (!(fault.start_s < ctx.duration_s)) {
    std::ostringstream why;
    why << "must be before the scenario ends (duration_s = " << ctx.duration_s << ")";
    f.fail("start_s", f.raw().get("start_s"), why.str());
  }
  const bool has_end = f.has("end_s");
  const bool has_duration = f.has("duration_s");
  if (spec.instant) {
    if (has_end || has_duration) {
      f.fail(has_end ? "end_s" : "duration_s", f.raw().get(has_end ? "end_s" : "duration_s"),
             std::string("kind ") + spec.name + " is instantaneous (it happens once, at start_s): no end_s or duration_s");
    }
    fault.end_s = fault.start_s;
  } else {
    if (has_end == has_duration) {
      f.fail_table(std::string("fault ") + spec.name + " needs exactly one of end_s (inf: until the scenario ends) or duration_s");
    }
    if (has_end) {
      fault.end_s = f.number_or_infinity("end_s");
      if (!(fault.end_s > fault.start_s)) f.fail("end_s", f.raw().get("end_s"), "must be after start_s (a bad window)");
    } else {
      const double d = f.number("duration_s");
      detail::require_positive(f, "duration_s", d);
      fault.end_s = fault.start_s + d;
    }
  }

  for (const auto& p : spec.params) {
    double v = p.fallback;
    if (fault.kind == scenario::FaultKind::kFeedNonFinite && p.slot == scenario::Param::kAmount) {
      if (f.has(p.key)) {
        const std::string text = f.choice(p.key, {"nan", "inf", "-inf"});
        v = text == "nan" ? std::numeric_limits<double>::quiet_NaN() : (text == "inf" ? kInf : -kInf);
      }
      fault.set(p.slot, v);
      continue;
    }
    if (p.required) {
      v = f.number(p.key);
    } else if (auto given = f.optional_number(p.key)) {
      v = *given;
    } else {
      fault.set(p.slot, v);
      continue;
    }
    switch (p.rule) {
      case scenario::ParamRule::kAny: break;
      case scenario::ParamRule::kPositive: detail::require_positive(f, p.key, v); break;
      case scenario::ParamRule::kNonNegative: detail::require_non_negative(f, p.key, v); break;
      case scenario::ParamRule::kProbability:
        if (!(v > 0.0 && v <= 1.0)) f.fail(p.key, f.raw().get(p.key), "must be a probability in (0, 1]");
        break;
      case scenario::ParamRule::kAtLeastOne:
        if (!(v >= 1.0)) f.fail(p.key, f.raw().get(p.key), "must be >= 1");
        break;
      case scenario::ParamRule::kCountPositive:
        if (!(v >= 1.0) || v != std::floor(v)) f.fail(p.key, f.raw().get(p.key), "must be an integer >= 1");
        break;
    }
    if (p.length) {
      v *= ctx.length_scale;
      detail::require_magnitude(f, p.key, v, "in the profile's unit it");
    }
    fault.set(p.slot, v);
  }
  if (fault.kind == scenario::FaultKind::kFeedSpikes && (f.has("every") == f.has("probability"))) {
    f.fail_table("fault feed-spikes needs exactly one of every (every N-th sample) or probability");
  }
  if (spec.seeded) fault.seed = f.unsigned_integer("seed", 1);
  f.finish();
  return fault;
}

}  // namespace

scenario::Scenario parse_scenario(const std::string& text, const std::string& source,
                                  const control::TelescopeProfile& profile) {
  const toml::table root = parse_toml(text, source);
  TableReader top(root, source, "");
  const std::string name = top.string("name");
  const std::string description = top.optional_string("description").value_or("");
  const std::string unit = top.choice("length_unit", kLengthUnits);
  ScenarioContext ctx{};
  ctx.m = profile.radiator_count();
  const double scenario_unit = unit_in_metres(unit);
  const double profile_unit = unit_in_metres(profile.length_unit);
  if ((scenario_unit == 0.0) != (profile_unit == 0.0)) {
    top.fail("length_unit", root.get("length_unit"),
             "cannot be converted to the profile's length unit \"" + profile.length_unit +
                 "\" (profile '" + profile.name + "'); 'arbitrary' only pairs with 'arbitrary'");
  }
  ctx.length_scale = scenario_unit == 0.0 ? 1.0 : scenario_unit / profile_unit;

  ctx.duration_s = top.number("duration_s");
  detail::require_positive(top, "duration_s", ctx.duration_s);
  const auto radiators = static_cast<double>(top.number("radiator_count"));
  if (radiators != static_cast<double>(ctx.m)) {
    top.fail("radiator_count", root.get("radiator_count"),
             "profile '" + profile.name + "' has " + std::to_string(ctx.m) + " radiators");
  }

  if (auto directions = top.optional_table("directions")) {
    for (auto&& [key, value] : directions->raw()) {
      const std::string k(key.str());
      directions->node(k);
      ctx.directions[k] = directions->vector_from(value, k, ctx.m);
    }
    directions->finish();
  }

  std::vector<scenario::DisturbanceComponent> components;
  for (auto& d : top.array_of_tables("disturbance", false)) components.push_back(read_component(d, ctx));

  std::vector<scenario::ElevationPoint> elevation;
  {
    TableReader e = top.table("elevation");
    if (e.has("constant_deg") == e.has("track")) {
      e.fail_table("give exactly one of constant_deg = <deg> or track = [[t_s, deg], ...]");
    }
    if (e.has("constant_deg")) {
      const double deg = e.number("constant_deg");
      elevation.push_back({0.0, control::deg_to_rad(deg)});
    } else {
      const toml::node& track = e.required_node("track");
      const auto* a = track.as_array();
      if (a == nullptr || a->empty()) e.fail("track", &track, "must be an array of [t_s, deg] pairs");
      for (std::size_t k = 0; k < a->size(); ++k) {
        const Eigen::VectorXd point = e.vector_from(*a->get(k), "track[" + std::to_string(k) + "]", 2);
        if (k > 0 && !(point(0) > elevation.back().t_s)) {
          e.fail("track", &track, "times must increase strictly (entry " + std::to_string(k) + ")");
        }
        elevation.push_back({point(0), control::deg_to_rad(point(1))});
      }
    }
    e.finish();
  }

  Eigen::VectorXd sigma = Eigen::VectorXd::Zero(ctx.m);
  std::uint64_t noise_seed = 1;
  if (auto noise = top.optional_table("noise")) {
    const toml::node& s = noise->required_node("sigma");
    if (s.is_number()) {
      sigma.setConstant(noise->number("sigma"));
    } else {
      sigma = noise->vector_from(s, "sigma", ctx.m);
    }
    for (Index i = 0; i < ctx.m; ++i) {
      if (!std::isfinite(sigma(i)) || sigma(i) < 0.0) noise->fail("sigma", &s, "must be finite and >= 0");
    }
    sigma *= ctx.length_scale;
    detail::require_magnitude(*noise, "sigma", sigma.maxCoeff(), "in the profile's unit it");
    noise_seed = noise->unsigned_integer("seed", 1);
    noise->finish();
  }
  std::vector<scenario::Fault> faults;
  {
    auto entries = top.array_of_tables("fault", false);
    std::map<std::string, std::size_t> ids;
    for (std::size_t k = 0; k < entries.size(); ++k) {
      faults.push_back(read_fault(entries[k], k, ctx, profile));
      if (const auto [it, fresh] = ids.emplace(faults.back().id, k); !fresh) {
        entries[k].fail("id", entries[k].raw().get("id"),
                        "is used by fault[" + std::to_string(it->second) + "] too: fault ids are unique");
      }
    }
  }
  top.finish();
  try {
    return scenario::Scenario(name, description, ctx.duration_s, ctx.m, std::move(components),
                              std::move(elevation), sigma, noise_seed, std::move(faults));
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source, "", "", e.what());
  }
}

scenario::Scenario load_scenario(const std::string& name_or_path,
                                 const control::TelescopeProfile& profile) {
  const Text t = read_named(name_or_path, detail::embedded_scenarios(), "scenario");
  return parse_scenario(t.text, t.source, profile);
}

namespace {
// A TOML offset date-time as UTC ns; local date-times are refused (which
// time zone would they be in?).
std::int64_t utc_ns(TableReader& reader, std::string_view key) {
  const toml::node& n = reader.required_node(key);
  const auto* dt = n.as_date_time();
  if (dt == nullptr) reader.fail(key, &n, "must be a date-time such as 2026-12-13T19:00:00+09:00");
  const toml::date_time& v = dt->get();
  if (!v.offset) reader.fail(key, &n, "needs its UTC offset (Z or +09:00): a local time is ambiguous");
  using namespace std::chrono;
  const auto date = year{v.date.year} / month{v.date.month} / day{v.date.day};
  if (!date.ok()) reader.fail(key, &n, "is not a calendar date");
  const auto t = sys_days{date} + hours{v.time.hour} + minutes{v.time.minute} + seconds{v.time.second} +
                 nanoseconds{v.time.nanosecond} - minutes{v.offset->minutes};
  return duration_cast<nanoseconds>(t.time_since_epoch()).count();
}
}  // namespace

control::OffsetSchedule parse_offset_schedule(const std::string& text, const std::string& source,
                                              const control::TelescopeProfile& profile) {
  const toml::table root = parse_toml(text, source);
  TableReader top(root, source, "");
  const std::string unit = top.choice("length_unit", kLengthUnits);
  const double file_unit = unit_in_metres(unit);
  const double profile_unit = unit_in_metres(profile.length_unit);
  if ((file_unit == 0.0) != (profile_unit == 0.0)) {
    top.fail("length_unit", root.get("length_unit"),
             "cannot be converted to the profile's length unit \"" + profile.length_unit + "\" (profile '" +
                 profile.name + "')");
  }
  const double scale = file_unit == 0.0 ? 1.0 : file_unit / profile_unit;
  std::vector<control::ScheduledOffset> entries;
  for (auto& entry : top.array_of_tables("offset", true)) {
    control::ScheduledOffset e{utc_ns(entry, "from"), Eigen::VectorXd::Zero(profile.radiator_count())};
    if (!entries.empty() && e.from_ns <= entries.back().from_ns) {
      entry.fail("from", entry.raw().get("from"), "must be after the previous entry's time");
    }
    TableReader epl = entry.table("epl");
    for (auto&& [key, value] : epl.raw()) {
      const std::string name(key.str());
      const auto it = std::find(profile.radiator_names.begin(), profile.radiator_names.end(), name);
      if (it == profile.radiator_names.end()) {
        std::string known;
        for (const auto& r : profile.radiator_names) known += (known.empty() ? "" : ", ") + r;
        epl.fail(name, &value, "no radiator of that name in profile '" + profile.name + "' (known: " + known + ")");
      }
      const double v = epl.number(name);
      detail::require_magnitude(epl, name, v * scale, "in the profile's unit it");
      e.offset(it - profile.radiator_names.begin()) = v * scale;
    }
    epl.finish();
    entry.finish();
    entries.push_back(std::move(e));
  }
  top.finish();
  try {
    return control::OffsetSchedule(profile.radiator_count(), std::move(entries));
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source, "offset", "", e.what());
  }
}

control::OffsetSchedule load_offset_schedule(const std::string& path, const control::TelescopeProfile& profile) {
  return parse_offset_schedule(read_regular_file(path, "EPL offset schedule"), path, profile);
}

double metres_per_unit(const std::string& length_unit) {
  if (length_unit == "arbitrary") return 1.0;
  const double m = unit_in_metres(length_unit);
  if (m == 0.0) throw ConfigError("", "length_unit", "\"" + length_unit + "\"", "unknown length unit");
  return m;
}

std::vector<std::string> embedded_profile_names() {
  std::vector<std::string> out;
  for (const auto& f : detail::embedded_profiles()) out.emplace_back(f.name);
  return out;
}

std::vector<std::string> embedded_scenario_names() {
  std::vector<std::string> out;
  for (const auto& f : detail::embedded_scenarios()) out.emplace_back(f.name);
  return out;
}

}  // namespace mao::config
