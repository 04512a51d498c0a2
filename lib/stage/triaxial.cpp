#include "stage/triaxial.hpp"
#include "core/error.hpp"
#include "dem/rigidity.hpp"
#include "measure/contact_geometry.hpp"
#include "measure/coordination.hpp"
#include "measure/stress.hpp"
#include "measure/void_ratio.hpp"
#include "stage/inertia.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace erodem::stage {

double axial_stress_for_eta(double eta, double s_lat) {
  if (!(eta < 3))
    throw UsageError("eta = q/p must be < 3 in triaxial compression");
  return s_lat * (3 + 2 * eta) / (3 - eta); // METHODS 2.3: q = s1 - s3, p = (s1 + 2 s3)/3
}

void record_row(Series& s, const dem::Simulation& sim, const State& st, const Vec3& eps0,
                double strain_rate) {
  const Vec3 eps = sim.strain() - eps0;
  const Vec3 sig = sim.wall_stress();
  const double p = measure::mean_stress(sig), q = measure::deviator_stress(sig);
  const measure::VoidRatios vr = measure::void_ratios(st);
  const measure::Coordination z = measure::coordination(st);
  const Mat3 hom = measure::homogenised_stress(st).total; // METHODS 4, the one formula
  // inertia number of the lateral walls (METHODS 2.4 with their strain rate since the
  // previous row): shows whether holding sigma_2, sigma_3 made the test dynamic
  double lat_rate = 0.0;
  if (s.rows() > 0) {
    const auto last = [&](const char* n) { return s.columns[s.column(n)].back(); };
    const double dt_row = sim.time() - last("time");
    if (dt_row > 0)
      lat_rate =
          std::max(std::abs(eps[1] - last("eps_2")), std::abs(eps[2] - last("eps_3"))) / dt_row;
  }
  s.push("step", double(sim.steps_done()));
  s.push("time", sim.time());
  s.push_strain_stress(eps, sig);
  s.push("p", p);
  s.push("q", q);
  s.push("q_over_p", p != 0 ? q / p : 0.0);
  s.push("p_homogenised", hom.trace() / 3);
  // METHODS 7's indicator, the one definition (measure/stress.hpp)
  s.push("homogenised_vs_wall_mismatch", measure::homogenised_vs_wall_mismatch(hom, sig));
  s.push("e", vr.e);
  s.push("e_c", vr.e_c);
  s.push("e_f", vr.e_f);
  s.push("fc", vr.fc);
  s.push("N_C_CC", z.N_C_CC);
  s.push("N_C_CF_study", z.N_C_CF_study);
  s.push("N_F_FF", z.N_F_FF);
  s.push("Z", z.Z);
  s.push("unbalanced", sim.unbalanced_force_ratio());
  s.push("inertia_number", inertia_number(sim, std::abs(strain_rate), std::max(p, 1e-30)));
  s.push("inertia_number_lateral", inertia_number(sim, lat_rate, std::max(p, 1e-30)));
  s.push("kinetic_energy", sim.kinetic_energy());
  s.push("dt", sim.dt());
  s.push("max_overlap", sim.max_relative_overlap());
}

namespace {
std::string strain_label(double e) {
  char b[32];
  std::snprintf(b, sizeof b, "eps_%.4f", e);
  return b;
}
const std::vector<double>& col(const Series& s, const char* n) {
  for (std::size_t i = 0; i < s.names.size(); ++i)
    if (s.names[i] == n)
      return s.columns[i];
  throw Error(Exit::internal, std::string("series has no column ") + n);
}
} // namespace

TriaxialResult run_triaxial(
    dem::Simulation& sim, const TriaxialParams& p,
    const std::function<void(const dem::Simulation&, double)>& progress, TriaxialProgress& prog,
    std::int64_t checkpoint_every,
    const std::function<void(const dem::Simulation&, const TriaxialProgress&)>& checkpoint) {
  if (!(p.strain_rate > 0))
    throw UsageError("strain rate must be > 0");
  if (!(p.final_strain > 0 && p.final_strain < 0.9))
    throw UsageError("final strain must be in (0, 0.9)");
  if (!(p.record_every > 0))
    throw UsageError("record interval must be > 0");
  TriaxialResult res;
  sim.set_strain_rate(0, p.strain_rate);
  sim.set_stress_target(1, p.confining);
  sim.set_stress_target(2, p.confining);
  std::vector<double> snaps = p.snapshot_strains;
  std::sort(snaps.begin(), snaps.end());
  const double lat_target = p.confining;
  auto take_record = [&](double eps1) {
    State st = sim.state();
    record_row(prog.series, sim, st, prog.eps0, p.strain_rate);
    const Vec3 sig = sim.wall_stress();
    const double pw = measure::mean_stress(sig), qp = measure::deviator_stress(sig) / pw;
    if (qp > prog.best_qp) {
      prog.best_qp = qp;
      prog.best = st;
    }
    while (prog.next_snap < snaps.size() && eps1 >= snaps[prog.next_snap] - 1e-12)
      prog.snapshots.push_back({strain_label(snaps[prog.next_snap++]), st});
    if (progress)
      progress(sim, eps1);
    return qp;
  };
  if (!prog.started) {
    prog.started = true;
    sim.set_strain_origin();  // strains of the sheared sample: L_i0 = the input's box
    prog.eps0 = sim.strain(); // zero; kept for the stage-origin convention of record_row
    prog.step0 = sim.steps_done();
    take_record(0.0);
    prog.next_record = p.record_every;
  }
  // Step in chunks of at most 10 steps, fewer near the next record or the final strain
  // (the axial strain grows by strain_rate dt per step): each is reached within one step.
  const std::int64_t chunk = 10;
  std::int64_t since_checkpoint = 0;
  while (true) {
    const double to_go =
        std::min(prog.next_record, p.final_strain) - (sim.strain()[0] - prog.eps0[0]);
    const double per_step = p.strain_rate * sim.dt();
    const std::int64_t n =
        per_step > 0 && to_go < chunk * per_step
            ? std::max<std::int64_t>(1, static_cast<std::int64_t>(to_go / per_step))
            : chunk;
    sim.step(n);
    since_checkpoint += n;
    const double eps1 = sim.strain()[0] - prog.eps0[0];
    if (eps1 + 1e-12 >= prog.next_record || eps1 >= p.final_strain) {
      const double qp = take_record(eps1);
      prog.next_record += p.record_every;
      if (p.max_lateral_error > 0) {
        const Vec3 sig = sim.wall_stress();
        const double err =
            std::max(std::abs(sig[1] - lat_target), std::abs(sig[2] - lat_target)) / lat_target;
        if (err > p.max_lateral_error) {
          char b[256];
          std::snprintf(b, sizeof b,
                        "the lateral stress is not held at eps_1 = %.4f: |s_lat - target|/target "
                        "= %.3g > %.3g (s2 = %.4g Pa, s3 = %.4g Pa): not a drained test at "
                        "strain rate %.3g 1/s; lower the strain rate",
                        eps1, err, p.max_lateral_error, sig[1], sig[2], p.strain_rate);
          throw NumericalError(b);
        }
      }
      if (p.target_eta && qp >= *p.target_eta) {
        // hold: servo the axial wall to the stress that gives eta with the lateral stress
        sim.set_stress_target(0, axial_stress_for_eta(*p.target_eta, p.confining));
        EquilibriumReport er = run_until_equilibrium(sim, p.hold, p.hold_max_steps);
        res.reached_eta = er.converged;
        take_record(sim.strain()[0] - prog.eps0[0]);
        break;
      }
      if (eps1 >= p.final_strain)
        break;
      if (p.stop_past_peak > 0) { // past the largest q/p of the rows so far, and below it
        const auto& qpc = col(prog.series, "q_over_p");
        const std::size_t ib =
            std::size_t(std::distance(qpc.begin(), std::max_element(qpc.begin(), qpc.end())));
        if (eps1 >= col(prog.series, "eps_1")[ib] + p.stop_past_peak &&
            qp <= (1.0 - p.peak_drop) * qpc[ib]) {
          res.stopped_past_peak = true;
          break;
        }
      }
    }
    if (checkpoint && checkpoint_every > 0 && since_checkpoint >= checkpoint_every) {
      checkpoint(sim, prog);
      since_checkpoint = 0;
    }
  }
  // indicators over the whole run (also the rows before a resume)
  const auto& s2c = col(prog.series, "s2");
  const auto& s3c = col(prog.series, "s3");
  const auto& pc = col(prog.series, "p");
  const auto& hwc = col(prog.series, "homogenised_vs_wall_mismatch");
  const auto& ovc = col(prog.series, "max_overlap");
  for (double v : col(prog.series, "inertia_number_lateral"))
    res.max_lateral_inertia = std::max(res.max_lateral_inertia, v);
  for (double v : ovc)
    res.max_overlap = std::max(res.max_overlap, v);
  for (std::size_t i = 0; i < pc.size(); ++i) {
    res.max_lateral_error =
        std::max({res.max_lateral_error, std::abs(s2c[i] - lat_target) / lat_target,
                  std::abs(s3c[i] - lat_target) / lat_target});
    if (hwc[i] > res.max_hom_mismatch) // NaN rows (p_wall = 0, old checkpoint) are skipped
      res.max_hom_mismatch = hwc[i];
  }
  res.series = prog.series;
  res.snapshots = prog.snapshots;
  const std::int64_t step0 = prog.step0;
  res.steps = sim.steps_done() - step0;
  // summary (METHODS 3.3)
  const auto& e1 = col(res.series, "eps_1");
  const auto& qp = col(res.series, "q_over_p");
  const auto& ev = col(res.series, "eps_v");
  std::size_t ip = std::distance(qp.begin(), std::max_element(qp.begin(), qp.end()));
  res.qp_max = qp[ip];
  res.eps_at_peak = e1[ip];
  const double e_end = e1.back();
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < e1.size(); ++i)
    if (e1[i] >= e_end - p.residual_window) {
      sum += qp[i];
      ++n;
    }
  res.qp_residual = n ? sum / n : qp.back();
  // max dilatancy: max of -d eps_v / d eps_1 (dilation positive), central differences
  for (std::size_t i = 1; i + 1 < e1.size(); ++i) {
    const double de = e1[i + 1] - e1[i - 1];
    if (de > 0)
      res.max_dilatancy = std::max(res.max_dilatancy, -(ev[i + 1] - ev[i - 1]) / de);
  }
  res.snapshots.push_back({"peak", prog.best});
  res.snapshots.push_back({"end", sim.state()});
  return res;
}

} // namespace erodem::stage

namespace erodem::stage {

void check_shear_settings(const ShearSettings& s) {
  const TriaxialParams& p = s.triaxial;
  if (s.friction && !(*s.friction >= 0 && *s.friction < 90))
    throw UsageError("friction " + std::to_string(*s.friction) + ": must be in [0, 90) deg");
  for (double e : p.snapshot_strains)
    if (!(e >= 0 && e <= p.final_strain))
      throw UsageError("snapshot strain " + std::to_string(e) + ": must be in [0, final strain " +
                       std::to_string(p.final_strain) + "]");
  if (p.target_eta && !(*p.target_eta > 0 && *p.target_eta < 3))
    throw UsageError("target eta must be in (0, 3)");
  if (!(p.stop_past_peak >= 0 && p.stop_past_peak < p.final_strain))
    throw UsageError("stop past peak must be in [0, final strain " +
                     std::to_string(p.final_strain) + ")");
  if (p.stop_past_peak > 0 && p.target_eta)
    throw UsageError("stop past peak and target eta exclude each other");
  if (!(p.peak_drop > 0 && p.peak_drop < 1))
    throw UsageError("peak drop must be in (0, 1)");
  if (!(p.confining > 0))
    throw UsageError("confining stress must be > 0");
  if (!(p.max_lateral_error >= 0))
    throw UsageError("max lateral error must be >= 0");
}

ParameterKey shear_parameter_key(const ShearSettings& s) {
  const TriaxialParams& p = s.triaxial;
  ParameterKey k = {{"strain_rate", p.strain_rate},
                    {"confining", p.confining},
                    {"final_strain", p.final_strain},
                    {"record_every", p.record_every},
                    {"target_eta", p.target_eta ? *p.target_eta : 0.0},
                    {"friction", s.friction ? *s.friction : -1.0},
                    {"density_scaling", s.density_scaling},
                    {"servo_inertia", s.servo_inertia},
                    {"max_lateral_error", p.max_lateral_error},
                    {"force", s.force ? 1.0 : 0.0},
                    {"snapshot_strains", double(p.snapshot_strains.size())}};
  for (std::size_t i = 0; i < p.snapshot_strains.size(); ++i)
    k.emplace_back("snapshot_strain_" + std::to_string(i), p.snapshot_strains[i]);
  if (p.stop_past_peak > 0) { // only then: the checkpoints of runs without it stay valid
    k.emplace_back("stop_past_peak", p.stop_past_peak);
    k.emplace_back("peak_drop", p.peak_drop);
  }
  return k;
}

ShearResult run_shear(const ShearSettings& s, const State& input, const std::string& name,
                      const std::string& input_sha256, const Checkpointing& ck, const Log& log,
                      const std::function<void(const dem::Simulation&, double)>& progress) {
  check_shear_settings(s);
  if (input.contacts.empty())
    throw InputError(name + ": the state has no contacts: compact it first");
  TriaxialParams p = s.triaxial;
  if (s.force)
    p.max_lateral_error = 0;
  dem::Options dopt;
  dopt.threads = s.threads;
  dopt.density_scaling = s.density_scaling;
  dopt.servo_max_inertia = s.servo_inertia;
  Checkpoint tags;
  tags.stage = "shear";
  tags.parameters = shear_parameter_key(s);
  tags.input_sha256 = input_sha256;
  TriaxialProgress prog;
  State start = input;
  double carried_peak = 0.0; // max_overlap_peak of the steps before a resume
  if (ck.resume)
    if (std::optional<Checkpoint> c = ck.resume(tags)) {
      start = c->state;
      carried_peak = c->get("max_overlap_peak");
      prog.started = true;
      prog.eps0 = Vec3(c->get("eps0_1"), c->get("eps0_2"), c->get("eps0_3"));
      prog.step0 = std::int64_t(c->get("step0"));
      prog.next_record = c->get("next_record");
      prog.next_snap = std::size_t(c->get("next_snap"));
      prog.best_qp = c->get("best_qp");
      prog.series = c->series;
      for (auto& sn : c->snapshots) {
        if (sn.label == "checkpoint_best")
          prog.best = sn.state;
        else
          prog.snapshots.push_back({sn.label, sn.state});
      }
    }
  auto write_ckpt = [&](const dem::Simulation& sim, const TriaxialProgress& pr) {
    Checkpoint c = tags;
    c.state = sim.state();
    c.series = pr.series;
    c.snapshots = pr.snapshots;
    c.snapshots.push_back({"checkpoint_best", pr.best});
    for (int k = 0; k < 3; ++k)
      c.progress["eps0_" + std::to_string(k + 1)] = pr.eps0[k];
    c.progress["step0"] = double(pr.step0);
    c.progress["next_record"] = pr.next_record;
    c.progress["next_snap"] = double(pr.next_snap);
    c.progress["best_qp"] = pr.best_qp;
    c.progress["max_overlap_peak"] = sim.peak_relative_overlap();
    ck.write(c);
  };
  dem::Simulation sim(start, dopt);
  sim.carry_peak_relative_overlap(carried_peak);
  if (s.friction)
    sim.set_friction(*s.friction);
  // METHODS 2.4: quasi-static when I < 1e-3; warn above, refuse above 1e-2 unless forced
  const InertiaCheck in = check_inertia(sim, p.strain_rate, p.confining);
  if (in.refuse && !s.force)
    throw UsageError(in.message);
  if (in.warn)
    log.warning(in.message);
  // METHODS 1.3 rigidity: refused at the axial stress of a dense peak, sigma_1 = 4 sigma_3
  // at q/p = 1.5 (the study-size dense sample reached overlaps of 0.40 at q/p 1.65 where
  // this estimates 0.46; a k_n/D = 5e7 loose sample, refused so, stopped at the overlap
  // limit at q/p 0.35), warned as compact warns, at sigma_3
  {
    const auto [lo, hi] = std::minmax_element(start.radius.begin(), start.radius.end());
    const double kd = start.material.kn_over_d, dmin = 2 * *lo, dmax = 2 * *hi;
    const dem::RigidityCheck peak =
        dem::check_rigidity(kd, dem::peak_axial_stress(p.confining), dmin, dmax);
    const dem::RigidityCheck lat = dem::check_rigidity(kd, p.confining, dmin, dmax);
    if (peak.refuse && !s.force)
      throw UsageError(name + ": at the axial stress of a dense peak, " + peak.message);
    if (peak.refuse || !lat.message.empty())
      log.warning((peak.refuse ? peak : lat).message);
  }
  TriaxialResult r = run_triaxial(sim, p, progress, prog, ck.write ? ck.every : 0, write_ckpt);
  ShearResult out;
  out.state = r.snapshots.back().state;
  out.series = r.series;
  out.snapshots = r.snapshots;
  out.inertia_number = in.I;
  Summary& S = out.summary;
  S.set("qp_max", r.qp_max);
  S.set("eps_at_peak", r.eps_at_peak);
  if (r.stopped_past_peak) // METHODS 3.3's residual needs the run to its final strain
    S.set("stopped_past_peak", 1.0);
  else
    S.set("qp_residual", r.qp_residual);
  S.set("max_dilatancy", r.max_dilatancy);
  S.set("max_lateral_stress_error", r.max_lateral_error);
  S.set("homogenised_vs_wall_mismatch", r.max_hom_mismatch);
  S.set("max_lateral_inertia_number", r.max_lateral_inertia);
  S.set("max_overlap", r.max_overlap);
  S.set("inertia_number", in.I);
  S.set("inertia_number_simulated", in.I_sim);
  S.set("max_overlap_peak", sim.peak_relative_overlap());
  S.set("density_scaling", s.density_scaling);
  S.set("servo_inertia", s.servo_inertia);
  S.set("steps", double(r.steps));
  S.set("dt", sim.dt());
  S.set("dt_rule", std::string(dem::dt_rule_name(sim.dt_rule())));
  S.set("strain_rate", p.strain_rate);
  S.set("confining", p.confining);
  if (p.target_eta)
    S.set("reached_target_eta", r.reached_eta ? 1.0 : 0.0);
  if (r.max_lateral_error > 0.02) {
    char b[200];
    std::snprintf(b, sizeof b,
                  "the lateral stress strayed %.1f %% from the target (more than 2 %%): not a "
                  "drained test at this strain rate",
                  100 * r.max_lateral_error);
    log.warning(b);
  }
  if (const std::string w = dem::overlap_warning(sim.peak_relative_overlap()); !w.empty())
    log.warning(w);
  out.triaxial = std::move(r);
  return out;
}

} // namespace erodem::stage
