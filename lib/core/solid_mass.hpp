#pragma once
// The solid mass of a sample and the reference solid mass of erosion (METHODS 5: mu_e = mass
// removed / total solid mass of the ORIGINAL sample), each computed here only.
#include "core/sphere.hpp"
#include "core/state.hpp"

namespace erodem {

/// Total solid mass of the state (kg): the sum of rho 4/3 pi r^3 over its particles, in index
/// order (the DEM's masses, `sphere_mass`).
inline double solid_mass(const State& s) {
  double m = 0;
  for (double r : s.radius)
    m += sphere_mass(r, s.material.density);
  return m;
}

/// The total solid mass of the ORIGINAL sample (kg, METHODS 5), the reference of mu_e: the
/// state's recorded original_solid_mass, else (a state that never recorded one) its current
/// solid mass.
inline double original_solid_mass(const State& s) {
  return s.original_solid_mass > 0 ? s.original_solid_mass : solid_mass(s);
}

} // namespace erodem
