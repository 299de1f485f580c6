#include "fault_listener.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "dds_layer/clock.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "service/fault_message.hpp"

namespace mao::campaign {

struct FaultListener::Impl {
  Impl(int domain, const std::filesystem::path& dds_config, const std::string& telescope,
       const control::TelescopeProfile& profile)
      : configured(dds_layer::configure_domain(static_cast<dds_domainid_t>(domain), dds_config.string())),
        participant(static_cast<dds_domainid_t>(domain), telescope),
        reader(participant, service::fault_qos()),
        book(context(profile)) {}

  static service::FaultContext context(const control::TelescopeProfile& profile) {
    service::FaultContext c;
    c.radiator_names = profile.radiator_names;
    c.axis_names = profile.axis_names;
    return c;  // lengths are not read here: the unit does not matter
  }

  std::string configured;
  dds_layer::Participant participant;
  dds_layer::Reader<mao_msg_Fault> reader;
  service::FaultBook book;
  bool heard = false;
  bool started = false;  // the player's clock has run (during the lead-in it holds t = 0)
  std::int64_t newest_ns = 0;
};

FaultListener::FaultListener(int domain, const std::filesystem::path& dds_config, const std::string& telescope,
                             const control::TelescopeProfile& profile)
    : impl_(std::make_unique<Impl>(domain, dds_config, telescope, profile)) {}

FaultListener::~FaultListener() = default;

int FaultListener::poll() {
  const int n = impl_->reader.take_each([&](const mao_msg_Fault& m) {
    impl_->book.accept(m);  // the clock (mao-record records the sample)
    if (!impl_->heard || m.source_time_ns >= impl_->newest_ns) {
      impl_->newest_ns = m.source_time_ns;
      impl_->started = m.speed > 0.0 || m.scenario_time_s > 0.0;
    }
    impl_->heard = true;
  });
  if (n > 0) samples_ += static_cast<std::uint64_t>(n);
  return n;
}

double FaultListener::scenario_time(std::int64_t now_ns) const {
  if (!impl_->heard) return std::numeric_limits<double>::quiet_NaN();
  if (!impl_->started) return -std::numeric_limits<double>::infinity();
  const double t = impl_->book.scenario_time(now_ns);
  return std::isfinite(t) ? t : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace mao::campaign
