#include "config/scenario_file.hpp"

#include <cmath>
#include <map>

#include "config/parse_common.hpp"
#include "config/scenario_parts.hpp"
#include "control/homology.hpp"

namespace mao::config {

using detail::TableReader;
using detail::parse_toml;
using Eigen::Index;

scenario::Scenario parse_scenario(const std::string& text, const std::string& source,
                                  const control::TelescopeProfile& profile) {
  const toml::table root = parse_toml(text, source);
  TableReader top(root, source, "");
  const std::string name = top.string("name");
  const std::string description = top.optional_string("description").value_or("");
  detail::ScenarioContext ctx{};
  ctx.m = profile.radiator_count();
  ctx.length_scale = detail::length_scale_to(top, profile, "; 'arbitrary' only pairs with 'arbitrary'");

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
  for (auto& d : top.array_of_tables("disturbance", false)) components.push_back(detail::read_component(d, ctx));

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
      faults.push_back(detail::read_fault(entries[k], k, ctx, profile));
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
  const detail::NamedText t = detail::read_named(name_or_path, detail::embedded_scenarios(), "scenario");
  return parse_scenario(t.text, t.source, profile);
}

}  // namespace mao::config
