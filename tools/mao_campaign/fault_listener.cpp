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

namespace {

template <std::size_t N>
std::string text_of(const char (&s)[N]) {
  return std::string(s, strnlen(s, N));
}

// CSV text: quoted when it holds a separator, a quote or a line break.
std::string field(const std::string& t) {
  if (t.find_first_of(",\"\n\r") == std::string::npos) return t;
  std::string q = "\"";
  for (char c : t) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

const char* state_name(mao_msg_FaultState s) {
  switch (s) {
    case mao_msg_FAULT_PENDING: return "PENDING";
    case mao_msg_FAULT_ACTIVE: return "ACTIVE";
    case mao_msg_FAULT_CLEARED: return "CLEARED";
  }
  return "UNKNOWN";
}

std::string number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

struct FaultListener::Impl {
  Impl(int domain, const std::filesystem::path& dds_config, const std::string& telescope,
       const control::TelescopeProfile& profile, const std::filesystem::path& csv_path)
      : configured(dds_layer::configure_domain(static_cast<dds_domainid_t>(domain), dds_config.string())),
        participant(static_cast<dds_domainid_t>(domain), telescope),
        reader(participant, service::fault_qos()),
        book(context(profile)),
        csv(csv_path) {
    if (!csv) throw std::runtime_error("cannot create " + csv_path.string());
    csv << "receive_time_ns,source_time_ns,telescope_id,fault_id,kind,target,fault_state,scenario_time_s,speed,"
           "start_s,end_s\n";
  }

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
  std::ofstream csv;
  bool heard = false;
  bool started = false;  // the player's clock has run (during the lead-in it holds t = 0)
  std::int64_t newest_ns = 0;
};

FaultListener::FaultListener(int domain, const std::filesystem::path& dds_config, const std::string& telescope,
                             const control::TelescopeProfile& profile, const std::filesystem::path& csv)
    : impl_(std::make_unique<Impl>(domain, dds_config, telescope, profile, csv)) {}

FaultListener::~FaultListener() = default;

int FaultListener::poll() {
  const int n = impl_->reader.take_each([&](const mao_msg_Fault& m) {
    const std::int64_t now = dds_layer::now_ns();
    impl_->csv << now << ',' << m.source_time_ns << ',' << field(text_of(m.telescope_id)) << ','
               << field(text_of(m.fault_id)) << ',' << field(text_of(m.kind)) << ',' << field(text_of(m.target))
               << ',' << state_name(m.fault_state) << ',' << number(m.scenario_time_s) << ',' << number(m.speed)
               << ',' << number(m.start_s) << ',' << number(m.end_s) << '\n';
    impl_->book.accept(m);  // the clock; a refused definition is still recorded above
    if (!impl_->heard || m.source_time_ns >= impl_->newest_ns) {
      impl_->newest_ns = m.source_time_ns;
      impl_->started = m.speed > 0.0 || m.scenario_time_s > 0.0;
    }
    impl_->heard = true;
  });
  if (n > 0) {
    impl_->csv.flush();
    samples_ += static_cast<std::uint64_t>(n);
  }
  return n;
}

double FaultListener::scenario_time(std::int64_t now_ns) const {
  if (!impl_->heard) return std::numeric_limits<double>::quiet_NaN();
  if (!impl_->started) return -std::numeric_limits<double>::infinity();
  const double t = impl_->book.scenario_time(now_ns);
  return std::isfinite(t) ? t : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace mao::campaign
