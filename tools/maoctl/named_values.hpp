#pragma once
// Values an operator types per axis or per radiator, always by name:
// `--offsets Z=-0.0102,X=0.01275`, `--ki Z=1.57,X=1.57`, `c=0,t=1e-4,...`.
// A list taken by position once moved COSMOS 22.6 mm (the help said x,z, the
// actuator took Z,X: issue 24), so a value without its name is refused. The
// names are the running service's own, from its status detail
// (node/axis_names.hpp), so they are the profile it loaded, not one maoctl
// guesses. Standard library only.

#include <string>
#include <vector>

namespace mao::maoctl {

struct NamedValue {
  std::string name;
  double value = 0.0;
};

// The tokens of one option (split at ','): each NAME=VALUE with a finite
// number and each name once. Throws std::invalid_argument naming `option`
// and the token: a token without a name (a positional value), not a number,
// not finite, a name given twice. `example` shows the form expected
// ("Z=-0.0102,X=0.01275").
std::vector<NamedValue> parse_named(const std::string& option, const std::vector<std::string>& tokens,
                                    const std::string& example);

// The values in the order of `names` (the service's). Throws
// std::invalid_argument naming `option`, a name not among `names` or one of
// `names` not given; `what` is "axis" or "radiator", `whose` the service
// ("the actuator").
std::vector<double> in_order(const std::string& option, const std::vector<NamedValue>& given,
                             const std::vector<std::string>& names, const std::string& what, const std::string& whose);

}  // namespace mao::maoctl
