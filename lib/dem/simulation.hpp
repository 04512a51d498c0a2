#pragma once
// erodem::dem::Simulation: the soft-sphere DEM of METHODS 2 on a box of six rigid,
// frictionless walls. This is the API every stage (compact, shear, erosion) uses.
//
//   dem::Simulation sim(state, opts);         // from an erodem::State (contacts keep history)
//   sim.set_stress_target(0, 100e3);          // axis 0 servo-controlled to 100 kPa
//   sim.set_strain_rate(2, 0.01);             // axis 2 strain-controlled (compression > 0)
//   sim.step(1000);
//   Vec3 s = sim.wall_stress();  double u = sim.unbalanced_force_ratio();
//   State out = sim.state();                  // positions, velocities, contacts (fn, ft)
//
// Conventions (lib/core/state.hpp): wall w = 2*axis + side (side 0 = lower face);
// stresses and strains compression positive; eps_i = (L_i0 - L_i)/L_i0 with
// L_i0 = box.reference_size.
//
// Time integration order (one step): move particles and walls with the forces of
// the current positions (leapfrog, Cundall damping), rebuild the Verlet list when
// the skin is used up, then evaluate the contact forces at the new positions (the
// tangential increment is the relative displacement of that very step). Hence an
// exported State holds positions and the contact forces that belong to them, and a
// Simulation built from it continues bit-identically (checkpoint/resume). Within a call of
// step(n) the SIMD kernels do a step's forces and the next step's leapfrog in one pass over
// blocks of particles (Layout::fused, one thread) or in two; the order of operations of every
// particle and pair is the same, and so are the bits. The Verlet skin (Options::skin_min) is a
// cost knob only: every touching pair is in the list whatever it is.
//
// Threads: every reduction is done per particle or serially in a fixed order, so
// results are bit-identical for any thread count (and of course for the same one).
//
// Kernel selection ("scenes get only what they need", DESIGN): at every call of
// step(n) the kernel is chosen once from the scene: friction > 0 or not (tangential
// history and rotations), damping > 0 or not. No feature branch in the inner loops.
#include "core/state.hpp"
#include "dem/contact_batch.hpp"
#include "dem/pair_arrays.hpp"
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <new>
#include <string>
#include <vector>

namespace erodem::dem {

/// std::allocator with 32-byte alignment (a record of 4 doubles in one aligned 256-bit load)
template <class T> struct Aligned32 {
  using value_type = T;
  Aligned32() = default;
  template <class U> Aligned32(const Aligned32<U>&) {}
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(32)));
  }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(32)); }
  template <class U> bool operator==(const Aligned32<U>&) const { return true; }
};

/// The SIMD kernels' passes of a step (Options::layout). fused: one pass over the blocks of 256
/// particles does a block's Verlet pairs, its wall contacts, then its sums and next leapfrog,
/// while its records and particles are in the cache; separate: the pair pass, then the sums and
/// leapfrog (bitwise the same). With several threads the fused pass leaves the particles with a
/// pair from an earlier thread's range for after all ranges (4-5 % of the 50k scene's), whose
/// cost ate the gain (README "Performance"): automatic is fused on one thread, separate on more.
enum class Layout { automatic, fused, separate };

struct Options {
  int threads = 0;         ///< OpenMP threads (<= 0: OpenMP default)
  int serial_below = 1000; ///< scenes with fewer particles run on one thread
  double skin = 0.5;       ///< Verlet skin as a fraction of the smallest radius (the largest)
  /// the smallest skin (fraction of the smallest radius; >= skin: the skin is fixed). The skin
  /// follows the motion: a rebuild that comes fewer than 50 steps after the last one makes it
  /// 1.25 times larger (up to skin), one more than 200 steps after makes it 0.8 times smaller
  /// (down to skin_min). It is a cost knob only: every touching pair is in the list whatever
  /// the skin, so no result depends on it (test_dem_simd), and a slow shear's pair pass does not
  /// test the pairs a fast compaction needs (README "Performance")
  double skin_min = 0.1;
  int dt_interval = 100;   ///< steps between critical time step updates (METHODS 2.2)
  double fixed_dt = 0.0;   ///< > 0: use this time step (s) instead of the rule
  double servo_gain = 0.5; ///< fraction of the wall force error closed per step (METHODS 2.3)
  /// integral gain of the servo of a stress-controlled wall while another axis is
  /// strain-controlled (a shear's lateral walls, METHODS 2.3): each step the wall's
  /// learned speed (Box::servo_velocity) grows by this fraction of the proportional move;
  /// 0: proportional only. All-servo stages (compaction, erosion) are proportional only.
  double servo_integral = 0.05;
  double servo_max_step = 1e-3; ///< cap of a servo wall's move per step, fraction of r_min
  /// quasi-static cap of a servo wall's speed: the axis strain rate never exceeds the one
  /// of inertia number servo_max_inertia at the target stress (METHODS 2.3, 2.4), or twice
  /// the fastest imposed strain rate if that is larger (0: no cap). Without
  /// it a loose cloud is closed at I ~ 1e-2: the coarse skeleton hits the fines
  /// dynamically (overlaps > 25 %) and e depends on the servo speed (README "DEM decisions").
  double servo_max_inertia = 1e-3;
  bool health_checks = true; ///< NaN/Inf, blow-up, overlap checks (METHODS 2.2)
  /// overlap limit, fraction of the smaller radius: interpenetration, not quality. A pair
  /// overlapping by the smaller radius is not a packing (the state reader refuses it), so
  /// the DEM stops before (0.9). Blow-ups are caught by max_step_move and the NaN checks.
  /// Not lower: with the study's stiffness (kappa = 2500) a fine pinched between two coarse
  /// grains of a strong chain carries their force, ~sigma D^2, and overlaps ~2 (sigma/p)
  /// (D/d)^2/kappa of its radius and more (METHODS 1.3): 0.40 in the study-size dense shear,
  /// and a fc 0.2 L/D_max 3.5 dense shear pinched one fine along the axis from 0.36 to
  /// 0.50 over 0.6 % of strain at kinetic energy 1e-4 J (quasi-static: the old limit 0.5
  /// stopped it at 5.7 %). How soft the contacts are for the gradation is the rigidity
  /// check's question (dem/rigidity.hpp, before a stage) and the reported largest overlap's
  /// (max_relative_overlap, max_overlap_peak; stages warn above kOverlapWarn).
  double max_overlap = 0.9;
  double max_step_move = 0.1; ///< blow-up limit: displacement per step, fraction of radius
  /// density scaling F >= 1 (METHODS 2.2, a user switch; 1: off): particles of radius
  /// r < F r_min get their inertia scaled by (F r_min / r)^2, so that their critical time
  /// step sqrt(m/k_n), which grows like r, reaches the one of radius F r_min. Statics are
  /// unchanged; dynamics are not (`make accuracy` measures the effect). Kinetic energies
  /// are those of the scaled system; the inertia number (METHODS 2.4) uses the true
  /// masses, the servo cap the scaled ones. r_s is kept when particles are removed.
  double density_scaling = 1.0;
  /// the pair pass's contact law: SIMD lanes where the CPU has them (automatic), or the
  /// scalar reference; every kernel gives the same bits (dem/contact_batch.hpp)
  Kernel kernel = Kernel::automatic;
  /// SIMD kernels: how a step's passes are laid out (Layout; every layout gives the same bits)
  Layout layout = Layout::automatic;
};

/// How the time step was chosen (written to files).
enum class DtRule { pwave, contacts, fixed };
const char* dt_rule_name(DtRule r);

class Simulation {
public:
  /// Builds the scene from a state. Friction and damping come from state.material
  /// (change them with set_friction/set_damping); the wall controls from state.box.
  /// Contacts of the state (pairs and ft) are restored as the contact history.
  /// Throws InputError for an inconsistent state.
  explicit Simulation(const State& s, const Options& opt = {});
  const Options& options() const { return opt_; }

  /// Advance n steps. Throws NumericalError (naming the particle and the step) when
  /// the simulation becomes unhealthy; the object is not to be used after it (the fused pass
  /// may have moved some particles of the failing step).
  void step(std::int64_t n = 1);

  /// Export the current state (positions, velocities at the last half step, radii,
  /// box with its controls, material with current friction/damping, touching
  /// contacts with fn and ft; wall contacts with b = wall_code(w)).
  State state() const;

  // ---- material ----
  /// New friction angle (deg). Stored f_t are scaled back onto the new cone
  /// (METHODS 2.1: never creates energy); friction 0 clears the history.
  void set_friction(double deg);
  double friction() const { return friction_deg_; }
  void set_damping(double zeta);
  double damping() const { return zeta_; }

  // ---- walls (mirrored in state().box) ----
  void set_strain_rate(int axis, double rate);    ///< imposed eps_dot (1/s, compression > 0)
  void set_stress_target(int axis, double sigma); ///< servo target (Pa, compression > 0)
  void fix_axis(int axis);                        ///< walls of that axis stop
  const Box& box() const { return box_; }
  /// sigma_i = total normal force on the two walls of axis i / (2 * wall area) (Pa)
  Vec3 wall_stress() const;
  /// per wall w total normal force (N)
  const std::array<double, 6>& wall_force() const { return wall_force_; }
  /// eps_i = (L_i0 - L_i)/L_i0, L_i0 = box().reference_size (METHODS 2.3)
  Vec3 strain() const;
  /// Strains count from the current box from now on (L_i0 := L_i): every stage calls it
  /// on the state it starts from, so its strains and its imposed wall speeds
  /// (eps_dot L_i0) are those of the sample it loads, not of the generated cloud.
  void set_strain_origin() { box_.reference_size = box_.size(); }

  // ---- indicators (METHODS 2.4) ----
  /// the equilibrium measure: mean of |resultant force| over the particles with two or
  /// more touching contacts (walls included) / mean contact force magnitude (particle and
  /// wall contacts); 0 when there is none. Floating fines and one-contact rattlers are left
  /// out, as usual (they made the literal METHODS 2.4 mean depend on fc and size).
  double unbalanced_force_ratio() const;
  /// METHODS 2.4 literally (= YADE's unbalancedForce): the mean over every particle
  double unbalanced_force_ratio_all() const;
  /// translational + rotational kinetic energy from the stored (half-step) velocities (J)
  double kinetic_energy() const;
  /// kinetic energy with velocities synchronised to the positions, v + a dt/2 (J)
  double kinetic_energy_synchronized() const;
  /// elastic energy stored in the contacts: fn^2/(2K_n) + |ft|^2/(2K_t) (J)
  double elastic_energy() const;
  /// largest overlap of a touching contact, as a fraction of the smaller radius (walls:
  /// of the particle's radius); 0 without contact. An accuracy indicator (METHODS 7).
  double max_relative_overlap() const;
  /// largest relative overlap over every step this object ran, or carried in with
  /// carry_peak_relative_overlap (a resumed run: the checkpoint's value)
  double peak_relative_overlap() const { return peak_overlap_; }
  void carry_peak_relative_overlap(double v) { peak_overlap_ = std::max(peak_overlap_, v); }

  double dt() const { return dt_; }
  DtRule dt_rule() const { return dt_rule_; }
  /// the critical time step min sqrt(m/K) of the current configuration (s), METHODS 2.2
  double critical_dt() const;
  double time() const { return time_; }
  std::int64_t steps_done() const { return step_; }
  std::int64_t rebuilds() const { return rebuilds_; }
  /// whether the positions now call for a Verlet rebuild by the exact test (the largest
  /// displacement since the build); false after every step, the bound of the per-step test
  /// never lets one pass (a check of the tests)
  bool verlet_rebuild_due() const { return rebuild_due(std::sqrt(max_displacement2())); }
  /// the Verlet skin of the last rebuild, fraction of the smallest radius (Options::skin_min)
  double skin() const { return skin_frac_; }
  /// the pair-pass kernel in use (Options::kernel resolved on this CPU)
  Kernel kernel() const { return kernel_; }

  // ---- particles ----
  std::size_t size() const { return r_.size(); }
  const std::vector<Vec3>& positions() const { return x_; }
  const std::vector<Vec3>& velocities() const { return v_; }
  const std::vector<double>& radii() const { return r_; }
  const std::vector<Vec3>& forces() const { return f_; }  ///< resultant contact force (N)
  const std::vector<Vec3>& torques() const { return t_; } ///< resultant contact torque (N m)
  double mean_mass() const { return m_mean_; }            ///< over particles (kg)
  /// mean of the simulated masses (= mean_mass() without density scaling)
  double mean_simulated_mass() const { return m_mean_sim_; }
  /// per-particle simulated mass (kg): rho V, times (r_s/r)^2 under density scaling
  const std::vector<double>& simulated_masses() const { return m_; }
  double mean_diameter() const { return d_mean_; }         ///< over particles (m)
  std::size_t contact_count() const;                       ///< touching particle-particle contacts
  std::size_t pair_count() const { return pairs_.size(); } ///< Verlet pairs (touching or not)
  /// bytes held by the simulation's arrays (capacities), between steps; a Verlet rebuild
  /// briefly holds the old and the new pair arrays together
  std::size_t memory_bytes() const;
  std::size_t wall_contact_count() const; ///< touching particle-wall contacts
  /// Drop particles (indices into the current arrays) and their contacts (erosion).
  void remove_particles(std::vector<std::size_t> indices);
  /// Set every radius (m); mass, inertia and stiffness follow (radius expansion).
  void set_radii(const std::vector<double>& r);

private:
  template <bool Friction, bool Damping> void run(std::int64_t n);
  /// the next step's leapfrog, done by the SIMD gather block by block (Simulation::run):
  /// damping, dt, zeta, the blow-up limit in; the step's largest squared move, a move past
  /// the limit, and whether it was done, out
  struct NextStep {
    bool damping = false;
    double dt = 0.0, zeta = 0.0, lim = 0.0;
    double dmax2 = 0.0;
    bool bad = false, done = false;
  };
  template <bool Friction> void compute_forces(NextStep* next = nullptr);
  void compute_forces_static();
  void gather(bool friction, NextStep* next = nullptr);
  ParticleBatch particle_batch(double dt, double zeta, double lim);
  void sync_xr();
  /// x_ from xr_ where the SIMD leapfrog has moved the particles there only (x_stale_)
  void sync_x();
  void update_walls();
  double unbalanced_ratio(int min_contacts) const; ///< METHODS 2.4 over >= min_contacts
  /// whether a largest displacement since the build (m) calls for a Verlet rebuild (with the
  /// radius growth and the walls' inward motion; NaN: yes)
  bool rebuild_due(double displacement) const;
  /// rebuild if the exact largest squared displacement dmax2 calls for it, else restart the
  /// bound from it
  void maybe_rebuild(double dmax2);
  /// the step's largest squared move added to the bound; the exact test only when the bound
  /// calls for a rebuild
  void maybe_rebuild_bounded(double step_move2);
  double max_displacement2() const;
  template <bool Friction> void gather_particles(NextStep* next);
  template <bool Friction> void fused_pass(const PairBatch& pb, NextStep* next);
  template <bool Friction, class OnChange>
  std::size_t pair_chunk(const PairBatch& pb, std::int64_t c0, std::int64_t c1, double& worst,
                         OnChange&& changed);
  double wall_contact(std::size_t e);
  GatherBatch gather_batch();
  void sum_wall_forces();
  /// pair c's last force on a from its record, as contact_law made it (PairRec)
  template <bool Friction> Vec3 pair_force(std::int32_t c) const {
    const PairRec& q = pairs_.rec[std::size_t(c)];
    if constexpr (Friction)
      return q.ft - q.fn * q.n;
    else
      return -q.fn * q.n;
  }
  /// pair c's last force on a as the gather sums it: compute_forces_static's while they are in
  /// use, else from the record
  template <bool Friction> Vec3 last_force(std::int32_t c) const {
    return static_forces_ ? static_out_[std::size_t(c)].force : pair_force<Friction>(c);
  }
  /// pair c's last n x ft (the torques' direction), as last_force
  Vec3 last_n_cross_ft(std::int32_t c) const {
    const PairRec& q = pairs_.rec[std::size_t(c)];
    return static_forces_ ? static_out_[std::size_t(c)].n_cross_ft : Vec3(q.n.cross(q.ft));
  }
  /// pair c's last lever arm of a (side_b: of b), as contact_law made it: r - delta / 2 (or
  /// compute_forces_static's)
  double lever(std::int32_t c, bool side_b) const {
    if (static_forces_)
      return side_b ? static_out_[std::size_t(c)].lb : static_out_[std::size_t(c)].la;
    const std::size_t i = std::size_t(side_b ? pairs_.b[std::size_t(c)] : pairs_.a[std::size_t(c)]);
    return (r_pass_held_ ? r_pass_[i] : r_[i]) - 0.5 * pairs_.rec[std::size_t(c)].delta;
  }
  /// carry_walls: the last pass's wall forces follow their contacts (false: the particles were
  /// renumbered; compute_forces_static makes them anew)
  void rebuild(bool carry_walls = true);
  void build_gather_lists();
  void apply_live_changes();
  void apply_live_change(std::int32_t c, int side);
  void update_pair_stiffness();
  void update_particle_properties(bool rescale_radius = true);
  void update_dt();
  struct Overlap {
    double rel = 0.0;          ///< overlap / smaller radius (walls: / the particle's radius)
    std::int32_t particle = 0; ///< the smaller particle
    std::int32_t other = 0;    ///< the other particle (wall < 0)
    int wall = -1;             ///< wall w, or -1 for a particle pair
  };
  /// moved: per particle, 1 where the fused pass has integrated it (its pairs are left out)
  Overlap worst_overlap(const std::vector<std::uint8_t>* moved = nullptr) const;
  void check_health_forces(const std::vector<std::uint8_t>* moved = nullptr) const;
  [[noreturn]] void fail_particle(std::size_t i, const std::string& what) const;

  Options opt_;
  Kernel kernel_ = Kernel::scalar;
  int nt_ = 1;
  bool fused_ = false; // the fused pass (Options::layout, resolved for nt_)
  // particles (structure of arrays)
  std::vector<std::int64_t> id_;
  std::vector<std::uint8_t> fraction_;
  std::vector<double> r_, m_, inv_m_, inv_i_, kn_, kt_;
  std::vector<Vec3> x_, v_, w_, f_, t_;
  // the SIMD kernels' copy of x_ and r_: {x, y, z, r} per particle; written by sync_xr (new
  // x_ or r_) and by the SIMD leapfrog
  std::vector<double, Aligned32<double>> xr_;
  // the SIMD leapfrog moves the particles in xr_ only (README "Performance"): x_ is behind it
  // from there until sync_x (at the end of each run call, and before whatever reads x_ inside
  // one: the Verlet build, the exact displacement test, the time step, the health checks)
  bool x_stale_ = false;
  // Verlet pairs (sorted by a then b), their history and their last force
  PairArrays pairs_;
  std::vector<std::int32_t> own_start_;          // CSR: pairs with a == i
  std::vector<std::int32_t> in_start_, in_list_; // CSR: pairs with b == i
  // the SIMD gather's lists (GatherBatch): the particles by their live pair count, and per
  // particle its slots: its live pairs with a == i then those with b == i (bit 31), glive_ of
  // them, then the others; gpos_: a particle's position in gorder_
  std::vector<std::int32_t> gorder_, gstart_, glive_, gpos_;
  std::vector<std::uint32_t> gentry_;
  std::vector<std::vector<std::int32_t>> live_changes_; // per thread, one pair pass
  // the SIMD pair pass: touching pairs per block of the last pass, the threads' block ranges
  std::vector<std::int32_t> block_touch_;
  std::vector<std::int64_t> split_pairs_;
  // the SIMD gather: live entries per block of particles, the threads' block ranges
  std::vector<std::int32_t> gblock_live_;
  std::vector<std::int64_t> split_gather_;
  // the fused pass (fused_pass, with several threads only where asked): the threads' ranges of
  // gather blocks; the deferred particles (in a thread's range, with a pair whose a is in an
  // earlier thread's range: their sums and leapfrog wait for all threads' pairs), placed last in
  // their block's gorder_ slots, gnd_[k] the others of block k; the blocks that were integrated in
  // the pass; per thread the live changes of deferred particles' slots (pair | side << 31), applied
  // after the pass
  std::vector<std::int64_t> split_fused_;
  std::vector<std::uint8_t> gdeferred_, gdone_;
  std::vector<std::int32_t> gnd_, rest_; // rest_: the blocks left for after the pass
  std::vector<std::vector<std::uint32_t>> live_queue_;
  std::vector<double> kn_pair_, kt_pair_; // the SIMD pair pass's K_n, K_t per Verlet pair
  // the forces of compute_forces_static (per pair), in use until the next pair pass
  std::vector<PairOut> static_out_;
  bool static_forces_ = false;
  // the radii of the last pair pass, while set_radii has changed r_ since (the lever arms of
  // the records are those of the pass: lever)
  std::vector<double> r_pass_;
  bool r_pass_held_ = false;
  // wall candidates (sorted by particle then wall)
  std::vector<std::int32_t> wp_;
  std::vector<std::int8_t> ww_;
  std::vector<double> wfn_;
  std::vector<std::int32_t> wstart_;
  // Verlet bookkeeping
  std::vector<Vec3> x_build_;
  std::vector<double> r_build_;
  Box box_build_;
  double skin_ = 0.0;
  double skin_frac_ = -1.0;     // the skin as a fraction of r_min_ (< 0: not set yet)
  std::int64_t step_built_ = 0; // step_ at the last rebuild
  double dr_max_ = 0.0;         // largest radius increase since the last build
  // a bound on the largest displacement since the build (maybe_rebuild_bounded), its
  // per-step rounding allowance, and the relative slack on each term (the sums' rounding)
  double disp_bound_ = 0.0, disp_margin_ = 0.0;
  static constexpr double kBoundSlack = 1e-6;
  std::int64_t rebuilds_ = 0;
  // walls
  Box box_;
  std::array<double, 6> wall_force_{};
  std::array<double, 6> wall_stiff_{};
  // material and time
  Material mat_;
  double friction_deg_ = 0.0, tan_phi_ = 0.0, zeta_ = 0.0;
  double dt_ = 0.0;
  DtRule dt_rule_ = DtRule::pwave;
  double time_ = 0.0;
  std::int64_t step_ = 0;
  double original_solid_mass_ = 0.0;
  double r_min_ = 0.0;
  double m_mean_ = 0.0, d_mean_ = 0.0;
  double peak_overlap_ = 0.0; // largest relative overlap of any step of this object
  double ds_radius_ = 0.0;    // density scaling radius r_s = F r_min
  double m_mean_sim_ = 0.0;   // mean simulated (scaled) mass
};

} // namespace erodem::dem
