#pragma once
// Stage helpers on top of dem::Simulation: run until equilibrium (METHODS 2.4),
// radius expansion and the isotropic compaction recipe (METHODS 3.2), inertia number.
#include "dem/inertia.hpp"
#include "dem/simulation.hpp"
#include <functional>

namespace erodem::dem {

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
using ProgressFn = std::function<void(const Simulation&, std::int64_t)>;

/// Evaluate the criteria now.
EquilibriumReport equilibrium_state(const Simulation& sim, const EquilibriumCriteria& c);

/// Step until equilibrium or max_steps; checks every c.check_every steps.
EquilibriumReport run_until_equilibrium(Simulation& sim, const EquilibriumCriteria& c,
                                        std::int64_t max_steps, const ProgressFn& progress = {});

/// Radius expansion (METHODS 3.2 step 1): radii at step s of n_steps are
/// r_start + (r_target - r_start) * s / n_steps (linear in time).
std::vector<double> expansion_radii(const std::vector<double>& r_start,
                                    const std::vector<double>& r_target, std::int64_t s,
                                    std::int64_t n_steps);

/// Inertia number of the scene (METHODS 2.4, dem/inertia.hpp), mean mass and diameter
/// over its particles.
double inertia_number(const Simulation& sim, double strain_rate, double p);

// ---- isotropic compaction (METHODS 3.2) ---------------------------------------
struct CompactionParams {
  double phi_c_deg = 35.0;           ///< compaction friction phi_c (deg)
  double phi_shear_deg = 35.0;       ///< friction after compaction (deg)
  double stress = 100e3;             ///< isotropic target (Pa)
  std::int64_t growth_steps = 20000; ///< radius expansion duration (steps)
  std::int64_t max_steps = 2000000;  ///< per phase (servo and re-stabilisation)
  EquilibriumCriteria criteria;
};

/// Where a compaction is (also what a checkpoint needs to resume it).
struct CompactionProgress {
  int phase = 0;                ///< 0 growth, 1 servo at phi_c, 2 re-stabilise at phi_shear, 3 done
  std::int64_t phase_steps = 0; ///< steps done in the current phase
  std::int64_t total_steps = 0; ///< steps done by the whole compaction
};

struct CompactionReport {
  EquilibriumReport servo, restabilise;
  std::int64_t steps = 0;
  bool converged = false;
};

/// Phase hook, called every criteria.check_every steps (growth and equilibrium phases)
/// and at every phase change; a checkpoint written there resumes exactly.
using CompactionHook = std::function<void(const Simulation&, const CompactionProgress&)>;

/// Runs (or continues, from `prog`) the recipe: grow radii from r_start to r_target with
/// the walls fixed and friction phi_c; servo the six walls to `stress` until equilibrium;
/// set friction phi_shear and re-stabilise. `sim` must hold the state at `prog`.
CompactionReport compact_isotropic(Simulation& sim, const std::vector<double>& r_start,
                                   const std::vector<double>& r_target, const CompactionParams& p,
                                   CompactionProgress& prog, const CompactionHook& hook = {});

} // namespace erodem::dem
