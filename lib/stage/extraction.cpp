#include "stage/extraction.hpp"
#include "core/error.hpp"
#include "core/solid_mass.hpp"
#include "measure/void_ratio.hpp"
#include <algorithm>
#include <cmath>
#include <string>

namespace erodem::stage {

namespace {
void record(Series& s, const dem::Simulation& sim, const State& st, const Vec3& eps0, int step,
            double mu, std::size_t n_removed, double skel_mass_frac, const EquilibriumReport& er) {
  const measure::VoidRatios vr = measure::void_ratios(st);
  const Vec3 eps = sim.strain() - eps0, sig = sim.wall_stress();
  s.push("step", double(sim.steps_done()));
  s.push("time", sim.time());
  s.push("erosion_step", step);
  s.push("mu_e", mu);
  s.push("n_removed", double(n_removed));
  s.push("skeleton_mass_fraction", skel_mass_frac);
  s.push("e", vr.e);
  s.push("e_c", vr.e_c);
  s.push("e_f", vr.e_f);
  s.push("fc", vr.fc);
  s.push_strain_stress(eps, sig);
  s.push("restabilise_steps", double(er.steps));
  s.push("unbalanced", er.unbalanced);
  s.push("max_stress_error", er.max_stress_error);
  s.push("converged", er.converged ? 1.0 : 0.0);
}

/// The summary of the eroded state (data-schema/state.md, kind eroded).
Summary summary_of(const ExtractionSettings& s, ExtractionResult& r) {
  const auto last = [&](const char* c) { return r.series.columns[r.series.column(c)].back(); };
  Summary sm;
  sm.set("criterion", std::string(erosion::criterion_name(s.criterion)));
  sm.set("mu_e", r.mu_e);
  sm.set("mu_e_target", s.mu_target);
  sm.set("delta_mu_e", s.dmu);
  sm.set("density_scaling", s.density_scaling);
  sm.set("servo_inertia", s.servo_inertia);
  sm.set("n_removed", double(r.removed_id.size()));
  sm.set("mass_from_skeleton_fraction",
         r.mu_e > 0 ? r.mass_from_skeleton / (r.mu_e * r.state.original_solid_mass) : 0.0);
  for (const char* c : {"e", "e_c", "e_f", "fc", "eps_v", "unbalanced", "max_stress_error"})
    sm.set(c, last(c));
  sm.set("all_converged", r.all_converged ? 1.0 : 0.0);
  sm.set("hold_s1", r.hold[0]);
  sm.set("hold_s2", r.hold[1]);
  sm.set("hold_s3", r.hold[2]);
  return sm;
}
} // namespace

void check_extraction_settings(const ExtractionSettings& s) {
  if (!(s.mu_target > 0))
    throw UsageError("mu_e must be > 0");
  if (!(s.dmu > 0 && s.dmu <= s.mu_target * (1 + 1e-12)))
    throw UsageError("delta mu_e must be in (0, mu_e]");
}

ExtractionResult run_extraction(const ExtractionSettings& s, const State& in,
                                const ExtractionProgress& progress) {
  check_extraction_settings(s);
  const double M0 = original_solid_mass(in);
  const double mf = erosion::fine_mass(in);
  if (mf <= 0)
    throw InputError("the sample has no fines to remove");
  // The state may already be eroded: mu_e counts from the original sample.
  const double current = solid_mass(in);
  const double mu_before = std::max(0.0, (M0 - current) / M0);
  if (s.mu_target > mu_before + mf / M0 + 1e-12)
    throw UsageError("mu_e " + std::to_string(s.mu_target) + " exceeds the fine mass available (" +
                     std::to_string(mu_before + mf / M0) + " of the original mass)");
  if (in.contacts.empty())
    throw InputError("the state has no contacts: it is not an equilibrated sample");

  dem::Options dopt;
  dopt.threads = s.threads;
  dopt.density_scaling = s.density_scaling;
  dopt.servo_max_inertia = s.servo_inertia;
  dem::Simulation sim(in, dopt);
  EquilibriumReport er0 = equilibrium_state(sim, s.criteria);
  if (!s.allow_unequilibrated && er0.unbalanced > std::max(0.05, 5 * s.criteria.unbalanced_tol))
    throw InputError("the input is not in equilibrium (unbalanced force ratio " +
                     std::to_string(er0.unbalanced) +
                     "): re-stabilise it first or allow an unequilibrated input");
  ExtractionResult res;
  // held stress state (METHODS 5): servo on all three axes
  Vec3 hold = sim.wall_stress();
  for (int k = 0; k < 3; ++k)
    if (in.box.control[k] == AxisControl::stress)
      hold[k] = in.box.stress_target[k];
  if (s.hold_stress)
    hold = *s.hold_stress;
  for (int k = 0; k < 3; ++k) {
    if (!(hold[k] > 0))
      throw InputError("held stress on axis " + std::to_string(k + 1) + " is not positive");
    sim.set_stress_target(k, hold[k]);
  }
  res.hold = hold;
  Rng rng(s.seed);
  sim.set_strain_origin(); // strains produced by the removal, of the input's box
  const Vec3 eps0 = sim.strain();
  State st = sim.state();
  record(res.series, sim, st, eps0, 0, mu_before, 0, 0, er0);
  double removed = mu_before * M0;
  const int n_steps = int(std::ceil((s.mu_target - mu_before) / s.dmu - 1e-9));
  for (int k = 1; k <= n_steps; ++k) {
    const double goal = std::min(s.mu_target, mu_before + k * s.dmu) * M0;
    erosion::Selection sel = erosion::select(s.criterion, st, goal - removed, rng);
    if (sel.indices.empty())
      break;
    for (std::size_t i : sel.indices) {
      res.removed_id.push_back(st.id[i]);
      res.removed_step.push_back(k);
    }
    removed += sel.mass;
    res.mass_from_skeleton += sel.mass_from_skeleton;
    sim.remove_particles(sel.indices);
    EquilibriumReport er = run_until_equilibrium(sim, s.criteria, s.max_steps_per_step);
    res.all_converged = res.all_converged && er.converged;
    st = sim.state();
    record(res.series, sim, st, eps0, k, removed / M0, sel.indices.size(),
           sel.mass > 0 ? sel.mass_from_skeleton / sel.mass : 0, er);
    if (progress)
      progress(k, removed / M0, er);
  }
  res.mu_e = removed / M0;
  st.original_solid_mass = M0;
  res.state = std::move(st);
  res.summary = summary_of(s, res);
  return res;
}

} // namespace erodem::stage
