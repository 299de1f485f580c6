#include "sim/batch_simulator.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mao::sim {

namespace {
double checked_step(double step_s, double duration_s) {
  if (!std::isfinite(step_s) || !(step_s > 0.0)) {
    std::ostringstream s;
    s << "simulation step " << step_s << " s: must be finite and > 0";
    throw std::invalid_argument(s.str());
  }
  if (step_s > duration_s) {
    std::ostringstream s;
    s << "simulation step " << step_s << " s is longer than the scenario (" << duration_s << " s)";
    throw std::invalid_argument(s.str());
  }
  return step_s;
}

const scenario::Scenario& fitting(const scenario::Scenario& scenario,
                                  const control::TelescopeProfile& profile) {
  if (scenario.radiator_count() != profile.radiator_count()) {
    std::ostringstream s;
    s << "scenario '" << scenario.name() << "' has " << scenario.radiator_count()
      << " radiators but profile '" << profile.name << "' has " << profile.radiator_count();
    throw std::invalid_argument(s.str());
  }
  if (!profile.homology) throw std::invalid_argument("profile has no homology model");
  return scenario;
}
}  // namespace

BatchSimulator::BatchSimulator(const control::TelescopeProfile& profile,
                               const scenario::Scenario& scenario, double step_s)
    : scenario_(fitting(scenario, profile)),
      controller_(profile.awpi_config()),
      plant_(profile.time_constant_s),
      measurement_(profile.measurement_matrix, profile.homology, scenario.noise_sigma(),
                   scenario.noise_seed()),
      step_s_(checked_step(step_s, scenario.duration_s())),
      step_count_(static_cast<std::size_t>(std::llround(scenario.duration_s() / step_s))),
      g_true_(Eigen::VectorXd::Zero(profile.radiator_count())) {
  const auto m = profile.radiator_count();
  sample_.w = Eigen::VectorXd::Zero(m);
  sample_.y = Eigen::VectorXd::Zero(m);
  sample_.g = Eigen::VectorXd::Zero(m);
  sample_.p = Eigen::VectorXd::Zero(profile.axis_count());
  sample_.control = &controller_.last_result();
}

const SimulationSample& BatchSimulator::advance() noexcept {
  const std::size_t k = next_index_++;
  const double t = static_cast<double>(k) * step_s_;
  sample_.index = k;
  sample_.t_s = t;
  sample_.elevation_rad = scenario_.elevation_rad(t);
  scenario_.disturbance(t, sample_.w);
  sample_.p = plant_.position();
  measurement_.measure(sample_.p, sample_.elevation_rad, sample_.w, sample_.y, g_true_);
  // The simulator's truth is the profile's own model (no model error), so the
  // controller's correction is the value just computed.
  sample_.g = g_true_;
  const auto& result = controller_.step(sample_.y, sample_.g, k == 0 ? 0.0 : step_s_);
  sample_.control = &result;
  plant_.step(result.u, step_s_);
  return sample_;
}

}  // namespace mao::sim
