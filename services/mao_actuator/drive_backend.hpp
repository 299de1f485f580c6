#pragma once
// The seam between the actuator service and a subreflector drive. The
// simulated drive integrates the first-order model in real time; the COSMOS
// backend (issue 4) will send pushsub commands instead.

#include <Eigen/Dense>

#include "control/first_order_plant.hpp"

namespace mao::services {

class DriveBackend {
 public:
  virtual ~DriveBackend() = default;
  // Follow `target` (n, profile length unit) from now on.
  virtual void set_target(const Eigen::VectorXd& target) = 0;
  // Advance by dt seconds of real time (simulated drives integrate here).
  virtual void advance(double dt_s) = 0;
  virtual const Eigen::VectorXd& position() const = 0;
  virtual const char* kind() const noexcept = 0;
};

class SimulatedDrive final : public DriveBackend {
 public:
  explicit SimulatedDrive(const Eigen::VectorXd& time_constants_s)
      : plant_(time_constants_s), target_(Eigen::VectorXd::Zero(time_constants_s.size())) {}
  void set_target(const Eigen::VectorXd& target) override { target_ = target; }
  void advance(double dt_s) override { plant_.step(target_, dt_s); }
  const Eigen::VectorXd& position() const override { return plant_.position(); }
  const char* kind() const noexcept override { return "simulated first-order drive"; }

 private:
  control::FirstOrderPlant plant_;
  Eigen::VectorXd target_;
};

}  // namespace mao::services
