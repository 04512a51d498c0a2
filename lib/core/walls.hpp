#pragma once
// The stress of the walls (METHODS 2.3): the one home of force / (2 * wall area), for the
// DEM's live walls (dem::Simulation::wall_stress) and a state's wall contacts
// (measure::wall_stress).
#include "core/state.hpp"
#include <limits>

namespace erodem {

/// METHODS 2.3: stress on axis i = total normal force on the two walls of axis i
/// (`wall_force`[i], N) / (2 * wall area), the wall area from the box size `L` (m).
/// Compression positive (Pa); NaN on an axis whose walls have no area.
inline Vec3 wall_stress(const Vec3& wall_force, const Vec3& L) {
  Vec3 sig;
  for (int i = 0; i < 3; ++i) {
    const double area = L[(i + 1) % 3] * L[(i + 2) % 3];
    sig[i] = area > 0.0 ? wall_force[i] / (2.0 * area) : std::numeric_limits<double>::quiet_NaN();
  }
  return sig;
}

} // namespace erodem
