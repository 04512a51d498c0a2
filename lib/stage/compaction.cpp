#include "stage/compaction.hpp"
#include "core/error.hpp"
#include "core/solid_mass.hpp"
#include "core/spatial_order.hpp"
#include "dem/rigidity.hpp"
#include "dem/time_step.hpp"
#include "measure/contact_geometry.hpp"
#include "measure/coordination.hpp"
#include "measure/stress.hpp"
#include "measure/void_ratio.hpp"
#include <cmath>
#include <cstdio>
#include <memory>
#include <unistd.h>

namespace erodem::stage {

std::vector<double> expansion_radii(const std::vector<double>& r_start,
                                    const std::vector<double>& r_target, std::int64_t s,
                                    std::int64_t n_steps) {
  const double f = n_steps > 0 ? std::min(1.0, double(s) / double(n_steps)) : 1.0;
  std::vector<double> r(r_start.size());
  for (std::size_t i = 0; i < r.size(); ++i)
    r[i] = r_start[i] + (r_target[i] - r_start[i]) * f;
  return r;
}

namespace {
// the simulation anew from its state in Morton order: a Simulation made from a state continues
// it bit for bit (checkpoints), here in another storage order
void morton_resort(dem::Simulation& sim) {
  const dem::Options o = sim.options();
  const double peak = sim.peak_relative_overlap();
  State s = sim.state();
  spatial_order(s, false);
  sim = dem::Simulation(s, o);
  sim.carry_peak_relative_overlap(peak);
}
} // namespace

CompactionReport compact_isotropic(dem::Simulation& sim, const std::vector<double>& r_start,
                                   const std::vector<double>& r_target, const CompactionParams& p,
                                   CompactionProgress& prog, const CompactionHook& hook) {
  if (r_start.size() != sim.size() || r_target.size() != sim.size())
    throw UsageError("compaction: radius arrays do not match the sample");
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
    // in pieces of resort_every steps (from the phase's start, so a resumed run re-sorts where
    // the uninterrupted one does), each begun with the particles in Morton order
    EquilibriumReport r;
    for (;;) {
      const std::int64_t before = prog.phase_steps;
      if (p.resort_every > 0 && before % p.resort_every == 0)
        morton_resort(sim);
      const std::int64_t budget = std::max<std::int64_t>(0, p.max_steps - before);
      const std::int64_t piece =
          p.resort_every > 0 ? std::min(budget, p.resort_every - before % p.resort_every) : budget;
      auto advance = [&](std::int64_t done) {
        prog.total_steps += before + done - prog.phase_steps;
        prog.phase_steps = before + done;
      };
      r = run_until_equilibrium(sim, p.criteria, piece,
                                [&](const dem::Simulation& s, std::int64_t done) {
                                  advance(done);
                                  if (hook)
                                    hook(s, prog);
                                });
      advance(r.steps);
      if (r.converged || prog.phase_steps >= p.max_steps || r.steps < piece)
        break;
    }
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

// ---- the compact stage -----------------------------------------------------------------
void check_compact_settings(const CompactSettings& s) {
  if (!(s.tol > 0))
    throw UsageError("search tolerance must be > 0");
  if (!(s.phi_shear >= 0 && s.phi_shear < 90))
    throw UsageError("friction must be in [0, 90)");
  if (!(s.stress > 0))
    throw UsageError("confining stress must be > 0 Pa");
  if (s.threads < 0)
    throw UsageError("threads must be >= 0");
  if (s.growth_steps < 0)
    throw UsageError("growth steps must be >= 0");
  if (s.max_steps <= 0)
    throw UsageError("max steps must be > 0");
  if (!(s.growth_rate > 0 && s.growth_rate < 0.1))
    throw UsageError("growth rate must be in (0, 0.1)");
  if (!(s.unbalanced_tol > 0))
    throw UsageError("unbalanced force tolerance must be > 0");
  if (!(s.stress_tol > 0))
    throw UsageError("stress tolerance must be > 0");
  if (s.max_evaluations < 3)
    throw UsageError("max evaluations must be >= 3");
}

namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v); // every digit: the values refused differ
  return b;
}

/// e_max and e_min mean something only for the same sample compacted the same way
/// (same stress, final friction, equilibrium criteria, servo cap and density scaling)
void check_bracket(const BracketState& f, const CompactSettings& s, std::size_t n,
                   const CompactInput& in) {
  const std::pair<const char*, double> same[] = {
      {"stress_target", s.stress},          {"phi_shear", s.phi_shear},
      {"unbalanced_tol", s.unbalanced_tol}, {"stress_tol", s.stress_tol},
      {"servo_inertia", s.servo_inertia},   {"density_scaling", s.density_scaling}};
  const auto has = [&](const char* k) { return f.summary.count(k) != 0; };
  // before 2026-12-16 the unbalanced force ratio was the all-particle mean (no key)
  if (!has("unbalanced_measure") ||
      f.summary.at("unbalanced_measure") != unbalanced_measure_version)
    throw InputError(f.name + ": compacted with the older all-particle unbalanced force measure "
                              "(its equilibrium is not this run's): compact it again");
  if (f.particles != n)
    throw InputError(f.name + ": not the same sample (particle count)");
  if (!f.input_sha256.empty() && f.input_sha256 != in.sha256)
    throw InputError(f.name + ": compacted from another file than " + in.name +
                     " (input SHA-256 differs)");
  for (const auto& [key, v] : same)
    if (has(key) && !(std::abs(f.summary.at(key) - v) <= 1e-12 * std::max(std::abs(v), 1e-300)))
      throw InputError(f.name + ": summary " + key + " = " + num(f.summary.at(key)) +
                       " but this run uses " + num(v) +
                       " (e_max/e_min must come from the same settings)");
  if (!has("e"))
    throw InputError(f.name + ": /summary@e missing");
}

/// the whole resumable run: every evaluation of phi_c and the step where it stands
struct RunState {
  std::vector<SearchPoint> points; // finished evaluations
  double current_phi = -1.0;       // evaluation in progress (-1: none)
  CompactionProgress prog;
  Series series;
};

} // namespace

CompactResult run_compact(const CompactSettings& cf, const CompactInput& in,
                          const std::vector<BracketState>& brackets, const Checkpointing& ck,
                          const CompactHooks& hooks) {
  check_compact_settings(cf);
  const Log& log = hooks.log;
  const State& st = *in.state;
  const std::size_t n = st.size();
  if (n == 0)
    throw InputError(in.name + ": the sample has no particle");
  double rf = 1.0;
  if (in.generated) {
    if (in.summary.count("radius_factor") == 0)
      throw InputError(in.name + ": /summary@radius_factor missing (not a generated sample)");
    rf = in.summary.at("radius_factor");
  }
  if (!(rf > 0 && rf <= 1))
    throw InputError(in.name + ": radius_factor must be in (0, 1]");
  std::vector<double> r_target = st.radius;
  for (double& r : r_target)
    r /= rf;
  std::int64_t growth_steps = cf.growth_steps;
  if (growth_steps == 0) {
    double grow = 0.0, rmin_t = r_target[0];
    for (std::size_t i = 0; i < n; ++i) {
      grow = std::max(grow, r_target[i] - st.radius[i]);
      rmin_t = std::min(rmin_t, r_target[i]);
    }
    growth_steps = std::int64_t(std::ceil(grow / (cf.growth_rate * rmin_t)));
  }
  const Material& m = st.material;
  const bool searching = cf.phi < 0;
  // no damping and a frictionless compaction: only the servo walls take energy out, so
  // equilibrium is slow (stability table: 1.5M steps at alpha 0.8, more than 2M at 0.2)
  if (m.damping == 0.0 && (cf.phi == 0.0 || searching))
    log.warning(std::string("damping 0 and a frictionless compaction (phi_c = 0") +
                (searching ? ", a bracket end of the search" : "") +
                "): only the servo walls dissipate energy, equilibrium may take millions of "
                "steps");
  // refuse a time step below 1e-12 s (P-wave estimate at full size, METHODS 2.2)
  double rmin = r_target[0];
  for (double r : r_target)
    rmin = std::min(rmin, r);
  const double dt_est = dem::p_wave_dt(m, rmin);
  if (!(dt_est >= 1e-12))
    throw InputError(in.name + ": radii and stiffness give a time step of " +
                     std::to_string(dt_est) + " s (< 1e-12 s)");
  // METHODS 1.3 rigidity: refuse a scene whose pinched fines would overlap their radius
  double rmax = r_target[0];
  for (double r : r_target)
    rmax = std::max(rmax, r);
  const dem::RigidityCheck rig = dem::check_rigidity(m.kn_over_d, cf.stress, 2 * rmin, 2 * rmax);
  if (rig.refuse)
    throw UsageError(in.name + " at the confining stress: " + rig.message);
  if (!rig.message.empty())
    log.warning(rig.message);
  // refuse what would not fit in memory (particles, Verlet pairs, grids: ~2.5 kB each)
  const double need = 2500.0 * double(n);
  const double have = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
  if (have > 0 && need > 0.8 * have)
    throw InputError(in.name + ": " + std::to_string(n) + " particles need about " +
                     std::to_string(need / 1e9) + " GB, more than this machine has");

  // search setup
  SearchSetup ss;
  ss.tol = cf.tol;
  ss.max_evaluations = cf.max_evaluations;
  std::vector<SearchPoint> known;
  if (cf.dr >= 0) {
    if (brackets.size() != 2)
      throw UsageError("relative density: the e_max and e_min states are required");
    for (const BracketState& b : brackets)
      check_bracket(b, cf, n, in);
    const BracketState &fmax = brackets[0], &fmin = brackets[1];
    const double emax = fmax.summary.at("e"), emin = fmin.summary.at("e");
    if (!(emax > emin))
      throw InputError("e_max (" + fmax.name + ") must exceed e_min (" + fmin.name + ")");
    ss.target = void_ratio_for_relative_density(cf.dr, emax, emin);
    ss.phi_lo = fmin.summary.count("phi_c") ? fmin.summary.at("phi_c") : 0.0;
    ss.phi_hi = fmax.summary.count("phi_c") ? fmax.summary.at("phi_c") : 35.0;
    known = {{ss.phi_lo, emin}, {ss.phi_hi, emax}};
  } else if (cf.target_ec >= 0) {
    ss.target = cf.target_ec;
  }

  // parameters that must match to resume (not the step budgets or checkpoint interval)
  Checkpoint tags;
  tags.stage = "compact";
  tags.input_sha256 = in.sha256;
  tags.parameters = {{"phi", cf.phi},
                     {"dr", cf.dr},
                     {"target_ec", cf.target_ec},
                     {"tol", cf.tol},
                     {"phi_shear", cf.phi_shear},
                     {"stress", cf.stress},
                     {"threads", double(cf.threads)},
                     {"growth_steps", double(growth_steps)},
                     {"unbalanced_tol", cf.unbalanced_tol},
                     {"stress_tol", cf.stress_tol},
                     {"servo_inertia", cf.servo_inertia},
                     {"resort_every", double(cf.resort_every)},
                     {"density_scaling", cf.density_scaling},
                     {"unbalanced_measure", unbalanced_measure_version}};

  dem::Options dopt;
  dopt.threads = cf.threads;
  dopt.servo_max_inertia = cf.servo_inertia;
  dopt.density_scaling = cf.density_scaling;
  CompactionParams cp;
  cp.phi_shear_deg = cf.phi_shear;
  cp.stress = cf.stress;
  cp.growth_steps = growth_steps;
  cp.max_steps = cf.max_steps;
  cp.resort_every = cf.resort_every;
  cp.criteria.unbalanced_tol = cf.unbalanced_tol;
  cp.criteria.stress_tol = cf.stress_tol;
  // checkpoints at equilibrium checks only: the interval rounded up to a multiple of them
  const std::int64_t ck_every =
      ck.write && ck.every > 0
          ? ((ck.every + cp.criteria.check_every - 1) / cp.criteria.check_every) *
                cp.criteria.check_every
          : 0;

  RunState rs;
  std::unique_ptr<dem::Simulation> sim;
  if (ck.resume)
    if (std::optional<Checkpoint> c = ck.resume(tags)) {
      rs.prog.phase = int(c->get("phase"));
      rs.prog.phase_steps = std::int64_t(c->get("phase_steps"));
      rs.prog.total_steps = std::int64_t(c->get("total_steps"));
      rs.current_phi = c->get("current_phi");
      const auto np = std::size_t(c->get("points"));
      for (std::size_t i = 0; i < np; ++i)
        rs.points.push_back(
            {c->get("phi_" + std::to_string(i)), c->get("value_" + std::to_string(i))});
      rs.series = c->series;
      if (rs.current_phi >= 0) {
        sim = std::make_unique<dem::Simulation>(c->state, dopt);
        sim->carry_peak_relative_overlap(c->get("max_overlap_peak"));
      }
    }
  if (rs.points.empty() && !known.empty())
    rs.points = known;
  auto write_checkpoint = [&](const dem::Simulation& s) {
    Checkpoint c = tags;
    c.state = s.state();
    c.series = rs.series;
    c.progress["phase"] = double(rs.prog.phase);
    c.progress["phase_steps"] = double(rs.prog.phase_steps);
    c.progress["total_steps"] = double(rs.prog.total_steps);
    c.progress["current_phi"] = rs.current_phi;
    c.progress["points"] = double(rs.points.size());
    c.progress["max_overlap_peak"] = s.peak_relative_overlap();
    for (std::size_t i = 0; i < rs.points.size(); ++i) {
      c.progress["phi_" + std::to_string(i)] = rs.points[i].phi;
      c.progress["value_" + std::to_string(i)] = rs.points[i].value;
    }
    ck.write(c);
  };

  auto value_of = [&](const measure::VoidRatios& v) { return cf.target_ec >= 0 ? v.e_c : v.e; };
  std::int64_t last_ck = rs.prog.total_steps;
  CompactionReport rep;
  State final_state;
  bool have_final = false;
  SearchStep sstep;
  auto col = [&](const std::string& name, double v) { rs.series.push(name, v); };
  for (;;) {
    double phi = cf.phi;
    const bool fresh = rs.current_phi < 0; // a new evaluation (not a resumed one)
    if (searching) {
      if (rs.current_phi >= 0) {
        phi = rs.current_phi;
      } else {
        sstep = search_next(ss, rs.points);
        if (sstep.done)
          break;
        phi = sstep.next_phi;
      }
    }
    if (fresh || !sim) {
      sim = std::make_unique<dem::Simulation>(st, dopt);
      rs.prog = {};
      last_ck = 0; // each evaluation counts its steps from 0: its checkpoints every ck_every
    }
    rs.current_phi = phi;
    cp.phi_c_deg = phi;
    auto hook = [&](const dem::Simulation& s, const CompactionProgress& p) {
      rs.prog = p;
      const measure::VoidRatios v = measure::void_ratios(s.state());
      rs.prog.e = v.e;
      const Vec3 sg = s.wall_stress();
      col("step", double(s.steps_done()));
      col("time", s.time());
      col("phi_c", phi);
      col("phase", p.phase);
      col("e", v.e);
      col("p", measure::mean_stress(sg));
      col("unbalanced", s.unbalanced_force_ratio());
      col("unbalanced_all", s.unbalanced_force_ratio_all());
      if (hooks.progress)
        hooks.progress(s, rs.prog, phi, false);
      if (ck_every > 0 && p.total_steps - last_ck >= ck_every) {
        write_checkpoint(s);
        last_ck = p.total_steps;
      }
    };
    rep = compact_isotropic(*sim, st.radius, r_target, cp, rs.prog, hook);
    if (hooks.progress)
      hooks.progress(*sim, rs.prog, phi, true);
    if (!rep.converged) {
      char b[200];
      const Vec3 sw = sim->wall_stress();
      std::snprintf(b, sizeof b,
                    " (unbalanced %.3g for a tolerance %.3g; wall stresses %.4g %.4g %.4g kPa)",
                    sim->unbalanced_force_ratio(), cp.criteria.unbalanced_tol, sw[0] / 1e3,
                    sw[1] / 1e3, sw[2] / 1e3);
      throw BudgetError("compaction at phi_c = " + std::to_string(phi) +
                        " did not reach equilibrium within the step budget of " +
                        std::to_string(cf.max_steps) + " steps per phase" + b);
    }
    final_state = sim->state();
    have_final = true;
    const double val = value_of(measure::void_ratios(final_state));
    rs.points.push_back({phi, val});
    rs.current_phi = -1.0;
    if (!searching)
      break;
    char b[160];
    std::snprintf(b, sizeof b, "phi_c %.4f deg -> %s = %.5f (target %.5f)", phi,
                  cf.target_ec >= 0 ? "e_c" : "e", val, ss.target);
    log.info(b);
    // the final state must be the answer: if the search ends on an earlier point,
    // that one is recomputed below (deterministic)
  }
  bool search_converged = true;
  if (searching) {
    if (sstep.unreachable)
      throw UsageError("target " + std::to_string(ss.target) + " is outside the reachable range [" +
                       std::to_string(rs.points[0].value) + ", " +
                       std::to_string(rs.points[1].value) + "] of phi_c in [" +
                       std::to_string(ss.phi_lo) + ", " + std::to_string(ss.phi_hi) + "]");
    search_converged = sstep.converged;
    if (!search_converged)
      log.warning("search stopped after " + std::to_string(cf.max_evaluations) + " evaluations");
    const double best_phi = rs.points[sstep.best].phi;
    if (!have_final || rs.points.back().phi != best_phi || sstep.best != rs.points.size() - 1) {
      // answer is a bracket end read from a file, or an earlier point: recompute it
      sim = std::make_unique<dem::Simulation>(st, dopt);
      CompactionProgress pr;
      cp.phi_c_deg = best_phi;
      rep = compact_isotropic(*sim, st.radius, r_target, cp, pr);
      if (!rep.converged) // not checkpointed: the search's answer computed again
        throw NumericalError(
            "compaction at the search's answer phi_c = " + std::to_string(best_phi) +
            " did not reach equilibrium within the step budget of " + std::to_string(cf.max_steps) +
            " steps per phase: rerun with a larger --max-steps");
      final_state = sim->state();
      rs.prog = pr;
    }
    cp.phi_c_deg = best_phi;
  }

  // ---- the answer's summary ----
  CompactResult out;
  out.state = final_state;
  // written in Morton order, ids kept: the compaction has moved the particles far from the
  // cloud's order, and the next stage's pair loops read them by neighbourhood (README
  // "Performance")
  spatial_order(out.state, false);
  out.state.original_solid_mass = original_solid_mass(out.state);
  out.series = rs.series;
  const measure::VoidRatios v = measure::void_ratios(out.state);
  const measure::Coordination co = measure::coordination(out.state);
  const measure::HomogenisedStress hs = measure::homogenised_stress(out.state);
  const Vec3 sw = sim->wall_stress();
  Summary& S = out.summary;
  S.set("phi_c", cp.phi_c_deg);
  S.set("phi_shear", cf.phi_shear);
  S.set("stress_target", cf.stress);
  S.set("e", v.e);
  S.set("n", v.n);
  S.set("e_c", v.e_c);
  S.set("e_f", v.e_f);
  S.set("fc", v.fc);
  S.set("N_C_CC", co.N_C_CC);
  S.set("N_C_CF", co.N_C_CF);
  S.set("N_C_CF_study", co.N_C_CF_study);
  S.set("N_F_FF", co.N_F_FF);
  S.set("Z", co.Z);
  S.set("Z_mech", co.Z_mech);
  for (int k = 0; k < 3; ++k) {
    S.set("sigma_" + std::to_string(k + 1), sw[k]);
    S.set("sigma_h_" + std::to_string(k + 1), hs.total(k, k));
  }
  const double p = measure::mean_stress(sw);
  S.set("p", p);
  S.set("q", measure::deviator_stress(sw));
  S.set("homogenised_vs_wall_mismatch", measure::homogenised_vs_wall_mismatch(hs.total, sw));
  S.set("unbalanced", sim->unbalanced_force_ratio());
  S.set("unbalanced_all", sim->unbalanced_force_ratio_all());
  S.set("unbalanced_measure", unbalanced_measure_version);
  S.set("max_overlap", sim->max_relative_overlap());
  S.set("max_overlap_peak", sim->peak_relative_overlap());
  if (const std::string w = dem::overlap_warning(sim->peak_relative_overlap()); !w.empty())
    log.warning(w);
  S.set("kappa", rig.kappa);
  S.set("fine_overlap_estimate", rig.fine_overlap);
  S.set("stress_error", std::max(rep.restabilise.max_stress_error, 0.0));
  S.set("steps", double(rs.prog.total_steps));
  S.set("growth_steps", double(growth_steps));
  S.set("servo_steps", double(rep.servo.steps));
  S.set("servo_inertia", cf.servo_inertia);
  S.set("unbalanced_tol", cf.unbalanced_tol);
  S.set("stress_tol", cf.stress_tol);
  S.set("density_scaling", cf.density_scaling);
  S.set("restabilise_steps", double(rep.restabilise.steps));
  S.set("dt", sim->dt());
  S.set("dt_rule", std::string(dem::dt_rule_name(sim->dt_rule())));
  S.set("kinetic_energy", sim->kinetic_energy());
  if (searching) {
    S.set("search_target", ss.target);
    S.set("search_evaluations", double(rs.points.size()));
    S.set("search_converged", search_converged ? 1.0 : 0.0);
  }
  return out;
}

} // namespace erodem::stage
