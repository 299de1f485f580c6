#include <cmath>
#include <limits>
#include <sstream>

#include "config/scenario_parts.hpp"

namespace mao::config::detail {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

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

}  // namespace mao::config::detail
