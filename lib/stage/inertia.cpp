#include "stage/inertia.hpp"
#include "dem/inertia.hpp"
#include <cstdio>

namespace erodem::stage {

double inertia_number(const dem::Simulation& sim, double strain_rate, double p) {
  if (sim.size() == 0)
    return 0.0;
  return dem::inertia_number(strain_rate, sim.mean_mass(), sim.mean_diameter(), p);
}

InertiaCheck check_inertia(const dem::Simulation& sim, double strain_rate, double p) {
  InertiaCheck c;
  c.I = inertia_number(sim, strain_rate, p);
  c.I_sim = dem::inertia_number(strain_rate, sim.mean_simulated_mass(), sim.mean_diameter(), p);
  c.refuse = c.I_sim > refused_inertia;
  c.warn = c.I_sim > quasi_static_inertia;
  char b[200];
  if (c.refuse)
    std::snprintf(b, sizeof b,
                  "strain rate %g 1/s gives inertia number I = %g > 1e-2 (not quasi-static)",
                  strain_rate, c.I_sim);
  else if (c.warn)
    std::snprintf(b, sizeof b, "inertia number I = %.3g > 1e-3 (quasi-static limit)", c.I_sim);
  if (c.warn)
    c.message = b;
  return c;
}

} // namespace erodem::stage
