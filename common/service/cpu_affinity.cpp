#include "service/cpu_affinity.hpp"

#include <sched.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

namespace mao::service {

namespace {
constexpr int kMaxCpu = CPU_SETSIZE - 1;  // 1023

int cpu_number(std::string_view part, std::string_view whole, const std::string& option) {
  int value = -1;
  const auto* end = part.data() + part.size();
  const auto [ptr, ec] = std::from_chars(part.data(), end, value);
  if (part.empty() || ec != std::errc() || ptr != end || value < 0 || value > kMaxCpu) {
    throw std::invalid_argument(option + " " + std::string(whole) + ": '" + std::string(part) +
                                "' is not a CPU number 0.." + std::to_string(kMaxCpu));
  }
  return value;
}
}  // namespace

std::vector<int> parse_cpu_list(std::string_view text, const std::string& option) {
  if (text.empty()) throw std::invalid_argument(option + ": empty; give CPUs as e.g. 1 or 0,2-3");
  std::vector<int> cpus;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string_view item = text.substr(start, comma - start);
    const std::size_t dash = item.find('-');
    if (dash == std::string_view::npos) {
      cpus.push_back(cpu_number(item, text, option));
    } else {
      const int lo = cpu_number(item.substr(0, dash), text, option);
      const int hi = cpu_number(item.substr(dash + 1), text, option);
      if (hi < lo) {
        throw std::invalid_argument(option + " " + std::string(text) + ": range '" + std::string(item) +
                                    "' runs backwards");
      }
      for (int c = lo; c <= hi; ++c) cpus.push_back(c);
    }
    start = comma + 1;
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

void set_cpu_affinity(const std::vector<int>& cpus, const std::string& option) {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::string text;
  for (const int c : cpus) {
    if (c < 0 || c > kMaxCpu) throw std::invalid_argument(option + ": CPU " + std::to_string(c) + " out of range");
    CPU_SET(c, &set);
    if (!text.empty()) text += ',';
    text += std::to_string(c);
  }
  if (cpus.empty()) throw std::invalid_argument(option + ": no CPU given");
  if (sched_setaffinity(0, sizeof set, &set) != 0) {
    throw std::runtime_error(option + " " + text + ": refused: " + std::strerror(errno) +
                             (errno == EINVAL ? " (none of these CPUs is online here)" : ""));
  }
}

std::vector<int> cpu_affinity() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof set, &set) != 0) return cpus;
  for (int c = 0; c <= kMaxCpu; ++c) {
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  return cpus;
}

}  // namespace mao::service
