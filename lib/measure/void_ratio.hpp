#pragma once
// Void ratios and masses of a state (METHODS 3.4).
#include "core/sphere.hpp"
#include "core/state.hpp"

namespace erodem::measure {

/// Volumes, masses and void ratios of a state (METHODS 3.4). NaN where undefined.
struct VoidRatios {
  double V = 0.0;           ///< box volume between the walls' inner faces (m3)
  double V_s = 0.0;         ///< total solid volume, sum of sphere volumes (m3)
  double V_s_coarse = 0.0;  ///< solid volume of the coarse fraction (m3)
  double V_s_fine = 0.0;    ///< solid volume of the fine fraction (m3)
  double mass = 0.0;        ///< total solid mass rho V_s (kg)
  double mass_coarse = 0.0; ///< m_C (kg)
  double mass_fine = 0.0;   ///< m_F (kg)
  double fc = 0.0;          ///< current fine content m_F / (m_F + m_C) (-); NaN without particles
  double e = 0.0;           ///< void ratio (V - V_s)/V_s (-)
  double n = 0.0;           ///< porosity (V - V_s)/V (-)
  double e_c = 0.0;         ///< intergranular void ratio (e + fc)/(1 - fc); NaN at fc = 1
  double e_f = 0.0;         ///< interfine void ratio e / fc; NaN at fc = 0
};

/// Volume of a sphere of radius r (m3), the one in core/sphere.hpp.
using erodem::sphere_volume;

/// METHODS 3.4 on the current state (fc = the current fine content).
VoidRatios void_ratios(const State& s);

} // namespace erodem::measure
