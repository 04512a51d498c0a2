#include "stage/equilibrium.hpp"
#include <cmath>

namespace erodem::stage {

EquilibriumReport equilibrium_state(const dem::Simulation& sim, const EquilibriumCriteria& c) {
  EquilibriumReport r;
  r.unbalanced = sim.unbalanced_force_ratio();
  const Vec3 s = sim.wall_stress();
  const Box& b = sim.box();
  bool ok = r.unbalanced < c.unbalanced_tol;
  for (int k = 0; k < 3; ++k) {
    if (b.control[k] != AxisControl::stress)
      continue;
    const double t = b.stress_target[k];
    r.stress_error[k] = t != 0.0 ? std::abs(s[k] - t) / std::abs(t) : std::abs(s[k]);
    r.max_stress_error = std::max(r.max_stress_error, r.stress_error[k]);
    ok = ok && r.stress_error[k] < c.stress_tol;
  }
  // a scene without any contact is not "in equilibrium" under a servo
  if (sim.contact_count() + sim.wall_contact_count() == 0)
    ok = false;
  r.converged = ok;
  return r;
}

EquilibriumReport run_until_equilibrium(dem::Simulation& sim, const EquilibriumCriteria& c,
                                        std::int64_t max_steps, const ProgressFn& progress) {
  const std::int64_t every = std::max<std::int64_t>(1, c.check_every);
  std::int64_t done = 0;
  EquilibriumReport r = equilibrium_state(sim, c);
  while (!r.converged && done < max_steps) {
    const std::int64_t n = std::min(every, max_steps - done);
    sim.step(n);
    done += n;
    r = equilibrium_state(sim, c);
    if (progress)
      progress(sim, done);
  }
  r.steps = done;
  return r;
}

} // namespace erodem::stage
