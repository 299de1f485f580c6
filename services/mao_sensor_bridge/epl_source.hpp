#pragma once
// The seam between the EPL sensor bridge and where EPL comes from. Both
// sources fill the same EplReading, which the bridge publishes as the same
// EplMeasurement, so the controller cannot tell them apart. They differ in
// who decides when a sample exists:
// - SimulatedEplSource (here) is pulled: the bridge's timer calls read() at
//   its rate; it computes y = M p + g_true(gamma) + w + noise from the
//   actuator's published state, the elevation and the scenario's disturbance.
// - CorrelatorEplSource (correlator_epl_source.hpp) pushes: each EPL period
//   completed by the VDIF stream is handed to the bridge's sink; no stream,
//   no sample.

#include <Eigen/Dense>
#include <cstdint>
#include <memory>

#include "control/measurement_model.hpp"
#include "control/telescope_profile.hpp"

namespace mao::services {

struct EplReading {
  Eigen::VectorXd epl;     // m radiators, profile length unit
  Eigen::Matrix<bool, Eigen::Dynamic, 1> valid;
  Eigen::VectorXd quality; // fit residual, profile unit (0 when simulated)
};

class EplSource {
 public:
  virtual ~EplSource() = default;
  // Produces the EPL for the integration ending now. False: nothing this time.
  virtual bool read(EplReading& out) = 0;
  virtual const char* kind() const noexcept = 0;
};

// Inputs the simulated source follows (profile length unit, radians).
struct WorldState {
  Eigen::VectorXd p;  // drive position, n
  Eigen::VectorXd w;  // disturbance, m
  double elevation_rad = 0.0;
  // Which inputs have been heard from; the simulated source measures nothing
  // until it knows them all (a restarted bridge must not publish y for p = 0).
  bool have_p = false;
  bool have_w = false;
  bool have_elevation = false;
  bool complete() const noexcept { return have_p && have_w && have_elevation; }
};

class SimulatedEplSource final : public EplSource {
 public:
  // `truth` supplies M and the true homology model; it may differ from the
  // controller's profile (model error).
  SimulatedEplSource(const control::TelescopeProfile& truth, Eigen::VectorXd noise_sigma, std::uint64_t seed,
                     const WorldState& world)
      : model_(truth.measurement_matrix, truth.homology, std::move(noise_sigma), seed),
        world_(world),
        g_(Eigen::VectorXd::Zero(truth.radiator_count())) {}

  bool read(EplReading& out) override {
    if (!world_.complete()) return false;
    out.epl.resize(model_.radiator_count());
    model_.measure(world_.p, world_.elevation_rad, world_.w, out.epl, g_);
    out.valid.setConstant(model_.radiator_count(), true);
    out.quality.setZero(model_.radiator_count());
    return true;
  }
  const char* kind() const noexcept override { return "simulated"; }
  // The true homology term in the last read()'s y (m, profile unit).
  const Eigen::VectorXd& g_true() const noexcept { return g_; }

 private:
  control::MeasurementModel model_;
  const WorldState& world_;
  Eigen::VectorXd g_;
};

}  // namespace mao::services
