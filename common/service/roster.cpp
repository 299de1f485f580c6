#include "service/roster.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace mao::service {

namespace {

// The value of `key=` in the space-separated `text`, if present.
std::optional<std::string_view> value_of(std::string_view text, std::string_view key) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find(' ', pos), text.size());
    const std::string_view token = text.substr(pos, end - pos);
    if (token.size() > key.size() && token.substr(0, key.size()) == key && token[key.size()] == '=') {
      return token.substr(key.size() + 1);
    }
    pos = end + 1;
  }
  return std::nullopt;
}

}  // namespace

ShellKeys parse_shell_keys(std::string_view detail) {
  ShellKeys keys;
  const std::size_t start = detail.rfind("heartbeat_s=");
  if (start == std::string_view::npos) return keys;
  const std::string_view tail = detail.substr(start);
  if (const auto v = value_of(tail, "heartbeat_s")) {
    double p = 0.0;
    const auto [ptr, ec] = std::from_chars(v->data(), v->data() + v->size(), p);
    if (ec == std::errc() && ptr == v->data() + v->size() && std::isfinite(p) && p > 0.0) keys.heartbeat_s = p;
  }
  if (const auto v = value_of(tail, "started_ns")) {
    std::int64_t t = 0;
    const auto [ptr, ec] = std::from_chars(v->data(), v->data() + v->size(), t);
    if (ec == std::errc() && ptr == v->data() + v->size() && t > 0) keys.started_ns = t;
  }
  if (const auto v = value_of(tail, "lost")) keys.lost = std::string(*v);
  if (const auto v = value_of(tail, "other_instance")) keys.other_instance = std::string(*v);
  if (const auto v = value_of(tail, "standby")) keys.standby = *v == "1";
  return keys;
}

std::string format_shell_keys(const ShellKeys& keys) {
  char period[32];
  std::snprintf(period, sizeof period, "%.6g", keys.heartbeat_s);
  std::string s = std::string("heartbeat_s=") + period + " started_ns=" + std::to_string(keys.started_ns);
  if (!keys.lost.empty()) s += " lost=" + keys.lost;
  if (!keys.other_instance.empty()) s += " other_instance=" + keys.other_instance;
  if (keys.standby) s += " standby=1";
  return s;
}

std::string join_detail(const std::string& service_detail, const std::string& shell_keys, std::size_t capacity) {
  if (shell_keys.size() >= capacity) return shell_keys.substr(0, capacity);
  if (service_detail.empty()) return shell_keys;
  const std::size_t room = capacity - shell_keys.size() - 1;  // one space between
  return service_detail.substr(0, room) + " " + shell_keys;
}

std::string describe(const Instance& i) {
  char inc[24];
  std::snprintf(inc, sizeof inc, "%016llx", static_cast<unsigned long long>(i.incarnation));
  return i.host + ":" + std::to_string(i.pid) + ":" + inc;
}

std::string status_writer_tag(const std::string& telescope_id, const Instance& self) {
  char inc[24];
  std::snprintf(inc, sizeof inc, "%016llx", static_cast<unsigned long long>(self.incarnation));
  return "mao-status telescope=" + telescope_id + " component=" + self.service + " incarnation=" + inc +
         " started_ns=" + std::to_string(self.started_ns) + " pid=" + std::to_string(self.pid) + " host=" + self.host;
}

std::optional<Instance> parse_status_writer_tag(std::string_view tag, const std::string& telescope_id) {
  constexpr std::string_view kPrefix = "mao-status ";
  if (tag.substr(0, kPrefix.size()) != kPrefix) return std::nullopt;
  const auto telescope = value_of(tag, "telescope");
  const auto component = value_of(tag, "component");
  const auto incarnation = value_of(tag, "incarnation");
  const auto started = value_of(tag, "started_ns");
  const auto pid = value_of(tag, "pid");
  const auto host = value_of(tag, "host");
  if (!telescope || *telescope != telescope_id || !component || component->empty() || !incarnation || !started ||
      !pid || !host) {
    return std::nullopt;
  }
  Instance i;
  i.service = std::string(*component);
  i.host = std::string(*host);
  const auto number = [](std::string_view v, auto& out, int base) {
    const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), out, base);
    return ec == std::errc() && ptr == v.data() + v.size();
  };
  if (!number(*incarnation, i.incarnation, 16) || !number(*started, i.started_ns, 10) || !number(*pid, i.pid, 10)) {
    return std::nullopt;
  }
  return i;
}

bool senior(const Instance& a, const Instance& b) noexcept {
  if (a.started_ns != b.started_ns) return a.started_ns < b.started_ns;
  return a.incarnation < b.incarnation;
}

bool Roster::lost(const Instance& i, std::int64_t now_ns) const noexcept {
  if (i.liveliness_lost) return true;
  const double silent_s = static_cast<double>(now_ns - i.heard_ns) * 1e-9;
  return silent_s > kLostAfterHeartbeats * i.heartbeat_s;
}

void Roster::heard(const Instance& instance) {
  const auto same = [&](const Instance& i) {
    return i.service == instance.service && i.incarnation == instance.incarnation;
  };
  if (instance.shutdown) {  // a clean stop: gone, not lost
    std::erase_if(instances_, same);
    return;
  }
  // A live instance of the component retires its lost ones.
  std::erase_if(instances_, [&](const Instance& i) {
    return i.service == instance.service && !same(i) && lost(i, instance.heard_ns);
  });
  const auto it = std::find_if(instances_.begin(), instances_.end(), same);
  if (it != instances_.end()) {
    *it = instance;
    return;
  }
  if (instances_.size() >= kMaxRosterInstances) {
    const auto oldest = std::min_element(instances_.begin(), instances_.end(),
                                         [](const Instance& a, const Instance& b) { return a.heard_ns < b.heard_ns; });
    instances_.erase(oldest);
  }
  instances_.push_back(instance);
  std::sort(instances_.begin(), instances_.end(), [](const Instance& a, const Instance& b) {
    return a.service != b.service ? a.service < b.service : senior(a, b);
  });
}

void Roster::liveliness_lost(const std::string& component, std::uint64_t incarnation) {
  for (auto& i : instances_) {
    if (i.service == component && i.incarnation == incarnation) i.liveliness_lost = true;
  }
}

std::vector<Instance> Roster::others(const std::string& component, std::uint64_t incarnation,
                                    std::int64_t now_ns) const {
  std::vector<Instance> out;
  for (const auto& i : instances_) {
    if (i.service == component && i.incarnation != incarnation && !lost(i, now_ns)) out.push_back(i);
  }
  return out;
}

std::vector<Instance> Roster::lost_components(std::int64_t now_ns) const {
  std::vector<Instance> out;
  for (const auto& i : instances_) {
    if (!lost(i, now_ns)) continue;
    const bool live_sibling = std::any_of(instances_.begin(), instances_.end(), [&](const Instance& j) {
      return j.service == i.service && !lost(j, now_ns);
    });
    if (!live_sibling) out.push_back(i);
  }
  return out;
}

}  // namespace mao::service
