#pragma once
// Run until equilibrium (METHODS 2.4): the loop every stage ends with (compaction, the
// hold of a shear at a target q/p, each removal step of an erosion).
#include "dem/simulation.hpp"
#include <functional>

namespace erodem::stage {

/// Equilibrium (METHODS 2.4): unbalanced force ratio < unbalanced_tol AND every
/// servo-controlled stress within stress_tol (relative) of its target.
struct EquilibriumCriteria {
  double unbalanced_tol = 0.01;
  double stress_tol = 0.01;
  std::int64_t check_every = 100; ///< steps between checks
};

struct EquilibriumReport {
  std::int64_t steps = 0; ///< steps done by this call
  bool converged = false;
  double unbalanced = 0.0;          ///< final unbalanced force ratio
  Vec3 stress_error = Vec3::Zero(); ///< |sigma_i - target_i| / target_i on servo axes, else 0
  double max_stress_error = 0.0;
};

/// Called every check: (simulation, steps done by this call so far).
using ProgressFn = std::function<void(const dem::Simulation&, std::int64_t)>;

/// Evaluate the criteria now.
EquilibriumReport equilibrium_state(const dem::Simulation& sim, const EquilibriumCriteria& c);

/// Step until equilibrium or max_steps; checks every c.check_every steps.
EquilibriumReport run_until_equilibrium(dem::Simulation& sim, const EquilibriumCriteria& c,
                                        std::int64_t max_steps, const ProgressFn& progress = {});

} // namespace erodem::stage
