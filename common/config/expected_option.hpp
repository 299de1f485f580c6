#pragma once
// maoctl's and mao-monitor's --expect / --site (service/expected.hpp), one
// declaration for both: the components a status reader expects to hear.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "config/site.hpp"
#include "service/expected.hpp"

namespace mao::config {

struct ExpectedOption {
  std::string list;  // --expect a,b,c | none
  std::string site;  // --site FILE

  // Adds --expect and --site (exclusive) to `app`; `scope` starts their help
  // (e.g. "status: ").
  void add_to(CLI::App& app, const std::string& scope = "") {
    auto* expect = app.add_option(
        "--expect", list,
        scope + "the components that should be there, a,b,c (\"none\": only those heard); a silent one is MISSING "
                "(default: the loop's five services, " +
            service::join_names(service::default_expected_components()) + ")");
    app.add_option("--site", site, scope + "expect the service instances of this site file (deploy/sites/*.toml)")
        ->excludes(expect);
  }

  // The components expected. Throws std::invalid_argument (a bad --expect
  // entry, named) or config::ConfigError (the site file, with its position).
  std::vector<std::string> resolve() const {
    if (!list.empty()) return service::parse_expected_components(list);
    if (!site.empty()) return load_site(site).status_components();
    return service::default_expected_components();
  }
};

}  // namespace mao::config
