#pragma once
// Isotropic compaction (METHODS 3.2): the recipe (radius expansion with the compaction
// friction phi_c, six-wall servo to the isotropic target, friction reset and
// re-stabilisation) and the compact stage around it: phi_c given or searched for a target
// void ratio (stage/density_search.hpp), resumable from a checkpoint, with its summary.
#include "dem/simulation.hpp"
#include "stage/checkpoint.hpp"
#include "stage/density_search.hpp"
#include "stage/equilibrium.hpp"
#include "stage/summary.hpp"
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace erodem::stage {

/// Radius expansion (METHODS 3.2 step 1): radii at step s of n_steps are
/// r_start + (r_target - r_start) * s / n_steps (linear in time).
std::vector<double> expansion_radii(const std::vector<double>& r_start,
                                    const std::vector<double>& r_target, std::int64_t s,
                                    std::int64_t n_steps);

// ---- the recipe ------------------------------------------------------------------------
struct CompactionParams {
  double phi_c_deg = 35.0;           ///< compaction friction phi_c (deg)
  double phi_shear_deg = 35.0;       ///< friction after compaction (deg)
  double stress = 100e3;             ///< isotropic target (Pa)
  std::int64_t growth_steps = 20000; ///< radius expansion duration (steps)
  std::int64_t max_steps = 2000000;  ///< per phase (servo and re-stabilisation)
  /// servo and re-stabilisation: the particles put in Morton order (core/spatial_order.hpp) at
  /// the phase's start and every this many of its steps, the pair loops' memory locality
  /// (0: never). A cost knob that changes the last bits (the sums' order): README "Performance"
  std::int64_t resort_every = 50000;
  EquilibriumCriteria criteria;
};

/// Where a compaction is (also what a checkpoint needs to resume it).
struct CompactionProgress {
  int phase = 0;                ///< 0 growth, 1 servo at phi_c, 2 re-stabilise at phi_shear, 3 done
  std::int64_t phase_steps = 0; ///< steps done in the current phase
  std::int64_t total_steps = 0; ///< steps done by the whole compaction
  double e = -1.0;              ///< void ratio at the last check (-1: none yet), for progress
};

struct CompactionReport {
  EquilibriumReport servo, restabilise;
  std::int64_t steps = 0;
  bool converged = false;
};

/// Phase hook, called every criteria.check_every steps (growth and equilibrium phases)
/// and at every phase change; a checkpoint written there resumes exactly.
using CompactionHook = std::function<void(const dem::Simulation&, const CompactionProgress&)>;

/// Runs (or continues, from `prog`) the recipe: grow radii from r_start to r_target with
/// the walls fixed and friction phi_c; servo the six walls to `stress` until equilibrium;
/// set friction phi_shear and re-stabilise. `sim` must hold the state at `prog`.
CompactionReport compact_isotropic(dem::Simulation& sim, const std::vector<double>& r_start,
                                   const std::vector<double>& r_target, const CompactionParams& p,
                                   CompactionProgress& prog, const CompactionHook& hook = {});

// ---- the compact stage -----------------------------------------------------------------
/// 2: the unbalanced force ratio over particles with >= 2 contacts (1: every particle)
constexpr double unbalanced_measure_version = 2;

/// Exactly one mode: phi >= 0 (given), dr >= 0 (relative density, with the e_max and e_min
/// states) or target_ec >= 0 (intergranular void ratio); the last two search phi_c.
struct CompactSettings {
  double phi = -1.0, dr = -1.0, target_ec = -1.0;
  double tol = 0.005;       ///< search tolerance on e (or e_c), absolute
  int max_evaluations = 12; ///< search: compactions at most, bracket ends included
  double phi_shear = 35.0;  ///< friction after compaction (deg)
  double stress = 100e3;    ///< isotropic target, the shear's confining stress (Pa)
  int threads = 0;
  std::int64_t max_steps = 2000000; ///< per equilibrium phase
  std::int64_t growth_steps = 0;    ///< 0: from growth_rate
  double growth_rate = 1e-4;        ///< largest radius increase per step / smallest full radius
  // 0.002 on the measure over particles with >= 2 contacts (README "Equilibrium"): the
  // last e within 1e-4 of the converged one on 7,938 loose and 19,603 dense particles;
  // 0.01 (METHODS 2.4) left a loose e 0.019 high
  double unbalanced_tol = 0.002, stress_tol = 0.01;
  std::int64_t resort_every = CompactionParams{}.resort_every; ///< CompactionParams::resort_every
  double servo_inertia = dem::Options{}.servo_max_inertia, density_scaling = 1.0;
};

/// UsageError naming the quantity when a setting is out of range (before any work); the
/// mode (which of phi, dr, target_ec) is the caller's.
void check_compact_settings(const CompactSettings& s);

/// The sample to compact: a generated cloud (radii scaled by /summary@radius_factor) or a
/// compacted state.
struct CompactInput {
  std::string name; ///< for messages (the file)
  const State* state = nullptr;
  bool generated = true;                 ///< kind sample: radius_factor is required
  std::map<std::string, double> summary; ///< its summary values
  std::string sha256;
};

/// A bracket end of a relative-density search: the loosest (e_max) or densest (e_min) state
/// compacted from the same input with the same settings.
struct BracketState {
  std::string name; ///< for messages (how the caller names it: option and file)
  std::size_t particles = 0;
  std::string input_sha256; ///< of the file it was compacted from ("" unknown)
  std::map<std::string, double> summary;
};

struct CompactHooks {
  Log log;
  /// where the run is (every check; `final` at the end of each compaction)
  std::function<void(const dem::Simulation&, const CompactionProgress&, double phi_c, bool final)>
      progress;
};

struct CompactResult {
  State state;     ///< the answer (its original solid mass set)
  Series series;   ///< every evaluation's rows
  Summary summary; ///< data-schema/compact.md, but the wall time
};

/// The whole compaction: checks (time step, rigidity, memory), the phi_c search when one,
/// each compaction (resumed from a checkpoint when `ck.resume` gives one), the answer's
/// summary. `brackets`: {e_max, e_min} states with dr >= 0, else empty.
CompactResult run_compact(const CompactSettings& s, const CompactInput& in,
                          const std::vector<BracketState>& brackets, const Checkpointing& ck,
                          const CompactHooks& hooks);

} // namespace erodem::stage
