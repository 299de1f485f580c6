#include "control/homology.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mao::control {

ZeroHomology::ZeroHomology(Eigen::Index radiators) : m_(radiators) {
  if (m_ < 1) throw std::invalid_argument("zero homology model needs at least one radiator");
}

bool ZeroHomology::evaluate(double elevation_rad, Eigen::Ref<Eigen::VectorXd> g) const noexcept {
  if (g.size() != m_) return false;
  g.setZero();
  return std::isfinite(elevation_rad);
}

SineHomology::SineHomology(Eigen::VectorXd amplitude, Eigen::VectorXd phase_rad,
                           Eigen::VectorXd offset, std::optional<double> calibration_elevation_rad)
    : amplitude_(std::move(amplitude)),
      phase_rad_(std::move(phase_rad)),
      offset_(std::move(offset)),
      reference_(Eigen::VectorXd::Zero(amplitude_.size())) {
  if (amplitude_.size() < 1 || phase_rad_.size() != amplitude_.size() ||
      offset_.size() != amplitude_.size()) {
    std::ostringstream s;
    s << "sine homology model: amplitude, phase and offset need one entry per radiator (got "
      << amplitude_.size() << ", " << phase_rad_.size() << ", " << offset_.size() << ")";
    throw std::invalid_argument(s.str());
  }
  if (!amplitude_.allFinite() || !phase_rad_.allFinite() || !offset_.allFinite()) {
    throw std::invalid_argument("sine homology model: a parameter is not finite");
  }
  if (calibration_elevation_rad) {
    if (!std::isfinite(*calibration_elevation_rad)) {
      throw std::invalid_argument("sine homology model: calibration elevation is not finite");
    }
    evaluate(*calibration_elevation_rad, reference_);
  }
}

bool SineHomology::evaluate(double elevation_rad, Eigen::Ref<Eigen::VectorXd> g) const noexcept {
  if (g.size() != amplitude_.size()) return false;
  g.array() = amplitude_.array() * (elevation_rad - phase_rad_.array()).sin() + offset_.array() -
              reference_.array();
  return std::isfinite(elevation_rad);
}

TabulatedHomology::TabulatedHomology(Eigen::VectorXd elevation_rad, Eigen::MatrixXd values)
    : elevation_rad_(std::move(elevation_rad)), values_(std::move(values)) {
  if (elevation_rad_.size() < 2 || values_.cols() != elevation_rad_.size() || values_.rows() < 1) {
    std::ostringstream s;
    s << "tabulated homology model: needs >= 2 elevations and one value per radiator and "
         "elevation (got "
      << elevation_rad_.size() << " elevations, values " << values_.rows() << "x"
      << values_.cols() << ")";
    throw std::invalid_argument(s.str());
  }
  if (!elevation_rad_.allFinite() || !values_.allFinite()) {
    throw std::invalid_argument("tabulated homology model: a value is not finite");
  }
  for (Eigen::Index k = 1; k < elevation_rad_.size(); ++k) {
    if (!(elevation_rad_(k) > elevation_rad_(k - 1))) {
      std::ostringstream s;
      s << "tabulated homology model: elevations must increase strictly, but entry " << k << " ("
        << rad_to_deg(elevation_rad_(k)) << " deg) follows " << rad_to_deg(elevation_rad_(k - 1))
        << " deg";
      throw std::invalid_argument(s.str());
    }
  }
}

bool TabulatedHomology::evaluate(double elevation_rad,
                                 Eigen::Ref<Eigen::VectorXd> g) const noexcept {
  if (g.size() != values_.rows()) return false;
  const Eigen::Index k = elevation_rad_.size();
  if (!std::isfinite(elevation_rad)) {
    g = values_.col(0);
    return false;
  }
  if (elevation_rad <= elevation_rad_(0)) {
    g = values_.col(0);
    return elevation_rad == elevation_rad_(0);
  }
  if (elevation_rad >= elevation_rad_(k - 1)) {
    g = values_.col(k - 1);
    return elevation_rad == elevation_rad_(k - 1);
  }
  const double* begin = elevation_rad_.data();
  const auto upper = static_cast<Eigen::Index>(std::upper_bound(begin, begin + k, elevation_rad) - begin);
  const Eigen::Index lower = upper - 1;
  const double s = (elevation_rad - elevation_rad_(lower)) /
                   (elevation_rad_(upper) - elevation_rad_(lower));
  g = (1.0 - s) * values_.col(lower) + s * values_.col(upper);
  return true;
}

}  // namespace mao::control
