#pragma once
// The material check (METHODS 1.3 "Material parameters"): the one range test of every
// parameter, used wherever a Material enters (the generator's options, a state file, the DEM).
#include "core/state.hpp"
#include <string>

namespace erodem {

/// What is wrong with the material parameters (METHODS 1.3), naming the quantity
/// ("solid density must be > 0"), or "" when each is in range: rho > 0, k_n/D > 0,
/// k_t/k_n >= 0, phi in [0, 90) deg, zeta in [0, 1), alpha in (0, 1]. The caller throws the
/// error of its kind (a usage error for options, an input error for a file or a state).
inline std::string material_problem(const Material& m) {
  if (!(m.density > 0))
    return "solid density must be > 0";
  if (!(m.kn_over_d > 0))
    return "k_n/D must be > 0";
  if (!(m.kt_over_kn >= 0))
    return "k_t/k_n must be >= 0";
  if (!(m.friction_deg >= 0 && m.friction_deg < 90))
    return "friction angle must be in [0, 90) deg";
  if (!(m.damping >= 0 && m.damping < 1))
    return "damping must be in [0, 1)";
  if (!(m.dt_safety > 0 && m.dt_safety <= 1))
    return "time-step safety factor must be in (0, 1]";
  return {};
}

} // namespace erodem
