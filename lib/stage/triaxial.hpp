#pragma once
// Drained triaxial compression (METHODS 3.3): axial strain rate on axis 1 (x), lateral
// stresses held by the servo, up to a final strain or a target stress ratio eta = q/p.
#include "core/state.hpp"
#include "dem/simulation.hpp"
#include "stage/checkpoint.hpp"
#include "stage/equilibrium.hpp"
#include "stage/summary.hpp"
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace erodem::stage {

struct TriaxialParams {
  double strain_rate = 0.01;  ///< axial eps_dot_1 (1/s, compression positive)
  double confining = 100e3;   ///< lateral stress s2 = s3 (Pa)
  double final_strain = 0.15; ///< stop at this axial strain (counted from the start state)
  double record_every = 1e-3; ///< axial-strain increment between series rows
  std::vector<double> snapshot_strains; ///< full snapshots at these axial strains
  std::optional<double> target_eta;     ///< stop when q/p reaches this and hold it
  EquilibriumCriteria hold;             ///< equilibrium while holding eta
  std::int64_t hold_max_steps = 2000000;
  double residual_window = 0.02; ///< (q/p)_residual = mean over the last 2 % of strain
  /// > 0: stop at the first record whose axial strain is this far past the largest q/p so far
  /// and whose q/p is at least peak_drop below it (a study of the peak only, e.g. `make rev`:
  /// the peak and the series up to the stop are those of the whole run; no residual)
  double stop_past_peak = 0.0;
  double peak_drop = 0.05; ///< the fall below (q/p)_max that stop_past_peak also needs
  /// a drained test holds sigma_2 and sigma_3: stop with NumericalError as soon as a row's
  /// |s_lat - target|/target exceeds this (0: never; shear --force)
  double max_lateral_error = 0.1;
};

using TriaxialSnapshot = LabelledState;

struct TriaxialResult {
  Series series;                           ///< METHODS 3.3 columns, one row per record
  std::vector<TriaxialSnapshot> snapshots; ///< chosen strains, "peak", "end"
  double qp_max = 0, eps_at_peak = 0, qp_residual = 0, max_dilatancy = 0;
  double max_lateral_error = 0;   ///< worst |s_lat - target|/target over the records
  double max_lateral_inertia = 0; ///< largest inertia number of the lateral walls (rows)
  /// worst homogenised vs wall stress mismatch over the records (METHODS 7;
  /// measure::homogenised_vs_wall_mismatch, the series column of that name)
  double max_hom_mismatch = 0;
  double max_overlap = 0; ///< largest relative overlap over the records
  bool reached_eta = false;
  bool stopped_past_peak = false; ///< stop_past_peak ended the run: qp_residual is not measured
  std::int64_t steps = 0;
};

/// Where a triaxial run is: everything a checkpoint needs to resume it exactly.
struct TriaxialProgress {
  bool started = false;
  Vec3 eps0 = Vec3::Zero();  ///< strains of the stage origin
  std::int64_t step0 = 0;    ///< DEM step count at the origin
  double next_record = 0;    ///< axial strain of the next series row
  std::size_t next_snap = 0; ///< index of the next requested snapshot strain
  double best_qp = -1e300;   ///< largest q/p recorded so far ...
  State best;                ///< ... and the state where it was recorded
  Series series;
  std::vector<TriaxialSnapshot> snapshots;
};

/// Lateral servo + axial strain control are set on `sim`; the start state's axial strain
/// is the origin. `progress(sim, eps1)` is called at every record. With `prog` from a
/// checkpoint (and `sim` built from the checkpoint's state) the run continues exactly;
/// `checkpoint(sim, prog)` is called about every `checkpoint_every` DEM steps (0: never).
TriaxialResult run_triaxial(
    dem::Simulation& sim, const TriaxialParams& p,
    const std::function<void(const dem::Simulation&, double)>& progress, TriaxialProgress& prog,
    std::int64_t checkpoint_every = 0,
    const std::function<void(const dem::Simulation&, const TriaxialProgress&)>& checkpoint = {});
inline TriaxialResult
run_triaxial(dem::Simulation& sim, const TriaxialParams& p,
             const std::function<void(const dem::Simulation&, double)>& progress = {}) {
  TriaxialProgress prog;
  return run_triaxial(sim, p, progress, prog);
}

/// One series row of METHODS 3.3 from a state (also used by erosion to log steps).
/// eps0 = strains of the stage origin (subtracted), so eps are stage strains.
void record_row(Series& s, const dem::Simulation& sim, const State& st, const Vec3& eps0,
                double strain_rate);

/// Axial stress s1 that gives q/p = eta with s2 = s3 = s_lat: s1 = s_lat (3 + 2 eta)/(3 - eta).
double axial_stress_for_eta(double eta, double s_lat);

} // namespace erodem::stage

namespace erodem::stage {

// ---- the shear stage (METHODS 3.3): a drained triaxial test of a state -------------------
struct ShearSettings {
  TriaxialParams triaxial;
  std::optional<double> friction; ///< inter-particle friction during shear (deg); else the input's
  int threads = 0;
  double density_scaling = 1.0;
  double servo_inertia = dem::Options{}.servo_max_inertia;
  /// run past the refusals: inertia number above 1e-2, contacts too soft for the axial
  /// stress of a peak (METHODS 1.3), lateral stress error above max_lateral_error
  bool force = false;
};

/// UsageError naming the quantity when a setting is out of range (before any work).
void check_shear_settings(const ShearSettings& s);

/// The parameter key of a shear's checkpoint (not the thread count: the DEM gives the same
/// bytes on any number of threads).
ParameterKey shear_parameter_key(const ShearSettings& s);

struct ShearResult {
  State state;                          ///< the end state
  Series series;                        ///< METHODS 3.3 columns
  std::vector<LabelledState> snapshots; ///< chosen strains, "peak", "end"
  Summary summary;                      ///< data-schema/state.md, kind sheared
  TriaxialResult triaxial;              ///< the indicators as numbers
  double inertia_number = 0.0;
};

/// The whole shear of `input` (its name for messages, `input_sha256` for the checkpoints):
/// the inertia-number and rigidity policies, the triaxial run (resumed from a checkpoint
/// when `ck.resume` gives one), the summary.
ShearResult run_shear(const ShearSettings& s, const State& input, const std::string& name,
                      const std::string& input_sha256, const Checkpointing& ck, const Log& log,
                      const std::function<void(const dem::Simulation&, double)>& progress = {});

} // namespace erodem::stage
