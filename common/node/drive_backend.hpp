#pragma once
// The seam between the actuator service and a subreflector drive. The
// simulated drive integrates the first-order model in real time; the COSMOS
// backend (cosmos_backend.hpp) sends pushsub commands and models the drive's
// response, since COSMOS gives no read-back.
//
// Every call is made under the service lock (the shell's Dispatcher), from
// Cyclone's receive thread (commands) or the io_context thread (ticks).

#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

#include "control/first_order_plant.hpp"
#include "cosmos/protocol.hpp"
#include "scenario/fault_injector.hpp"
#include "node/simulated_drive_file.hpp"

namespace mao::node {

class DriveBackend {
 public:
  using WeatherSink = std::function<void(const cosmos::Weather&)>;

  virtual ~DriveBackend() = default;
  // Follow `target` (n, profile length unit) from now on.
  virtual void set_target(const Eigen::VectorXd& target) = 0;
  // Advance by dt seconds of real time (simulated drives integrate here).
  virtual void advance(double dt_s) = 0;
  // Drive position (n, profile unit): modelled for both backends here (the
  // simulated plant; for COSMOS the first-order response to target()).
  virtual const Eigen::VectorXd& position() const = 0;
  // The target the drive follows (n, profile unit): for COSMOS, the offsets
  // COSMOS confirmed, which may lag set_target().
  virtual const Eigen::VectorXd& target() const = 0;
  virtual const char* kind() const noexcept = 0;

  // Where holding keeps the drive: the simulated drive stops where it is;
  // COSMOS keeps the offsets last sent (sending the modelled position would
  // move it back).
  virtual Eigen::VectorXd hold_point() const { return position(); }
  // Trouble of the drive's link now ("" = none), for the service's status.
  virtual std::string trouble() const { return {}; }
  // key=value text for the service's status detail ("" = nothing).
  virtual std::string detail() const { return {}; }
  // Dry run: limits applied and counted, nothing moved. Returns false if the
  // backend has no dry run.
  virtual bool set_dry_run(bool) { return false; }
  // Weather and elevation as the drive's controller reports them (COSMOS
  // pullwte); the sink is called under the service lock.
  virtual void set_weather_sink(WeatherSink) {}
  // An operator states the offsets the drive holds now (n, profile unit,
  // already checked for count, finiteness and travel by the service): for a
  // drive without read-back whose offsets are unknown (COSMOS without a state
  // file). From then on it moves from there within its limits; hold_point()
  // is `offsets`. Returns "" when taken, else why not (nothing changed). A
  // drive that knows its position refuses.
  virtual std::string confirm_offsets(const Eigen::VectorXd& /*offsets*/) {
    return std::string("the ") + kind() + " knows its own position: nothing to confirm";
  }
  // Faults (README, "Faults in scenario files"): a simulated drive applies
  // the scenario's drive faults (scenario::DriveFaultInjector) at the
  // scenario time clock() gives; a real drive never does (false: the
  // actuator only reports seeing them).
  virtual bool applies_faults() const noexcept { return false; }
  virtual void set_faults(const std::vector<scenario::Fault>& /*faults*/, std::function<double()> /*clock*/) {}
  // Whether the command arriving now is lost before the drive (commands-lost):
  // the drive keeps following the previous one.
  virtual bool loses_command() { return false; }
  // Whether the drive may talk to its controller at all (the actuator: not
  // while it listens for another live instance at start, nor in FAULT or at
  // shutdown; README, Safety). A drive with a link (COSMOS) opens it on true
  // and closes it on false: nothing sent, nothing polled. Repeated calls with
  // the same value do nothing.
  virtual void set_link(bool /*allowed*/) {}
};

class SimulatedDrive final : public DriveBackend {
 public:
  explicit SimulatedDrive(const Eigen::VectorXd& time_constants_s)
      : plant_(time_constants_s), target_(Eigen::VectorXd::Zero(time_constants_s.size())) {}
  // Starts where the mechanics were (`position`, `target`) and keeps them in
  // `state_file` (simulated_drive_file.hpp) at most every 10 ms of drive time.
  SimulatedDrive(const Eigen::VectorXd& time_constants_s, const Eigen::VectorXd& position,
                 const Eigen::VectorXd& target, std::string state_file)
      : plant_(time_constants_s), target_(target), state_file_(std::move(state_file)) {
    plant_.reset(position);
  }
  void set_target(const Eigen::VectorXd& target) override { target_ = target; }
  void advance(double dt_s) override {
    if (faults_.empty()) {
      plant_.step(target_, dt_s);
    } else {
      p_ = plant_.position();
      faults_.step(clock_(), p_, target_, dt_s);
      plant_.reset(p_);
    }
    if (!state_file_.empty() && (since_save_s_ += dt_s) >= 0.01) {
      since_save_s_ = 0.0;
      save_error_ = save_simulated_drive_state(state_file_, plant_.position(), target_);
    }
  }
  const Eigen::VectorXd& position() const override { return plant_.position(); }
  const Eigen::VectorXd& target() const override { return target_; }
  const char* kind() const noexcept override { return "simulated first-order drive"; }
  std::string trouble() const override {
    if (!save_error_.empty()) return "simulated drive state not kept: " + save_error_;
    if (faults_.empty()) return {};
    const std::string fault = faults_.drive_fault(clock_());
    return fault.empty() ? std::string() : "drive in FAULT (" + fault + ")";
  }
  bool applies_faults() const noexcept override { return true; }
  void set_faults(const std::vector<scenario::Fault>& faults, std::function<double()> clock) override {
    faults_ = scenario::DriveFaultInjector(faults, plant_.time_constants());
    clock_ = std::move(clock);
  }
  bool loses_command() override { return !faults_.empty() && faults_.command_lost(clock_()); }

 private:
  control::FirstOrderPlant plant_;
  Eigen::VectorXd target_;
  scenario::DriveFaultInjector faults_;
  std::function<double()> clock_;
  Eigen::VectorXd p_;
  std::string state_file_, save_error_;
  double since_save_s_ = 0.0;
};

}  // namespace mao::node
