#pragma once
// The unit of every length in a profile, a scenario or an offset schedule
// (their `length_unit` key). Physical units have a scale in metres;
// kArbitrary is the paper's normalised units: lengths with no physical scale.
// An arbitrary length converts to no physical unit and back (a scenario in mm
// cannot drive an arbitrary profile), and travels on DDS as if it were in
// metres (factor 1), so the topics' "_m" fields carry the numbers unchanged.

#include <array>
#include <iosfwd>
#include <optional>
#include <string_view>

namespace mao::control {

enum class LengthUnit { kMetre, kMillimetre, kMicrometre, kArbitrary };

// Every unit, in the order the files' error messages list them.
inline constexpr std::array<LengthUnit, 4> kLengthUnits = {LengthUnit::kMetre, LengthUnit::kMillimetre,
                                                           LengthUnit::kMicrometre, LengthUnit::kArbitrary};

// Its name in files: "m", "mm", "um", "arbitrary".
const char* to_string(LengthUnit unit) noexcept;
std::ostream& operator<<(std::ostream& out, LengthUnit unit);
// The unit of that name; nullopt for any other text.
std::optional<LengthUnit> length_unit_from(std::string_view name) noexcept;

// Metres per unit; nullopt for kArbitrary (no physical scale).
std::optional<double> metres_per(LengthUnit unit) noexcept;
// The factor from a unit's lengths to the metres on DDS: metres_per, and 1
// for kArbitrary.
double wire_metres_per(LengthUnit unit) noexcept;
// The factor that converts a length in `from` into `to`: the ratio of their
// scales, 1 from kArbitrary to kArbitrary, nullopt between kArbitrary and a
// physical unit.
std::optional<double> conversion_factor(LengthUnit from, LengthUnit to) noexcept;

}  // namespace mao::control
