#include "erosion/extract.hpp"
#include "core/error.hpp"
#include "measure/void_ratio.hpp"
#include <cmath>
#include <string>

namespace erodem::erosion {

namespace {
void record(Series& s, const dem::Simulation& sim, const State& st, const Vec3& eps0, int step,
            double mu, std::size_t n_removed, double skel_mass_frac,
            const stage::EquilibriumReport& er) {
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
} // namespace

ExtractResult
run_extraction(const State& in, const ExtractParams& p, const dem::Options& dopt,
               const std::function<void(int, double, const stage::EquilibriumReport&)>& progress) {
  if (!(p.mu_target > 0))
    throw UsageError("--mu-e must be > 0");
  if (!(p.dmu > 0 && p.dmu <= p.mu_target * (1 + 1e-12)))
    throw UsageError("--delta-mu-e must be in (0, mu_e]");
  const double M0 = in.original_solid_mass > 0 ? in.original_solid_mass : [&] {
    double m = 0;
    for (std::size_t i = 0; i < in.size(); ++i)
      m += particle_mass(in, i);
    return m;
  }();
  const double mf = fine_mass(in);
  if (mf <= 0)
    throw InputError("the sample has no fines to remove");
  // The state may already be eroded: mu_e counts from the original sample.
  double current = 0;
  for (std::size_t i = 0; i < in.size(); ++i)
    current += particle_mass(in, i);
  const double mu_before = std::max(0.0, (M0 - current) / M0);
  if (p.mu_target > mu_before + mf / M0 + 1e-12)
    throw UsageError("--mu-e " + std::to_string(p.mu_target) +
                     " exceeds the fine mass available (" + std::to_string(mu_before + mf / M0) +
                     " of the original mass)");
  if (in.contacts.empty())
    throw InputError("the state has no contacts: it is not an equilibrated sample");

  dem::Simulation sim(in, dopt);
  stage::EquilibriumReport er0 = stage::equilibrium_state(sim, p.criteria);
  if (!p.allow_unequilibrated && er0.unbalanced > std::max(0.05, 5 * p.criteria.unbalanced_tol))
    throw InputError("the input is not in equilibrium (unbalanced force ratio " +
                     std::to_string(er0.unbalanced) +
                     "): re-stabilise it first or pass --allow-unequilibrated");
  ExtractResult res;
  // held stress state (METHODS 5): servo on all three axes
  Vec3 hold = sim.wall_stress();
  for (int k = 0; k < 3; ++k)
    if (in.box.control[k] == AxisControl::stress)
      hold[k] = in.box.stress_target[k];
  if (p.hold_stress)
    hold = *p.hold_stress;
  for (int k = 0; k < 3; ++k) {
    if (!(hold[k] > 0))
      throw InputError("held stress on axis " + std::to_string(k + 1) + " is not positive");
    sim.set_stress_target(k, hold[k]);
  }
  res.hold = hold;
  Rng rng(p.seed);
  sim.set_strain_origin(); // strains produced by the removal, of the input's box
  const Vec3 eps0 = sim.strain();
  State st = sim.state();
  record(res.series, sim, st, eps0, 0, mu_before, 0, 0, er0);
  double removed = mu_before * M0;
  const int n_steps = int(std::ceil((p.mu_target - mu_before) / p.dmu - 1e-9));
  for (int k = 1; k <= n_steps; ++k) {
    const double goal = std::min(p.mu_target, mu_before + k * p.dmu) * M0;
    Selection sel = select(p.criterion, st, goal - removed, rng);
    if (sel.indices.empty())
      break;
    for (std::size_t i : sel.indices) {
      res.removed_id.push_back(st.id[i]);
      res.removed_step.push_back(k);
    }
    removed += sel.mass;
    res.mass_from_skeleton += sel.mass_from_skeleton;
    sim.remove_particles(sel.indices);
    stage::EquilibriumReport er =
        stage::run_until_equilibrium(sim, p.criteria, p.max_steps_per_step);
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
  return res;
}

} // namespace erodem::erosion
