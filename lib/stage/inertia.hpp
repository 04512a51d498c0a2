#pragma once
// The quasi-static policy of a strain-controlled stage (METHODS 2.4): the inertia number of
// the scene, quasi-static below 1e-3, warned above, refused above 1e-2 unless forced.
// The formula itself is dem/inertia.hpp (the servo's cap uses it too).
#include "dem/simulation.hpp"

namespace erodem::stage {

/// Inertia number of the scene (METHODS 2.4, dem/inertia.hpp), mean mass and diameter
/// over its particles (the true masses).
double inertia_number(const dem::Simulation& sim, double strain_rate, double p);

/// METHODS 2.4: quasi-static when I < 1e-3
constexpr double quasi_static_inertia = 1e-3;
/// above this a run is refused unless forced (not quasi-static at all)
constexpr double refused_inertia = 1e-2;

struct InertiaCheck {
  double I = 0.0;      ///< inertia number of the true masses
  double I_sim = 0.0;  ///< of the simulated (density-scaled) masses: the one judged
  bool warn = false;   ///< I_sim > quasi_static_inertia
  bool refuse = false; ///< I_sim > refused_inertia (a refusal unless forced)
  std::string message; ///< what is wrong, naming quantities (empty when quasi-static)
};

/// The policy for an axial strain rate at mean stress p. Under density scaling the
/// integrated system is heavier: its I (scaled masses) is the one judged.
InertiaCheck check_inertia(const dem::Simulation& sim, double strain_rate, double p);

} // namespace erodem::stage
