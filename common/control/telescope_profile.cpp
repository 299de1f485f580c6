#include "control/telescope_profile.hpp"

namespace mao::control {

AwpiConfig TelescopeProfile::awpi_config() const {
  AwpiConfig config;
  config.measurement_matrix = measurement_matrix;
  config.gains = gains;
  config.saturation_limit = saturation_limit;
  config.discretisation = discretisation;
  return config;
}

}  // namespace mao::control
