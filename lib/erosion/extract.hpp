#pragma once
// The remove-then-restabilise loop of levels 2 (METHODS 5): remove delta_mu_e of the
// ORIGINAL solid mass, re-stabilise at the held stress state, repeat until mu_e.
#include "core/state.hpp"
#include "dem/simulation.hpp"
#include "erosion/select.hpp"
#include "stage/equilibrium.hpp"
#include <functional>
#include <optional>

namespace erodem::erosion {

struct ExtractParams {
  Criterion criterion = Criterion::random;
  double mu_target = 0.05; ///< total removed mass / original solid mass
  double dmu = 0.01;       ///< removal per step (fraction of the original mass)
  std::uint64_t seed = 1;
  stage::EquilibriumCriteria criteria;
  std::int64_t max_steps_per_step = 2000000;
  /// stress held by the servo on the three axes (Pa); default: each axis' servo target in
  /// the input, or its current wall stress where it is not servo-controlled (sheared hold)
  std::optional<Vec3> hold_stress;
  bool allow_unequilibrated = false;
};

struct ExtractResult {
  State state;                            ///< the eroded, re-stabilised state
  Series series;                          ///< one row per step (row 0 = the input state)
  std::vector<std::int64_t> removed_id;   ///< ids in removal order
  std::vector<std::int64_t> removed_step; ///< erosion step (1..) of each removal
  double mu_e = 0;                        ///< exact removed mass / original mass
  double mass_from_skeleton = 0;          ///< kg, force-chain criterion
  bool all_converged = true;
  Vec3 hold = Vec3::Zero();
};

/// Checks (UsageError / InputError) then runs. progress(step, mu_e) after each step.
ExtractResult run_extraction(
    const State& in, const ExtractParams& p, const dem::Options& dopt,
    const std::function<void(int, double, const stage::EquilibriumReport&)>& progress = {});

} // namespace erodem::erosion
