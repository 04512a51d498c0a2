// compact: isotropic compaction of a generated sample (METHODS 3.2): grow the radii
// back to full size with the compaction friction phi_c (walls fixed), servo the six
// walls to the isotropic target, reset the friction to the shear value and
// re-stabilise. phi_c is given (--phi) or searched (--relative-density, --target-ec).
// Output: state file kind "compacted" (summary keys: data-schema/compact.md).
#include "checkpoint.hpp"
#include "common.hpp"
#include "core/sphere.hpp"
#include "dem/density_search.hpp"
#include "dem/rigidity.hpp"
#include "dem/simulation.hpp"
#include "dem/stage.hpp"
#include "io/h5.hpp"
#include "io/json.hpp"
#include "io/state_io.hpp"
#include "measure/coordination.hpp"
#include "measure/stress.hpp"
#include "measure/void_ratio.hpp"
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

using namespace erodem;

/// 2: the unbalanced force ratio over particles with >= 2 contacts (1: every particle)
constexpr double unbalanced_measure_version = 2;

namespace {

struct Config {
  std::string input, output;
  double phi = -1.0, dr = -1.0, target_ec = -1.0, tol = 0.005;
  std::string emax_file, emin_file;
  double phi_shear = 35.0, stress = 100e3;
  int threads = 0;
  std::int64_t max_steps = 2000000, growth_steps = 0;
  double growth_rate = 1e-4;
  // 0.002 on the measure over particles with >= 2 contacts (README "Equilibrium"): the
  // last e within 1e-4 of the converged one on 7,938 loose and 19,603 dense particles;
  // 0.01 (METHODS 2.4) left a loose e 0.019 high
  double unbalanced_tol = 0.002, stress_tol = 0.01;
  double servo_inertia = dem::Options{}.servo_max_inertia, density_scaling = 1.0;
  std::int64_t checkpoint_every = 0;
  bool resume = false;
  int max_evaluations = 12;
};

/// progress: a rewritten line on a terminal, plain log lines (every ~10 s) otherwise
struct Progress {
  bool tty = stderr_is_tty();
  WallTimer t;
  double last = -1e9;
  void report(const dem::Simulation& s, const dem::CompactionProgress& p, double phi, bool force) {
    const double now = t.seconds();
    if (!force && now - last < (tty ? 0.5 : 10.0))
      return;
    last = now;
    static const char* names[] = {"growth", "servo", "re-stabilise", "done"};
    const Vec3 sg = s.wall_stress();
    std::fprintf(
        stderr,
        "%sphi_c %.3f  %-12s step %9lld  p %.4g kPa  unbalanced %.3g (all particles %.3g)  dt "
        "%.3g s  %.0f s%s",
        tty ? "\r" : "", phi, names[std::min(p.phase, 3)], (long long)p.total_steps,
        (sg.sum() / 3) / 1e3, s.unbalanced_force_ratio(), s.unbalanced_force_ratio_all(), s.dt(),
        now, tty ? "   " : "\n");
    std::fflush(stderr);
  }
  void end_line() {
    if (tty)
      std::fprintf(stderr, "\n");
  }
};

/// the whole resumable run: every evaluation of phi_c and the step where it stands
struct RunState {
  std::vector<dem::SearchPoint> points; // finished evaluations
  double current_phi = -1.0;            // evaluation in progress (-1: none)
  dem::CompactionProgress prog;
  Series series;
};

void write_checkpoint(const Config& c, const std::string& params, const std::string& sha,
                      const dem::Simulation& sim, const RunState& rs) {
  io::StateFile f;
  tag_checkpoint(f, params, sha);
  f.state = sim.state();
  f.series = rs.series;
  f.summary.set("checkpoint_phase", double(rs.prog.phase));
  f.summary.set("checkpoint_phase_steps", double(rs.prog.phase_steps));
  f.summary.set("checkpoint_total_steps", double(rs.prog.total_steps));
  f.summary.set("checkpoint_current_phi", rs.current_phi);
  f.summary.set("checkpoint_points", double(rs.points.size()));
  f.summary.set("checkpoint_max_overlap_peak", sim.peak_relative_overlap());
  for (std::size_t i = 0; i < rs.points.size(); ++i) {
    f.summary.set("checkpoint_phi_" + std::to_string(i), rs.points[i].phi);
    f.summary.set("checkpoint_value_" + std::to_string(i), rs.points[i].value);
  }
  f.provenance.tool = "compact";
  f.provenance.parameters_json = params;
  f.provenance.inputs.push_back({c.input, sha});
  io::write_state_file(checkpoint_path(c.output), f); // atomic (temporary + rename)
}

double value_of(const Config& c, const measure::VoidRatios& v) {
  return c.target_ec >= 0 ? v.e_c : v.e;
}

} // namespace

int main(int argc, char** argv) {
  return tool_main("compact", argc, argv, [&](CLI::App& app) {
    app.description(
        "Isotropic compaction of a generated sample (METHODS 3.2): radius expansion with the\n"
        "compaction friction phi_c (walls fixed), six-wall servo to --confining until "
        "equilibrium,\n"
        "friction reset to --friction and re-stabilisation. Writes kind 'compacted'.\n"
        "Exactly one mode: --phi, --relative-density (with --emax-file/--emin-file) or "
        "--target-ec.");
    auto c = std::make_shared<Config>();
    add_input(app, c->input, "input state file (kind sample or compacted)");
    app.add_option("-o,--output", c->output, "output state file (HDF5)")->required();
    auto o_phi = app.add_option("--phi", c->phi, "compaction friction phi_c (deg), in [0, 90)")
                     ->check(interval(0, 90, false, true));
    auto o_dr = app.add_option("--relative-density", c->dr,
                               "target relative density Dr = (e_max - e)/(e_max - e_min), [0, 1]")
                    ->check(interval(0, 1));
    auto o_ec = app.add_option("--target-ec", c->target_ec,
                               "target intergranular void ratio e_c (-): search on phi_c")
                    ->check(above(0));
    auto o_emax = app.add_option(
        "--emax-file", c->emax_file,
        "loosest compacted state of the same input file and settings (summary e = e_max)");
    auto o_emin = app.add_option(
        "--emin-file", c->emin_file,
        "densest compacted state of the same input file and settings (summary e = e_min)");
    app.add_option("--tol", c->tol, "search tolerance on e (or e_c), absolute (-)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--max-evaluations", c->max_evaluations,
                   "search: at most this many compactions (including the bracket ends)")
        ->check(at_least(3))
        ->capture_default_str();
    // one name per quantity across the tools (generate and shear: --friction; shear:
    // --confining); the old name is a second name of the same option, so the value is
    // recorded once (provenance key: the first name) and giving both is refused
    app.add_option("--friction,--phi-shear", c->phi_shear,
                   "the material's friction angle after compaction, as shear's (deg; "
                   "--phi-shear: the old name)")
        ->check(interval(0, 90, false, true))
        ->capture_default_str();
    app.add_option("--confining,--stress", c->stress,
                   "isotropic target stress, shear's confining stress (Pa; --stress: the old name)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--threads", c->threads, "OpenMP threads (0: OpenMP default)")
        ->check(at_least(0))
        ->capture_default_str();
    app.add_option("--growth-steps", c->growth_steps,
                   "radius expansion duration (DEM steps); 0: from --growth-rate")
        ->check(at_least(0))
        ->capture_default_str();
    app.add_option("--growth-rate", c->growth_rate,
                   "with --growth-steps 0: largest radius increase per step, as a fraction of "
                   "the smallest full radius (-)")
        ->check(interval(0, 0.1, true, true))
        ->capture_default_str();
    app.add_option("--max-steps", c->max_steps,
                   "at most this many DEM steps per equilibrium phase (servo, re-stabilise)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--unbalanced-tol", c->unbalanced_tol,
                   "equilibrium: unbalanced force ratio below this (-): mean |resultant| over "
                   "the particles with two or more contacts / mean contact force (METHODS 2.4, "
                   "rattlers and floating fines left out)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--stress-tol", c->stress_tol,
                   "equilibrium: servo stresses within this relative error of the target (-)")
        ->check(above(0))
        ->capture_default_str();
    add_servo_inertia(app, c->servo_inertia);
    add_density_scaling(app, c->density_scaling);
    app.add_option("--checkpoint-every", c->checkpoint_every,
                   "write <output>.checkpoint every this many DEM steps (0: never)")
        ->check(at_least(0))
        ->capture_default_str();
    app.add_flag("--resume", c->resume,
                 "continue from <output>.checkpoint when present (same input and options)");
    o_phi->excludes(o_dr)->excludes(o_ec);
    o_dr->excludes(o_ec);
    o_emax->needs(o_dr);
    o_emin->needs(o_dr);
    o_dr->needs(o_emax)->needs(o_emin);

    return [=, &app]() -> int {
      WallTimer timer;
      const Config& cf = *c;
      if (o_phi->count() && !(cf.phi >= 0 && cf.phi < 90))
        throw UsageError("--phi " + std::to_string(cf.phi) + ": must be in [0, 90) deg");
      if (!o_phi->count() && !o_dr->count() && !o_ec->count())
        throw UsageError("one of --phi, --relative-density, --target-ec is required");
      if (o_dr->count() && !(cf.dr >= 0 && cf.dr <= 1))
        throw UsageError("--relative-density must be in [0, 1]");
      if (o_ec->count() && !(cf.target_ec > 0))
        throw UsageError("--target-ec must be > 0");
      if (!(cf.tol > 0))
        throw UsageError("--tol must be > 0");
      if (!(cf.phi_shear >= 0 && cf.phi_shear < 90))
        throw UsageError("--friction must be in [0, 90)");
      if (!(cf.stress > 0))
        throw UsageError("--confining must be > 0 Pa");
      if (cf.threads < 0)
        throw UsageError("--threads must be >= 0");
      if (cf.growth_steps < 0 || cf.max_steps <= 0)
        throw UsageError("--growth-steps >= 0, --max-steps > 0");
      if (!(cf.growth_rate > 0 && cf.growth_rate < 0.1))
        throw UsageError("--growth-rate must be in (0, 0.1)");
      if (!(cf.unbalanced_tol > 0) || !(cf.stress_tol > 0))
        throw UsageError("--unbalanced-tol and --stress-tol must be > 0");
      if (cf.checkpoint_every < 0)
        throw UsageError("--checkpoint-every must be >= 0");
      if (cf.max_evaluations < 3)
        throw UsageError("--max-evaluations must be >= 3");
      check_distinct_files(
          {{"input", cf.input}, {"--emax-file", cf.emax_file}, {"--emin-file", cf.emin_file}},
          {{"--output", cf.output},
           {"--checkpoint-every",
            cf.checkpoint_every > 0 || cf.resume ? cf.output + ".checkpoint" : std::string()}});
      h5::check_writable(cf.output, "--output");

      io::ReadOptions ro;
      ro.snapshots = false;
      ro.accept_kinds = {"sample", "compacted"};
      const io::StateFile in = io::read_state_file(cf.input, ro);
      const std::string sha = h5::sha256_file(cf.input);
      const std::size_t n = in.state.size();
      if (n == 0)
        throw InputError(cf.input + ": the sample has no particle");
      double rf = 1.0;
      if (in.kind == "sample") {
        if (!in.summary.has("radius_factor"))
          throw InputError(cf.input + ": /summary@radius_factor missing (not a generated sample)");
        rf = in.summary.get("radius_factor");
      }
      if (!(rf > 0 && rf <= 1))
        throw InputError(cf.input + ": radius_factor must be in (0, 1]");
      std::vector<double> r_target = in.state.radius;
      for (double& r : r_target)
        r /= rf;
      std::int64_t growth_steps = cf.growth_steps;
      if (growth_steps == 0) {
        double grow = 0.0, rmin_t = r_target[0];
        for (std::size_t i = 0; i < n; ++i) {
          grow = std::max(grow, r_target[i] - in.state.radius[i]);
          rmin_t = std::min(rmin_t, r_target[i]);
        }
        growth_steps = std::int64_t(std::ceil(grow / (cf.growth_rate * rmin_t)));
      }
      // refuse a time step below 1e-12 s (P-wave estimate at full size, METHODS 2.2)
      const Material& m = in.state.material;
      // no damping and a frictionless compaction: only the servo walls take energy out, so
      // equilibrium is slow (stability table: 1.5M steps at alpha 0.8, more than 2M at 0.2)
      if (m.damping == 0.0 && (cf.phi == 0.0 || !o_phi->count()))
        std::fprintf(
            stderr,
            "compact: warning: damping 0 and a frictionless compaction (phi_c = 0%s): only "
            "the servo walls dissipate energy, equilibrium may take millions of steps\n",
            o_phi->count() ? "" : ", a bracket end of the search");
      double rmin = r_target[0];
      for (double r : r_target)
        rmin = std::min(rmin, r);
      const double dt_est =
          m.dt_safety * std::sqrt(sphere_mass(rmin, m.density) / (m.kn_over_d * 2 * rmin));
      if (!(dt_est >= 1e-12))
        throw InputError(cf.input + ": radii and stiffness give a time step of " +
                         std::to_string(dt_est) + " s (< 1e-12 s)");
      // METHODS 1.3 rigidity: refuse a scene whose pinched fines would reach the overlap limit
      double rmax = r_target[0];
      for (double r : r_target)
        rmax = std::max(rmax, r);
      const dem::RigidityCheck rig = dem::check_rigidity(m.kn_over_d, cf.stress, 2 * rmin, 2 * rmax,
                                                         dem::Options{}.max_overlap);
      if (rig.refuse)
        throw UsageError(cf.input + " with --confining: " + rig.message);
      if (!rig.message.empty())
        std::fprintf(stderr, "compact: warning: %s\n", rig.message.c_str());
      // refuse what would not fit in memory (particles, Verlet pairs, grids: ~2.5 kB each)
      const double need = 2500.0 * double(n);
      const double have = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
      if (have > 0 && need > 0.8 * have)
        throw InputError(cf.input + ": " + std::to_string(n) + " particles need about " +
                         std::to_string(need / 1e9) + " GB, more than this machine has");

      auto num = [](double v) {
        char b[32];
        std::snprintf(b, sizeof b, "%.17g", v); // every digit: the values refused differ
        return std::string(b);
      };

      // search setup
      dem::SearchSetup ss;
      ss.tol = cf.tol;
      ss.max_evaluations = cf.max_evaluations;
      std::vector<dem::SearchPoint> known;
      io::Provenance prov;
      prov.inputs.push_back({cf.input, sha});
      if (cf.dr >= 0) {
        io::ReadOptions rc;
        rc.snapshots = false;
        rc.accept_kinds = {"compacted"};
        const io::StateFile fmax = io::read_state_file(cf.emax_file, rc);
        const io::StateFile fmin = io::read_state_file(cf.emin_file, rc);
        // e_max and e_min mean something only for the same sample compacted the same way
        // (same stress, final friction, equilibrium criteria, servo cap and density scaling)
        const std::pair<const char*, double> same[] = {
            {"stress_target", cf.stress},          {"phi_shear", cf.phi_shear},
            {"unbalanced_tol", cf.unbalanced_tol}, {"stress_tol", cf.stress_tol},
            {"servo_inertia", cf.servo_inertia},   {"density_scaling", cf.density_scaling}};
        const struct {
          const io::StateFile* f;
          std::string opt, path;
        } brackets[] = {{&fmax, "--emax-file", cf.emax_file}, {&fmin, "--emin-file", cf.emin_file}};
        for (const auto& [f, opt, path] : brackets) {
          // before 2026-12-16 the unbalanced force ratio was the all-particle mean (no key)
          if (!f->summary.has("unbalanced_measure") ||
              f->summary.get("unbalanced_measure") != unbalanced_measure_version)
            throw InputError(opt + " " + path +
                             ": compacted with the older all-particle unbalanced force measure "
                             "(its equilibrium is not this run's): compact it again");
          if (f->state.size() != n)
            throw InputError(opt + " " + path + ": not the same sample (particle count)");
          if (!f->provenance.inputs.empty() && f->provenance.inputs[0].sha256 != sha)
            throw InputError(opt + " " + path + ": compacted from another file than " + cf.input +
                             " (input SHA-256 differs)");
          for (const auto& [key, v] : same)
            if (f->summary.has(key) &&
                !(std::abs(f->summary.get(key) - v) <= 1e-12 * std::max(std::abs(v), 1e-300)))
              throw InputError(opt + " " + path + ": summary " + key + " = " +
                               num(f->summary.get(key)) + " but this run uses " + num(v) +
                               " (e_max/e_min must come from the same settings)");
        }
        const double emax = fmax.summary.get("e"), emin = fmin.summary.get("e");
        if (!(emax > emin))
          throw InputError("--emax-file e must exceed --emin-file e");
        ss.target = dem::void_ratio_for_relative_density(cf.dr, emax, emin);
        ss.phi_lo = fmin.summary.has("phi_c") ? fmin.summary.get("phi_c") : 0.0;
        ss.phi_hi = fmax.summary.has("phi_c") ? fmax.summary.get("phi_c") : 35.0;
        known = {{ss.phi_lo, emin}, {ss.phi_hi, emax}};
        prov.inputs.push_back(io::input_ref(cf.emax_file));
        prov.inputs.push_back(io::input_ref(cf.emin_file));
      } else if (cf.target_ec >= 0) {
        ss.target = cf.target_ec;
      }
      const bool searching = cf.phi < 0;

      // parameters that must match to resume (not the step budgets or checkpoint interval)
      io::Json pj = io::Json::object();
      pj["phi"] = cf.phi;
      pj["dr"] = cf.dr;
      pj["target_ec"] = cf.target_ec;
      pj["tol"] = cf.tol;
      pj["phi_shear"] = cf.phi_shear;
      pj["stress"] = cf.stress;
      pj["threads"] = cf.threads;
      pj["growth_steps"] = growth_steps;
      pj["unbalanced_tol"] = cf.unbalanced_tol;
      pj["stress_tol"] = cf.stress_tol;
      pj["servo_inertia"] = cf.servo_inertia;
      pj["density_scaling"] = cf.density_scaling;
      pj["unbalanced_measure"] = unbalanced_measure_version;
      // doubles in the digits that round-trip: a resume must match bit for bit
      const std::string params = io::dump_json(pj);

      dem::Options dopt;
      dopt.threads = cf.threads;
      dopt.servo_max_inertia = cf.servo_inertia;
      dopt.density_scaling = cf.density_scaling;
      dem::CompactionParams cp;
      cp.phi_shear_deg = cf.phi_shear;
      cp.stress = cf.stress;
      cp.growth_steps = growth_steps;
      cp.max_steps = cf.max_steps;
      cp.criteria.unbalanced_tol = cf.unbalanced_tol;
      cp.criteria.stress_tol = cf.stress_tol;
      const std::int64_t ck_every =
          cf.checkpoint_every > 0
              ? ((cf.checkpoint_every + cp.criteria.check_every - 1) / cp.criteria.check_every) *
                    cp.criteria.check_every
              : 0;

      RunState rs;
      std::unique_ptr<dem::Simulation> sim;
      const std::string ckp = checkpoint_path(cf.output);
      if (cf.resume && std::filesystem::exists(ckp)) {
        const io::StateFile ck = read_checkpoint(ckp, params, sha, false);
        rs.prog.phase = int(ck.summary.get("checkpoint_phase"));
        rs.prog.phase_steps = std::int64_t(ck.summary.get("checkpoint_phase_steps"));
        rs.prog.total_steps = std::int64_t(ck.summary.get("checkpoint_total_steps"));
        rs.current_phi = ck.summary.get("checkpoint_current_phi");
        const auto np = std::size_t(ck.summary.get("checkpoint_points"));
        for (std::size_t i = 0; i < np; ++i)
          rs.points.push_back({ck.summary.get("checkpoint_phi_" + std::to_string(i)),
                               ck.summary.get("checkpoint_value_" + std::to_string(i))});
        rs.series = ck.series;
        if (rs.current_phi >= 0) {
          sim = std::make_unique<dem::Simulation>(ck.state, dopt);
          if (ck.summary.has("checkpoint_max_overlap_peak"))
            sim->carry_peak_relative_overlap(ck.summary.get("checkpoint_max_overlap_peak"));
        }
        std::fprintf(stderr, "compact: resuming from %s (step %lld)\n", ckp.c_str(),
                     (long long)rs.prog.total_steps);
      } else if (cf.resume) {
        std::fprintf(stderr, "compact: no checkpoint %s, starting from the input\n", ckp.c_str());
      } else if (cf.checkpoint_every > 0) {
        h5::check_writable(ckp, "--checkpoint-every");
      }
      if (rs.points.empty() && !known.empty())
        rs.points = known;

      Progress progress;
      std::int64_t last_ck = rs.prog.total_steps;
      dem::CompactionReport rep;
      State final_state;
      bool have_final = false;
      dem::SearchStep sstep;
      auto col = [&](const std::string& name, double v) { rs.series.push(name, v); };
      for (;;) {
        double phi = cf.phi;
        const bool fresh = rs.current_phi < 0; // a new evaluation (not a resumed one)
        if (searching) {
          if (rs.current_phi >= 0) {
            phi = rs.current_phi;
          } else {
            sstep = dem::search_next(ss, rs.points);
            if (sstep.done)
              break;
            phi = sstep.next_phi;
          }
        }
        if (fresh || !sim) {
          sim = std::make_unique<dem::Simulation>(in.state, dopt);
          rs.prog = {};
        }
        rs.current_phi = phi;
        cp.phi_c_deg = phi;
        auto hook = [&](const dem::Simulation& s, const dem::CompactionProgress& p) {
          rs.prog = p;
          const measure::VoidRatios v = measure::void_ratios(s.state());
          const Vec3 sg = s.wall_stress();
          col("step", double(s.steps_done()));
          col("time", s.time());
          col("phi_c", phi);
          col("phase", p.phase);
          col("e", v.e);
          col("p", sg.sum() / 3);
          col("unbalanced", s.unbalanced_force_ratio());
          col("unbalanced_all", s.unbalanced_force_ratio_all());
          progress.report(s, p, phi, false);
          if (ck_every > 0 && p.total_steps - last_ck >= ck_every) {
            write_checkpoint(cf, params, sha, s, rs);
            last_ck = p.total_steps;
          }
        };
        rep = dem::compact_isotropic(*sim, in.state.radius, r_target, cp, rs.prog, hook);
        progress.report(*sim, rs.prog, phi, true);
        if (!rep.converged)
          throw NumericalError("compaction at phi_c = " + std::to_string(phi) +
                               " did not reach equilibrium within --max-steps " +
                               std::to_string(cf.max_steps) + " (unbalanced " +
                               std::to_string(sim->unbalanced_force_ratio()) + ")");
        final_state = sim->state();
        have_final = true;
        const double val = value_of(cf, measure::void_ratios(final_state));
        rs.points.push_back({phi, val});
        rs.current_phi = -1.0;
        if (!searching)
          break;
        std::fprintf(stderr, "compact: phi_c %.4f deg -> %s = %.5f (target %.5f)\n", phi,
                     cf.target_ec >= 0 ? "e_c" : "e", val, ss.target);
        // the final state must be the answer: if the search ends on an earlier point,
        // that one is recomputed below (deterministic)
      }
      progress.end_line();
      bool search_converged = true;
      if (searching) {
        if (sstep.unreachable)
          throw UsageError("target " + std::to_string(ss.target) +
                           " is outside the reachable range [" +
                           std::to_string(rs.points[0].value) + ", " +
                           std::to_string(rs.points[1].value) + "] of phi_c in [" +
                           std::to_string(ss.phi_lo) + ", " + std::to_string(ss.phi_hi) + "]");
        search_converged = sstep.converged;
        if (!search_converged)
          std::fprintf(stderr, "compact: warning: search stopped after %d evaluations\n",
                       cf.max_evaluations);
        const double best_phi = rs.points[sstep.best].phi;
        if (!have_final || rs.points.back().phi != best_phi || sstep.best != rs.points.size() - 1) {
          // answer is a bracket end read from a file, or an earlier point: recompute it
          sim = std::make_unique<dem::Simulation>(in.state, dopt);
          dem::CompactionProgress pr;
          cp.phi_c_deg = best_phi;
          rep = dem::compact_isotropic(*sim, in.state.radius, r_target, cp, pr);
          if (!rep.converged)
            throw NumericalError("compaction did not reach equilibrium");
          final_state = sim->state();
          rs.prog = pr;
        }
        cp.phi_c_deg = best_phi;
      }

      // ---- report ----
      io::StateFile out;
      out.kind = "compacted";
      out.state = final_state;
      if (!(out.state.original_solid_mass > 0)) {
        double ms = 0.0;
        for (double r : out.state.radius)
          ms += m.density * measure::sphere_volume(r);
        out.state.original_solid_mass = ms;
      }
      out.series = rs.series;
      const measure::VoidRatios v = measure::void_ratios(out.state);
      const measure::Coordination co = measure::coordination(out.state);
      const measure::HomogenisedStress hs = measure::homogenised_stress(out.state);
      const Vec3 sw = sim->wall_stress();
      io::Summary& S = out.summary;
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
      S.set("p", sw.sum() / 3);
      S.set("q", sw[0] - 0.5 * (sw[1] + sw[2]));
      const double mism = measure::homogenised_vs_wall_mismatch(hs.total, sw);
      S.set("homogenised_vs_wall_mismatch", mism);
      S.set("unbalanced", sim->unbalanced_force_ratio());
      S.set("unbalanced_all", sim->unbalanced_force_ratio_all());
      S.set("unbalanced_measure", unbalanced_measure_version);
      S.set("max_overlap", sim->max_relative_overlap());
      S.set("max_overlap_peak", sim->peak_relative_overlap());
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
      S.set("wall_time_s", timer.seconds());
      out.provenance = prov;
      out.provenance.tool = "compact";
      out.provenance.command_line = io::join_argv(argc, argv);
      out.provenance.parameters_json = params_json(app);
      out.provenance.wall_time_s = timer.seconds();
      io::write_state_file(cf.output, out);
      std::error_code ec;
      std::filesystem::remove(ckp, ec);
      std::printf("compact: phi_c %.4f deg: e %.5f n %.5f e_c %.5f e_f %.5f  N_C^CC %.3f Z %.3f\n",
                  cp.phi_c_deg, v.e, v.n, v.e_c, v.e_f, co.N_C_CC, co.Z);
      std::printf("compact: sigma %.5g %.5g %.5g Pa (homogenised vs wall %.3g)  unbalanced %.3g  "
                  "steps %lld  dt %.4g s (%s)\n",
                  sw[0], sw[1], sw[2], mism, sim->unbalanced_force_ratio(),
                  (long long)rs.prog.total_steps, sim->dt(), dem::dt_rule_name(sim->dt_rule()));
      std::printf("compact: wrote %s in %.2f s\n", cf.output.c_str(), timer.seconds());
      return 0;
    };
  });
}
