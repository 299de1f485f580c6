#pragma once
// The homology model service: follows the elevation and publishes g(gamma)
// for each elevation sample, with the model's id and whether the elevation is
// within the model's range. A production path: it never applies a fault
// (mao_fault); it reports faults_seen=N, not applied (homology-silent is the
// campaign runner's SIGSTOP; homology-wrong-model is the simulated world's).

#include "control/telescope_profile.hpp"
#include "dds_layer/endpoints.hpp"
#include "mao.h"
#include "service/fault_feed.hpp"
#include "service/input_gate.hpp"
#include "service/service_shell.hpp"

namespace mao::services {

class HomologyService {
 public:
  HomologyService(service::ServiceShell& shell, const control::TelescopeProfile& profile);

 private:
  void on_elevation(const mao_msg_Elevation& e);

  service::ServiceShell& shell_;
  control::TelescopeProfile profile_;
  double metres_per_unit_;
  Eigen::VectorXd g_;
  service::InputGate elevation_gate_;  // freshness, order, one writer (README, "Safety")
  std::uint64_t sequence_ = 0;
  dds_layer::Reader<mao_msg_Elevation> elevation_reader_;
  dds_layer::Writer<mao_msg_HomologyCorrection> homology_writer_;
  service::FaultFeed fault_feed_;
};

}  // namespace mao::services
