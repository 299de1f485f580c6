#include "config/offset_schedule_file.hpp"

#include <algorithm>
#include <chrono>

#include "config/parse_common.hpp"

namespace mao::config {

using detail::TableReader;
using detail::parse_toml;
using detail::read_regular_file;

namespace {
// A TOML offset date-time as UTC ns; local date-times are refused (which
// time zone would they be in?).
std::int64_t utc_ns(TableReader& reader, std::string_view key) {
  const toml::node& n = reader.required_node(key);
  const auto* dt = n.as_date_time();
  if (dt == nullptr) reader.fail(key, &n, "must be a date-time such as 2026-12-13T19:00:00+09:00");
  const toml::date_time& v = dt->get();
  if (!v.offset) reader.fail(key, &n, "needs its UTC offset (Z or +09:00): a local time is ambiguous");
  using namespace std::chrono;
  const auto date = year{v.date.year} / month{v.date.month} / day{v.date.day};
  if (!date.ok()) reader.fail(key, &n, "is not a calendar date");
  const auto t = sys_days{date} + hours{v.time.hour} + minutes{v.time.minute} + seconds{v.time.second} +
                 nanoseconds{v.time.nanosecond} - minutes{v.offset->minutes};
  return duration_cast<nanoseconds>(t.time_since_epoch()).count();
}
}  // namespace

control::OffsetSchedule parse_offset_schedule(const std::string& text, const std::string& source,
                                              const control::TelescopeProfile& profile) {
  const toml::table root = parse_toml(text, source);
  TableReader top(root, source, "");
  const double scale = detail::length_scale_to(top, profile, "");
  std::vector<control::ScheduledOffset> entries;
  for (auto& entry : top.array_of_tables("offset", true)) {
    control::ScheduledOffset e{utc_ns(entry, "from"), Eigen::VectorXd::Zero(profile.radiator_count())};
    if (!entries.empty() && e.from_ns <= entries.back().from_ns) {
      entry.fail("from", entry.raw().get("from"), "must be after the previous entry's time");
    }
    TableReader epl = entry.table("epl");
    for (auto&& [key, value] : epl.raw()) {
      const std::string name(key.str());
      const auto it = std::find(profile.radiator_names.begin(), profile.radiator_names.end(), name);
      if (it == profile.radiator_names.end()) {
        std::string known;
        for (const auto& r : profile.radiator_names) known += (known.empty() ? "" : ", ") + r;
        epl.fail(name, &value, "no radiator of that name in profile '" + profile.name + "' (known: " + known + ")");
      }
      const double v = epl.number(name);
      detail::require_magnitude(epl, name, v * scale, "in the profile's unit it");
      e.offset(it - profile.radiator_names.begin()) = v * scale;
    }
    epl.finish();
    entry.finish();
    entries.push_back(std::move(e));
  }
  top.finish();
  try {
    return control::OffsetSchedule(profile.radiator_count(), std::move(entries));
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source, "offset", "", e.what());
  }
}

control::OffsetSchedule load_offset_schedule(const std::string& path, const control::TelescopeProfile& profile) {
  return parse_offset_schedule(read_regular_file(path, "EPL offset schedule"), path, profile);
}

}  // namespace mao::config
