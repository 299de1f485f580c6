#include "services/mao_homology/homology_service.hpp"

#include <cmath>
#include <cstring>

#include "config/loader.hpp"
#include "dds_layer/clock.hpp"
#include "service/publish.hpp"

namespace mao::services {

HomologyService::HomologyService(service::ServiceShell& shell, const control::TelescopeProfile& profile)
    : shell_(shell),
      profile_(profile),
      metres_per_unit_(config::metres_per_unit(profile.length_unit)),
      g_(Eigen::VectorXd::Zero(profile.radiator_count())),
      elevation_gate_("elevation", "elevation",
                      service::follow_limits(shell.options().max_clock_skew_s, 10.0, shell.options().heartbeat_s),
                      shell.log()),
      elevation_reader_(shell.dds(),
                        {.sample = [this](const mao_msg_Elevation& e) { on_elevation(e); },
                         .incompatible_qos =
                             [this](std::uint32_t policy) {
                               shell_.log().error("elevation reader: incompatible QoS (policy id {})", policy);
                             }}),
      homology_writer_(shell.participant()),
      fault_feed_(shell, profile, service::FaultFeed::Use::kObserve, "homology model") {
  elevation_gate_.set_evidence(&shell_);
  shell_.set_detail([this] {
    std::string d = "model=" + profile_.homology_id + " kind=" + profile_.homology->kind();
    if (const auto g = elevation_gate_.detail(); !g.empty()) d += " " + g;
    if (const auto f = fault_feed_.detail(); !f.empty()) d += " " + f;
    return d;
  });
  shell_.log().info("homology model {} ({}) for {} radiators", profile_.homology_id, profile_.homology->kind(),
                    profile_.radiator_count());
}

void HomologyService::on_elevation(const mao_msg_Elevation& e) {
  ++shell_.counters().samples_in;
  if (!safety::accepted(elevation_gate_.admit(e, service::now_ns()))) {
    ++shell_.counters().rejected;
    return;
  }
  if (!std::isfinite(e.elevation_deg) || e.elevation_deg < -5.0 || e.elevation_deg > 95.0) {
    ++shell_.counters().rejected;
    shell_.log().warn("elevation {} deg (sample {}) refused: not a telescope elevation", e.elevation_deg,
                      e.sequence_number);
    return;
  }
  if (shell_.lifecycle().state() != service::State::kEnabled) return;
  const bool in_range = profile_.homology->evaluate(control::deg_to_rad(e.elevation_deg), g_);
  mao_msg_HomologyCorrection h{};
  service::stamp(h, e.telescope_id, ++sequence_, e.source_time_ns);
  h.elevation_sequence = e.sequence_number;
  h.elevation_deg = e.elevation_deg;
  service::copy_name(h.model_id, profile_.homology_id);
  h.radiator_count = static_cast<std::uint16_t>(g_.size());
  for (Eigen::Index i = 0; i < g_.size(); ++i) h.g_m[i] = g_(i) * metres_per_unit_;
  h.in_range = in_range;
  service::write_counted(shell_, homology_writer_, h, "homology");
}

}  // namespace mao::services
