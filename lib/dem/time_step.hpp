#pragma once
// The time-step estimates of one particle (METHODS 2.2): the P-wave estimate alpha sqrt(m/k_n)
// with the normal stiffness k_n = (k_n/D) D (METHODS 1.3). Simulation::critical_dt applies
// it to particles without contact; a stage checks a scene with it before building one.
#include "core/sphere.hpp"
#include "core/state.hpp"
#include <cmath>

namespace erodem::dem {

/// Normal stiffness of a particle of radius r (METHODS 1.3): k_n = (k_n/D) D.
inline double normal_stiffness(double kn_over_d, double r) {
  return kn_over_d * 2.0 * r;
}

/// P-wave time of a particle of mass m and normal stiffness k_n: sqrt(m / k_n) (s).
inline double p_wave_time(double m, double kn) {
  return std::sqrt(m / kn);
}

/// The P-wave time step of a particle of radius r of material `mat` (true mass, METHODS 2.2):
/// dt_safety sqrt(m / k_n) (s).
inline double p_wave_dt(const Material& mat, double r) {
  return mat.dt_safety *
         p_wave_time(sphere_mass(r, mat.density), normal_stiffness(mat.kn_over_d, r));
}

} // namespace erodem::dem
