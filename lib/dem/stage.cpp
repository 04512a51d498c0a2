#include "dem/stage.hpp"
#include "core/error.hpp"
#include <cmath>

namespace erodem::dem {

EquilibriumReport equilibrium_state(const Simulation& sim, const EquilibriumCriteria& c) {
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

EquilibriumReport run_until_equilibrium(Simulation& sim, const EquilibriumCriteria& c,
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

std::vector<double> expansion_radii(const std::vector<double>& r_start,
                                    const std::vector<double>& r_target, std::int64_t s,
                                    std::int64_t n_steps) {
  const double f = n_steps > 0 ? std::min(1.0, double(s) / double(n_steps)) : 1.0;
  std::vector<double> r(r_start.size());
  for (std::size_t i = 0; i < r.size(); ++i)
    r[i] = r_start[i] + (r_target[i] - r_start[i]) * f;
  return r;
}

double inertia_number(const Simulation& sim, double strain_rate, double p) {
  if (sim.size() == 0)
    return 0.0;
  return inertia_number(strain_rate, sim.mean_mass(), sim.mean_diameter(), p);
}

CompactionReport compact_isotropic(Simulation& sim, const std::vector<double>& r_start,
                                   const std::vector<double>& r_target, const CompactionParams& p,
                                   CompactionProgress& prog, const CompactionHook& hook) {
  if (r_start.size() != sim.size() || r_target.size() != sim.size())
    throw UsageError("compact: radius arrays do not match the sample");
  CompactionReport rep;
  const std::int64_t every = std::max<std::int64_t>(1, p.criteria.check_every);
  auto next_phase = [&]() {
    ++prog.phase;
    prog.phase_steps = 0;
    if (hook)
      hook(sim, prog);
  };
  // 1. radius expansion, walls fixed, friction phi_c
  if (prog.phase == 0) {
    if (prog.phase_steps == 0) {
      sim.set_strain_origin(); // compaction strains of the input's box
      if (sim.friction() != p.phi_c_deg)
        sim.set_friction(p.phi_c_deg);
      for (int k = 0; k < 3; ++k)
        sim.fix_axis(k);
    }
    while (prog.phase_steps < p.growth_steps) {
      sim.set_radii(expansion_radii(r_start, r_target, prog.phase_steps + 1, p.growth_steps));
      sim.step(1);
      ++prog.phase_steps;
      ++prog.total_steps;
      if (hook && prog.phase_steps % every == 0 && prog.phase_steps < p.growth_steps)
        hook(sim, prog);
    }
    sim.set_radii(r_target);
    next_phase();
  }
  // 2. servo the six walls to the isotropic target, friction phi_c
  // 3. friction -> phi_shear, re-stabilise (servo on)
  for (int ph = 1; ph <= 2; ++ph) {
    if (prog.phase != ph)
      continue;
    if (prog.phase_steps == 0) {
      const double phi = ph == 1 ? p.phi_c_deg : p.phi_shear_deg;
      if (sim.friction() != phi)
        sim.set_friction(phi);
      for (int k = 0; k < 3; ++k)
        sim.set_stress_target(k, p.stress);
    }
    const std::int64_t before = prog.phase_steps;
    auto advance = [&](std::int64_t done) {
      prog.total_steps += before + done - prog.phase_steps;
      prog.phase_steps = before + done;
    };
    EquilibriumReport r =
        run_until_equilibrium(sim, p.criteria, std::max<std::int64_t>(0, p.max_steps - before),
                              [&](const Simulation& s, std::int64_t done) {
                                advance(done);
                                if (hook)
                                  hook(s, prog);
                              });
    advance(r.steps);
    r.steps = prog.phase_steps;
    (ph == 1 ? rep.servo : rep.restabilise) = r;
    if (!r.converged) {
      rep.converged = false;
      rep.steps = prog.total_steps;
      return rep;
    }
    next_phase();
  }
  rep.converged = prog.phase == 3;
  rep.steps = prog.total_steps;
  return rep;
}

} // namespace erodem::dem
