#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "config/limits.hpp"
#include "config/scenario_parts.hpp"
#include "control/homology.hpp"
#include "scenario/von_karman.hpp"

namespace mao::config::detail {

using Eigen::Index;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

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

}  // namespace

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

}  // namespace mao::config::detail
