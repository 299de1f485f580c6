#include "control/length_unit.hpp"

#include <ostream>

namespace mao::control {

const char* to_string(LengthUnit unit) noexcept {
  switch (unit) {
    case LengthUnit::kMetre: return "m";
    case LengthUnit::kMillimetre: return "mm";
    case LengthUnit::kMicrometre: return "um";
    case LengthUnit::kArbitrary: return "arbitrary";
  }
  return "?";
}

std::ostream& operator<<(std::ostream& out, LengthUnit unit) { return out << to_string(unit); }

std::optional<LengthUnit> length_unit_from(std::string_view name) noexcept {
  for (LengthUnit u : kLengthUnits) {
    if (name == to_string(u)) return u;
  }
  return std::nullopt;
}

std::optional<double> metres_per(LengthUnit unit) noexcept {
  switch (unit) {
    case LengthUnit::kMetre: return 1.0;
    case LengthUnit::kMillimetre: return 1e-3;
    case LengthUnit::kMicrometre: return 1e-6;
    case LengthUnit::kArbitrary: return std::nullopt;
  }
  return std::nullopt;
}

double wire_metres_per(LengthUnit unit) noexcept { return metres_per(unit).value_or(1.0); }

std::optional<double> conversion_factor(LengthUnit from, LengthUnit to) noexcept {
  const auto a = metres_per(from);
  const auto b = metres_per(to);
  if (a.has_value() != b.has_value()) return std::nullopt;
  return a ? *a / *b : 1.0;
}

}  // namespace mao::control
