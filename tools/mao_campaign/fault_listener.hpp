#pragma once
// FaultListener: the campaign runner's own mao_fault reader on a scenario's
// domain. It gives the runner the player's clock, so that the runner applies
// its process faults at the scenario times the simulated parts use, not at
// its own estimate of when the player started. The announcements themselves
// (record/mao_fault.csv: when each fault was announced, in which state) are
// recorded by mao-record like every topic, through its one writer.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "control/telescope_profile.hpp"

namespace mao::campaign {

class FaultListener {
 public:
  // Configures `domain` with `dds_config` (the loopback-only file) and joins
  // it as `telescope`. Throws std::runtime_error (DDS) with the reason.
  FaultListener(int domain, const std::filesystem::path& dds_config, const std::string& telescope,
                const control::TelescopeProfile& profile);
  ~FaultListener();
  FaultListener(const FaultListener&) = delete;
  FaultListener& operator=(const FaultListener&) = delete;

  // Takes what arrived; returns the samples taken.
  int poll();
  // The scenario time at now_ns by the player's clock; NaN before it was
  // heard, -inf while it holds t = 0 before the scenario starts.
  double scenario_time(std::int64_t now_ns) const;
  std::uint64_t samples() const noexcept { return samples_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint64_t samples_ = 0;
};

}  // namespace mao::campaign
