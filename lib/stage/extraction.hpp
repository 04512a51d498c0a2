#pragma once
// Erosion by particle removal, levels 2 (METHODS 5): the extraction stage. Remove
// delta_mu_e of the ORIGINAL solid mass (the fines erosion::select chooses by the criterion),
// re-stabilise at the held stress state (servo on all walls), repeat until mu_e; the
// eroded state, the per-step series, the removed ids and the summary of the file it ends in.
#include "core/state.hpp"
#include "dem/simulation.hpp"
#include "erosion/select.hpp"
#include "stage/equilibrium.hpp"
#include "stage/summary.hpp"
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace erodem::stage {

struct ExtractionSettings {
  erosion::Criterion criterion = erosion::Criterion::random;
  double mu_target = 0.05; ///< total removed mass / original solid mass
  double dmu = 0.01;       ///< removal per step (fraction of the original mass)
  std::uint64_t seed = 1;
  EquilibriumCriteria criteria;
  std::int64_t max_steps_per_step = 2000000; ///< DEM steps to re-stabilise after one removal
  /// stress held by the servo on the three axes (Pa); default: each axis' servo target in
  /// the input, or its current wall stress where it is not servo-controlled (sheared hold)
  std::optional<Vec3> hold_stress;
  bool allow_unequilibrated = false; ///< accept an input that is not in equilibrium
  int threads = 0;
  double density_scaling = 1.0;
  double servo_inertia = dem::Options{}.servo_max_inertia;
};

/// UsageError naming the quantity ("mu_e", "delta mu_e") when a setting is out of range.
void check_extraction_settings(const ExtractionSettings& s);

struct ExtractionResult {
  State state;                            ///< the eroded, re-stabilised state
  Series series;                          ///< one row per step (row 0 = the input state)
  std::vector<std::int64_t> removed_id;   ///< ids in removal order
  std::vector<std::int64_t> removed_step; ///< erosion step (1..) of each removal
  double mu_e = 0;                        ///< exact removed mass / original mass
  double mass_from_skeleton = 0;          ///< kg, force-chain criterion
  bool all_converged = true;              ///< every removal step reached equilibrium
  Vec3 hold = Vec3::Zero();               ///< the held stresses (Pa)
  Summary summary;                        ///< data-schema/state.md, kind eroded
};

/// After each removal step: (step 1.., mu_e, its re-stabilisation).
using ExtractionProgress = std::function<void(int, double, const EquilibriumReport&)>;

/// Checks (UsageError naming the quantity, InputError for an input that cannot be eroded:
/// no fines, no contacts, not in equilibrium) then runs.
ExtractionResult run_extraction(const ExtractionSettings& s, const State& in,
                                const ExtractionProgress& progress = {});

} // namespace erodem::stage
