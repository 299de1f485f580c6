#pragma once
// Profiles and scenarios compiled into the binaries (from deploy/), so that
// the tools run on their default configuration from any directory.

#include <string_view>
#include <vector>

namespace mao::config::detail {

struct EmbeddedFile {
  std::string_view name;  // file stem, e.g. "nobeyama45m-paper"
  std::string_view text;
};

const std::vector<EmbeddedFile>& embedded_profiles();
const std::vector<EmbeddedFile>& embedded_scenarios();

}  // namespace mao::config::detail
