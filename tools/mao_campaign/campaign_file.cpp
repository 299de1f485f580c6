#include "campaign_file.hpp"

#include <fstream>
#include <regex>
#include <sstream>
#include <toml++/toml.h>

#include "config/config_error.hpp"
#include "config/loader.hpp"
#include "config/toml_reader.hpp"

namespace mao::campaign {

namespace fs = std::filesystem;
using config::ConfigError;
using config::detail::TableReader;

namespace {

const std::vector<std::string> kLengthUnits{"m", "mm", "um", "arbitrary"};

std::vector<std::string> string_array(TableReader& t, std::string_view key, const toml::node& n) {
  const auto* a = n.as_array();
  std::vector<std::string> out;
  if (a == nullptr || a->empty()) t.fail(key, &n, "must be a non-empty array of strings");
  for (const auto& e : *a) {
    const auto* s = e.as_string();
    if (s == nullptr) t.fail(key, &n, "must be an array of strings");
    out.push_back(s->get());
  }
  return out;
}

CounterRef counter(TableReader& t, std::string_view key, const toml::node& n) {
  const auto* s = n.as_string();
  if (s == nullptr) t.fail(key, &n, "must be a string component.field");
  try {
    return parse_counter(s->get());
  } catch (const std::invalid_argument& e) {
    t.fail(key, &n, e.what());
  }
}

double length(TableReader& t, std::string_view key, double metres_per_unit) {
  const double v = t.number(key);
  if (v < 0.0) t.fail(key, t.raw().get(key), "must be >= 0");
  return v * metres_per_unit;
}

double seconds(TableReader& t, std::string_view key) {
  const double v = t.number(key);
  if (v < 0.0) t.fail(key, t.raw().get(key), "must be >= 0");
  return v;
}

// The keys of [defaults] and [scenario.expect]; `over` is what a scenario
// inherits.
ExpectSpec read_expect(TableReader& t, double metres_per_unit, ExpectSpec over) {
  if (t.has("holds")) over.holds = t.choice("holds", {"none", "controller", "actuator"});
  if (over.holds && *over.holds == "none") over.holds = std::string();
  if (t.has("hold_bound_s")) over.hold_bound_s = seconds(t, "hold_bound_s");
  if (t.has("jump_max")) over.jump_max_m = length(t, "jump_max", metres_per_unit);
  if (t.has("recovery_time_s")) over.recovery_time_s = seconds(t, "recovery_time_s");
  if (t.has("recovery_tolerance")) over.recovery_tolerance_m = length(t, "recovery_tolerance", metres_per_unit);
  if (t.has("honesty_grace_s")) over.honesty_grace_s = seconds(t, "honesty_grace_s");
  if (auto honest = t.optional_table("honest")) {
    std::vector<HonestyRule> rules;
    for (auto&& [k, v] : honest->raw()) {
      const std::string component(k.str());
      const auto* s = v.as_string();
      if (s == nullptr) honest->fail(component, &v, "must be a regular expression (string) over the status text");
      try {
        std::regex check(s->get(), std::regex::ECMAScript);
      } catch (const std::regex_error& e) {
        honest->fail(component, &v, std::string("not a regular expression: ") + e.what());
      }
      honest->node(component);
      rules.push_back({component, s->get()});
    }
    honest->finish();
    over.honesty = rules;
  }
  if (auto ends = t.optional_table("end_states")) {
    std::vector<EndStateRule> rules;
    for (auto&& [k, v] : ends->raw()) {
      const std::string label(k.str());
      auto states = string_array(*ends, label, v);
      for (const auto& s : states) {
        if (s != "STANDBY" && s != "ENABLED" && s != "FAULT") {
          ends->fail(label, &v, "'" + s + "' is not a lifecycle state (STANDBY, ENABLED, FAULT)");
        }
      }
      ends->node(label);
      rules.push_back({label, states});
    }
    ends->finish();
    over.end_states = rules;
  }
  if (t.has("accounting")) {
    std::vector<AccountingRule> rules;
    for (auto& a : t.array_of_tables("accounting", false)) {
      AccountingRule rule;
      rule.sent = counter(a, "sent", a.required_node("sent"));
      rule.received = counter(a, "received", a.required_node("received"));
      if (const auto* c = a.node("counted")) {
        const auto* arr = c->as_array();
        if (arr == nullptr) a.fail("counted", c, "must be an array of component.field strings");
        for (const auto& e : *arr) rule.counted.push_back(counter(a, "counted", e));
      }
      rule.tolerance = a.has("tolerance") ? seconds(a, "tolerance") : 0.0;
      a.finish();
      rules.push_back(rule);
    }
    over.accounting = rules;
  }
  return over;
}

std::string read_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw ConfigError(path.string(), "", "",
                      fs::exists(path, ec) ? "is not a regular file, not a campaign file" : "cannot open campaign file: no such file");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw ConfigError(path.string(), "", "", "cannot read campaign file");
  return text.str();
}

}  // namespace

Campaign load_campaign(const fs::path& path) { return parse_campaign(read_file(path), path); }

Campaign parse_campaign(const std::string& text, const fs::path& path) {
  toml::table root;
  try {
    root = toml::parse(text, path.string());
  } catch (const toml::parse_error& e) {
    throw ConfigError(path.string(), "", "", std::string(e.description()), static_cast<int>(e.source().begin.line),
                      static_cast<int>(e.source().begin.column));
  }
  TableReader t(root, path.string(), "");
  Campaign c;
  c.file = path;
  c.name = t.string("name");
  c.description = t.optional_string("description").value_or("");
  c.length_unit = t.choice("length_unit", kLengthUnits);
  const double mpu = config::metres_per_unit(c.length_unit);
  if (t.has("delivery_allowance_s")) c.delivery_allowance_s = seconds(t, "delivery_allowance_s");
  ExpectSpec defaults;
  if (auto d = t.optional_table("defaults")) {
    defaults = read_expect(*d, mpu, defaults);
    d->finish();
  }
  const fs::path folder = fs::absolute(path).parent_path();
  for (auto& s : t.array_of_tables("scenario", true)) {
    CampaignScenario sc;
    sc.name = s.string("name");
    for (const auto& other : c.scenarios) {
      if (other.name == sc.name) s.fail("name", s.raw().get("name"), "a second scenario of this name");
    }
    const fs::path file = s.string("scenario");
    sc.scenario_file = file.is_absolute() ? file : folder / file;
    std::error_code ec;
    if (!fs::is_regular_file(sc.scenario_file, ec)) {
      s.fail("scenario", s.raw().get("scenario"), "no scenario file " + sc.scenario_file.string());
    }
    // A profile path (with a '/' or ".toml") is relative to this file, as the
    // scenario; a name is one of the profiles built in.
    sc.profile = s.string("profile");
    if (sc.profile.find('/') != std::string::npos || fs::path(sc.profile).extension() == ".toml") {
      const fs::path p = sc.profile;
      sc.profile = (p.is_absolute() ? p : folder / p).lexically_normal().string();
    }
    sc.rate_hz = s.number("rate_hz");
    if (!(sc.rate_hz > 0.0 && sc.rate_hz <= 1000.0)) s.fail("rate_hz", s.raw().get("rate_hz"), "must be in (0, 1000] Hz");
    if (s.has("duration_s")) {
      sc.duration_s = s.number("duration_s");
      if (!(*sc.duration_s > 0.0 && *sc.duration_s <= 3600.0)) {
        s.fail("duration_s", s.raw().get("duration_s"), "must be in (0, 3600] s");
      }
    }
    if (s.has("sensor")) sc.sensor = s.choice("sensor", {"simulated", "correlator"});
    if (s.has("drive")) sc.drive = s.choice("drive", {"simulated", "cosmos"});
    if (s.has("site")) {
      const fs::path site = s.string("site");
      sc.site = (site.is_absolute() ? site : folder / site).lexically_normal();
      if (!fs::is_regular_file(sc.site, ec)) s.fail("site", s.raw().get("site"), "no site file " + sc.site.string());
      if (sc.sensor != "simulated" || sc.drive != "simulated") {
        s.fail("site", s.raw().get("site"),
               "a scenario on a site's hosts runs the simulated sensor and drive (the emulators across hosts: "
               "deploy/run-hosts.sh --instruments)");
      }
    }
    sc.expect = defaults;
    if (auto e = s.optional_table("expect")) {
      sc.expect = read_expect(*e, mpu, defaults);
      e->finish();
    }
    s.finish();
    c.scenarios.push_back(std::move(sc));
  }
  t.finish();
  return c;
}

Expectations expectations_for(const ExpectSpec& spec, double period_s, double heartbeat_s, double delivery_allowance_s) {
  Expectations e;
  e.period_s = period_s;
  e.epl_deadline_s = 1.5 * period_s;  // the controller's default --epl-deadline
  e.delivery_allowance_s = delivery_allowance_s;
  e.holds = spec.holds.value_or("");
  e.hold_bound_s = spec.hold_bound_s.value_or(e.holds == "actuator" ? 2.0 * period_s : 1.5 * period_s);
  e.jump_max_m = spec.jump_max_m.value_or(-1.0);
  e.recovery_time_s = spec.recovery_time_s.value_or(-1.0);
  e.recovery_tolerance_m = spec.recovery_tolerance_m.value_or(0.0);
  e.honesty_grace_s = spec.honesty_grace_s.value_or(2.0 * period_s + heartbeat_s);
  if (spec.honesty) e.honesty = *spec.honesty;
  if (spec.end_states) e.end_states = *spec.end_states;
  if (spec.accounting) e.accounting = *spec.accounting;
  return e;
}

}  // namespace mao::campaign
