#pragma once
// The tag a service shell puts in the USER_DATA QoS of its operator-command
// reader and its ack writer, so maoctl can wait until the TARGET component's
// own endpoints have matched (not just any reader of the topic, such as
// mao-monitor's or mao-record's): "mao-shell telescope=<id> component=<name>".
// Pure (std only); the shell and maoctl share it.

#include <string>
#include <string_view>

namespace mao::service {

inline std::string endpoint_tag(std::string_view telescope_id, std::string_view component) {
  return "mao-shell telescope=" + std::string(telescope_id) + " component=" + std::string(component);
}

// Whether `user_data` (as received) is the tag of (telescope_id, component).
inline bool is_endpoint_tag(std::string_view user_data, std::string_view telescope_id, std::string_view component) {
  return user_data == endpoint_tag(telescope_id, component);
}

}  // namespace mao::service
