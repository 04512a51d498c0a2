#pragma once
// Volume and mass of a sphere: the one home of 4/3 pi r^3 (METHODS 2.2 masses, 3.4 volumes),
// in core so that every layer (sample included, which sits below measure) uses it.
#include <numbers>

namespace erodem {

/// Mass of a sphere of radius r (m) and solid density rho (kg/m3): rho 4/3 pi r^3 (kg),
/// evaluated left to right (rho * 4 / 3 * pi * r * r * r, the DEM's masses).
inline double sphere_mass(double r, double rho) {
  return rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

/// Volume of a sphere of radius r (m3): the mass at unit density, i.e. 4.0 / 3.0 * pi * r * r * r
/// to the last bit (1.0 * 4.0 is exact).
inline double sphere_volume(double r) {
  return sphere_mass(r, 1.0);
}

} // namespace erodem
