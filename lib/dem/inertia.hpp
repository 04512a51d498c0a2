#pragma once
// Inertia number (METHODS 2.4): I = eps_dot sqrt(m_mean / (D_mean p)), and its inverse,
// the strain rate that gives a chosen I (used to keep servo walls quasi-static).
#include <cmath>

namespace erodem::dem {

inline double inertia_number(double strain_rate, double mean_mass, double mean_diameter, double p) {
  return strain_rate * std::sqrt(mean_mass / (mean_diameter * p));
}

/// eps_dot such that inertia_number(eps_dot, m, D, p) == I.
inline double strain_rate_for_inertia(double I, double mean_mass, double mean_diameter, double p) {
  return I * std::sqrt(mean_diameter * p / mean_mass);
}

} // namespace erodem::dem
