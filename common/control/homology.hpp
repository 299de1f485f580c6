#pragma once
// Homology model g(gamma): the EPL each radiator shows at elevation gamma when
// M1 deforms homologously (paper, eq. plant-02). Three models:
//
//  * ZeroHomology: g = 0 (the paper's simulation).
//  * SineHomology: g_i = A_i sin(gamma - B_i) + C_i, the form of the group's
//    feed model; optionally taken relative to a calibration elevation,
//    g_i(gamma) - g_i(gamma_cal).
//  * TabulatedHomology: values on an elevation grid, linearly interpolated;
//    outside the grid the end values are held and evaluate() says so.
//
// Elevations are in radians here; lengths in the profile's length unit.
// evaluate() does not allocate, throw or log.

#include <Eigen/Dense>
#include <memory>
#include <optional>
#include <string>

namespace mao::control {

class HomologyModel {
 public:
  virtual ~HomologyModel() = default;
  virtual Eigen::Index radiator_count() const noexcept = 0;
  // Writes g(gamma) into g (size radiator_count()). Returns false when gamma is
  // outside the model's valid range (the value written is then the model's
  // best clamp) or g has the wrong size (nothing written).
  virtual bool evaluate(double elevation_rad, Eigen::Ref<Eigen::VectorXd> g) const noexcept = 0;
  virtual const char* kind() const noexcept = 0;
};

class ZeroHomology final : public HomologyModel {
 public:
  explicit ZeroHomology(Eigen::Index radiators);
  Eigen::Index radiator_count() const noexcept override { return m_; }
  bool evaluate(double elevation_rad, Eigen::Ref<Eigen::VectorXd> g) const noexcept override;
  const char* kind() const noexcept override { return "zero"; }

 private:
  Eigen::Index m_;
};

class SineHomology final : public HomologyModel {
 public:
  // amplitude A and offset C per radiator (length), phase B in radians.
  SineHomology(Eigen::VectorXd amplitude, Eigen::VectorXd phase_rad, Eigen::VectorXd offset,
               std::optional<double> calibration_elevation_rad = std::nullopt);
  Eigen::Index radiator_count() const noexcept override { return amplitude_.size(); }
  bool evaluate(double elevation_rad, Eigen::Ref<Eigen::VectorXd> g) const noexcept override;
  const char* kind() const noexcept override { return "sine"; }

 private:
  Eigen::VectorXd amplitude_, phase_rad_, offset_;
  Eigen::VectorXd reference_;  // g at the calibration elevation (zero if none)
};

class TabulatedHomology final : public HomologyModel {
 public:
  // elevation_rad strictly increasing (k >= 2 points); values is m x k.
  TabulatedHomology(Eigen::VectorXd elevation_rad, Eigen::MatrixXd values);
  Eigen::Index radiator_count() const noexcept override { return values_.rows(); }
  bool evaluate(double elevation_rad, Eigen::Ref<Eigen::VectorXd> g) const noexcept override;
  const char* kind() const noexcept override { return "table"; }

 private:
  Eigen::VectorXd elevation_rad_;
  Eigen::MatrixXd values_;
};

constexpr double kPi = 3.14159265358979323846;
constexpr double deg_to_rad(double deg) noexcept { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) noexcept { return rad * 180.0 / kPi; }

}  // namespace mao::control
