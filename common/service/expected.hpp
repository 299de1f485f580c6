#pragma once
// Which components a status reader expects to hear (pure: std only).
// maoctl status and mao-monitor report an expected component that has sent
// no status as MISSING (README, "Safety"): a crashed service's status writer
// is gone, so a reader started after the crash hears nothing from it, and
// silence must not read as "every component live".
//
// Where the list comes from, in order:
//   --expect a,b,c   the names given ("none": expect nothing, report only
//                    what is heard);
//   --site FILE      the site's service instances (config::Site::
//                    status_components; mao-site passes it as --expect to the
//                    maoctl and mao-monitor instances it generates);
//   neither          the loop's five services, default_expected_components().

#include <set>
#include <string>
#include <vector>

namespace mao::service {

// actuator, controller, homology, scenario-player, sensor-bridge (sorted).
const std::vector<std::string>& default_expected_components();

// An --expect value: comma-separated component names ([a-z0-9-], 1..31
// characters, not starting with '-'), or "none" for an empty list. Sorted,
// each once. Throws std::invalid_argument naming the entry that is wrong
// (empty, a bad character, too long, given twice).
std::vector<std::string> parse_expected_components(const std::string& list);

// The expected names that are not in `heard`, in `expected`'s order.
std::vector<std::string> missing_components(const std::vector<std::string>& expected,
                                            const std::set<std::string>& heard);

// "a, b, c".
std::string join_names(const std::vector<std::string>& names);

}  // namespace mao::service
