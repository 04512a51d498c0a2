// shear: drained triaxial compression (METHODS 3.3) of a compacted or eroded state.
#include "checkpoint.hpp"
#include "common.hpp"
#include "dem/rigidity.hpp"
#include "dem/simulation.hpp"
#include "dem/stage.hpp"
#include "dem/triaxial.hpp"
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include <algorithm>
#include <cstdio>
#include <filesystem>

using namespace erodem;

int main(int argc, char** argv) {
  return tool_main("shear", argc, argv, [&](CLI::App& app) {
    app.description(
        "Drained triaxial compression along axis 1 (x): imposed axial strain rate, lateral\n"
        "stresses held by the servo, up to --final-strain or until q/p reaches --target-eta\n"
        "(then held: used to erode at a sheared state). Writes a state file of kind 'sheared'\n"
        "with the METHODS 3.3 time series under /observables, snapshots at --snapshot-at strains,\n"
        "at the peak of q/p and at the end, and the summary ((q/p)_max, its strain, residual,\n"
        "maximum dilatancy). Strains in the series are counted from the input state.");
    auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
    auto p = std::make_shared<dem::TriaxialParams>();
    auto threads = std::make_shared<int>(0);
    auto dscale = std::make_shared<double>(1.0);
    auto force = std::make_shared<bool>(false);
    auto eta = std::make_shared<double>(0.0);
    auto friction = std::make_shared<double>(-1.0);
    add_input(app, *in, "input state file (kind compacted or eroded)");
    app.add_option("-o,--output", *out, "output state file (kind sheared)")->required();
    app.add_option("--strain-rate", p->strain_rate, "axial strain rate eps_dot_1 (1/s)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--confining", p->confining, "lateral stress s2 = s3 held by the servo (Pa)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--final-strain", p->final_strain, "final axial strain (-)")
        ->check(interval(0, 0.9, true, true))
        ->capture_default_str();
    app.add_option("--record-every", p->record_every, "axial strain between time-series rows (-)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--snapshot-at", p->snapshot_strains,
                   "axial strains of full snapshots (-), e.g. 0.02 0.05")
        ->check(interval(0, 0.9));
    auto oeta = app.add_option("--target-eta", *eta,
                               "stop when q/p reaches this value and hold it (servo on s1)")
                    ->check(interval(0, 3, true, true));
    auto ofric = app.add_option("--friction", *friction,
                                "inter-particle friction during shear (deg; default: the input's)")
                     ->check(interval(0, 90, false, true));
    app.add_option("--threads", *threads, "OpenMP threads (0: OMP_NUM_THREADS or all cores)")
        ->check(at_least(0))
        ->capture_default_str();
    add_density_scaling(app, *dscale);
    auto servo_inertia = std::make_shared<double>(dem::Options{}.servo_max_inertia);
    add_servo_inertia(app, *servo_inertia);
    auto ckpt_every = std::make_shared<std::int64_t>(0);
    auto resume = std::make_shared<bool>(false);
    app.add_option("--checkpoint-every", *ckpt_every,
                   "write <output>.checkpoint every this many DEM steps (0: never)")
        ->check(at_least(0))
        ->capture_default_str();
    app.add_flag("--resume", *resume,
                 "continue from <output>.checkpoint when present (same input and options); ends in "
                 "the same state");
    app.add_option("--max-lateral-error", p->max_lateral_error,
                   "stop (exit 5, nothing written) when a row's |s2,3 - confining|/confining "
                   "exceeds this: the run is not a drained test (0: never)")
        ->check(at_least(0))
        ->capture_default_str();
    app.add_flag(
        "--force", *force,
        "run even when the inertia number exceeds the quasi-static limit 1e-2, the contacts are "
        "too soft for the axial stress of a peak (METHODS 1.3) or the "
        "lateral stress error exceeds --max-lateral-error");
    return [=, &app]() -> int {
      WallTimer timer;
      // options first, before the input is read
      if (ofric->count() && !(*friction >= 0 && *friction < 90))
        throw UsageError("--friction " + std::to_string(*friction) + ": must be in [0, 90) deg");
      for (double s : p->snapshot_strains)
        if (!(s >= 0 && s <= p->final_strain))
          throw UsageError("--snapshot-at " + std::to_string(s) +
                           ": must be in [0, --final-strain " + std::to_string(p->final_strain) +
                           "]");
      check_distinct_files({{"--input", *in}},
                           {{"--output", *out},
                            {"--checkpoint-every",
                             *ckpt_every > 0 || *resume ? *out + ".checkpoint" : std::string()}});
      h5::check_writable(*out, "--output");
      if (oeta->count()) {
        if (!(*eta > 0 && *eta < 3))
          throw UsageError("--target-eta must be in (0, 3)");
        p->target_eta = *eta;
      }
      if (!(p->confining > 0))
        throw UsageError("--confining must be > 0");
      if (!(p->max_lateral_error >= 0))
        throw UsageError("--max-lateral-error must be >= 0");
      if (*force)
        p->max_lateral_error = 0;
      io::ReadOptions ro;
      ro.snapshots = false;
      ro.accept_kinds = {"compacted", "eroded"};
      io::StateFile src = io::read_state_file(*in, ro);
      if (src.state.contacts.empty())
        throw InputError(*in + ": the state has no contacts: compact it first");
      dem::Options dopt;
      dopt.threads = *threads;
      dopt.density_scaling = *dscale;
      dopt.servo_max_inertia = *servo_inertia;
      if (*ckpt_every < 0)
        throw UsageError("--checkpoint-every must be >= 0");
      // parameters that must match to resume: everything but the checkpoint/resume/threads options
      std::string params;
      for (const CLI::Option* o : app.get_options()) {
        const std::string n = o->get_name(false, true);
        if (n == "--checkpoint-every" || n == "--resume" || n == "--threads" || n == "--help")
          continue;
        // the input, whether named by -i or positionally (the key of before add_input)
        if (n == "file")
          continue;
        if (n == "--input") {
          params += "--input=" + *in + ";";
          continue;
        }
        // added later with the behaviour of before as its default: left out unless given,
        // so that checkpoints written before it existed still resume
        if (n == "--servo-inertia" && o->count() == 0)
          continue;
        if (n == "--max-lateral-error" && o->count() == 0)
          continue;
        params += n + "=" + (o->count() ? o->as<std::string>() : o->get_default_str()) + ";";
      }
      // checkpoints of before 2026-12-16 counted strains from the generated cloud's box and
      // had the proportional lateral servo: they do not resume into this one
      params += "strain_origin=input;lateral_servo=pi;";
      const std::string sha = io::input_ref(*in).sha256;
      const std::string ckp = checkpoint_path(*out);
      dem::TriaxialProgress prog;
      State start = src.state;
      double carried_peak = 0.0; // max_overlap_peak of the steps before a resume
      if (*resume && std::filesystem::exists(ckp)) {
        io::StateFile ck = read_checkpoint(ckp, params, sha, true);
        start = ck.state;
        if (ck.summary.has("checkpoint_max_overlap_peak"))
          carried_peak = ck.summary.get("checkpoint_max_overlap_peak");
        prog.started = true;
        prog.eps0 = Vec3(ck.summary.get("checkpoint_eps0_1"), ck.summary.get("checkpoint_eps0_2"),
                         ck.summary.get("checkpoint_eps0_3"));
        prog.step0 = std::int64_t(ck.summary.get("checkpoint_step0"));
        prog.next_record = ck.summary.get("checkpoint_next_record");
        prog.next_snap = std::size_t(ck.summary.get("checkpoint_next_snap"));
        prog.best_qp = ck.summary.get("checkpoint_best_qp");
        prog.series = ck.series;
        for (auto& sn : ck.snapshots) {
          if (sn.label == "checkpoint_best")
            prog.best = sn.state;
          else
            prog.snapshots.push_back({sn.label, sn.state});
        }
        std::fprintf(stderr, "shear: resuming from %s at step %lld\n", ckp.c_str(),
                     (long long)start.step);
      }
      auto write_ckpt = [&](const dem::Simulation& s, const dem::TriaxialProgress& pr) {
        io::StateFile f;
        tag_checkpoint(f, params, sha);
        f.state = s.state();
        f.series = pr.series;
        for (auto& sn : pr.snapshots)
          f.snapshots.push_back({sn.label, sn.state});
        f.snapshots.push_back({"checkpoint_best", pr.best});
        for (int k = 0; k < 3; ++k)
          f.summary.set("checkpoint_eps0_" + std::to_string(k + 1), pr.eps0[k]);
        f.summary.set("checkpoint_step0", double(pr.step0));
        f.summary.set("checkpoint_next_record", pr.next_record);
        f.summary.set("checkpoint_next_snap", double(pr.next_snap));
        f.summary.set("checkpoint_best_qp", pr.best_qp);
        f.summary.set("checkpoint_max_overlap_peak", s.peak_relative_overlap());
        f.provenance.tool = "shear";
        f.provenance.command_line = io::join_argv(argc, argv);
        f.provenance.inputs.push_back({*in, sha});
        io::write_state_file(ckp, f);
      };
      dem::Simulation sim(start, dopt);
      sim.carry_peak_relative_overlap(carried_peak);
      if (ofric->count())
        sim.set_friction(*friction);
      // METHODS 2.4: quasi-static when I < 1e-3; warn above, refuse above 1e-2 unless forced.
      // Under density scaling the integrated system is heavier: check its I (scaled masses).
      const double I = dem::inertia_number(sim, p->strain_rate, p->confining);
      const double I_sim = dem::inertia_number(p->strain_rate, sim.mean_simulated_mass(),
                                               sim.mean_diameter(), p->confining);
      if (I_sim > 1e-2 && !*force)
        throw UsageError("--strain-rate " + std::to_string(p->strain_rate) +
                         " gives inertia number I = " + std::to_string(I_sim) +
                         " > 1e-2 (not quasi-static); lower it or pass --force");
      if (I_sim > 1e-3)
        std::fprintf(
            stderr, "shear: warning: inertia number I = %.3g > 1e-3 (quasi-static limit)\n", I_sim);
      // METHODS 1.3 rigidity: refused at the axial stress of a dense peak, sigma_1 = 4 sigma_3
      // at q/p = 1.5 (the study-size dense sample reached overlaps of 0.40 at q/p 1.65 where
      // this estimates 0.46; a k_n/D = 5e7 loose sample, refused so, stopped at the overlap
      // limit at q/p 0.35), warned as compact warns, at sigma_3
      {
        const auto [lo, hi] = std::minmax_element(start.radius.begin(), start.radius.end());
        const double kd = start.material.kn_over_d, dmin = 2 * *lo, dmax = 2 * *hi;
        const dem::RigidityCheck peak = dem::check_rigidity(
            kd, dem::peak_axial_stress(p->confining), dmin, dmax, dopt.max_overlap);
        const dem::RigidityCheck lat =
            dem::check_rigidity(kd, p->confining, dmin, dmax, dopt.max_overlap);
        if (peak.refuse && !*force)
          throw UsageError(*in + ": at the axial stress of a dense peak, " + peak.message +
                           " (or pass --force)");
        if (peak.refuse || !lat.message.empty())
          std::fprintf(stderr, "shear: warning: %s\n", (peak.refuse ? peak : lat).message.c_str());
      }
      const bool tty = stderr_is_tty();
      double last_print = -1;
      auto progress = [&](const dem::Simulation& s, double eps1) {
        if (eps1 - last_print < 0.01 && eps1 < p->final_strain)
          return;
        last_print = eps1;
        const Vec3 sig = s.wall_stress();
        const double pm = (sig[0] + sig[1] + sig[2]) / 3, q = sig[0] - 0.5 * (sig[1] + sig[2]);
        std::fprintf(stderr,
                     tty ? "\rshear: eps_1 = %6.4f  q/p = %6.4f  steps %lld  %.0f s   "
                         : "shear: eps_1 = %.4f q/p = %.4f steps %lld %.0f s\n",
                     eps1, q / pm, (long long)s.steps_done(), timer.seconds());
      };
      dem::TriaxialResult r = dem::run_triaxial(sim, *p, progress, prog, *ckpt_every, write_ckpt);
      if (tty)
        std::fprintf(stderr, "\n");
      io::StateFile sf;
      sf.kind = "sheared";
      sf.state = r.snapshots.back().state;
      sf.series = r.series;
      for (auto& sn : r.snapshots)
        sf.snapshots.push_back({sn.label, sn.state});
      sf.summary.set("qp_max", r.qp_max);
      sf.summary.set("eps_at_peak", r.eps_at_peak);
      sf.summary.set("qp_residual", r.qp_residual);
      sf.summary.set("max_dilatancy", r.max_dilatancy);
      sf.summary.set("max_lateral_stress_error", r.max_lateral_error);
      sf.summary.set("homogenised_vs_wall_mismatch", r.max_hom_mismatch);
      sf.summary.set("max_lateral_inertia_number", r.max_lateral_inertia);
      sf.summary.set("max_overlap", r.max_overlap);
      sf.summary.set("inertia_number", I);
      sf.summary.set("inertia_number_simulated", I_sim);
      sf.summary.set("max_overlap_peak", sim.peak_relative_overlap());
      sf.summary.set("density_scaling", *dscale);
      sf.summary.set("servo_inertia", *servo_inertia);
      sf.summary.set("steps", double(r.steps));
      sf.summary.set("dt", sim.dt());
      sf.summary.set("dt_rule", std::string(dem::dt_rule_name(sim.dt_rule())));
      sf.summary.set("strain_rate", p->strain_rate);
      sf.summary.set("confining", p->confining);
      if (p->target_eta)
        sf.summary.set("reached_target_eta", r.reached_eta ? 1.0 : 0.0);
      sf.provenance.tool = "shear";
      sf.provenance.command_line = io::join_argv(argc, argv);
      sf.provenance.parameters_json = params_json(app);
      sf.provenance.inputs.push_back({*in, sha});
      sf.provenance.wall_time_s = timer.seconds();
      io::write_state_file(*out, sf);
      std::filesystem::remove(ckp);
      std::printf("(q/p)_max = %.4f at eps_1 = %.4f; residual %.4f; max dilatancy %.3f\n", r.qp_max,
                  r.eps_at_peak, r.qp_residual, r.max_dilatancy);
      std::printf("indicators: lateral stress error max %.2g, homogenised vs wall mismatch max "
                  "%.2g, I = %.2g, lateral walls' I max %.2g\n",
                  r.max_lateral_error, r.max_hom_mismatch, I, r.max_lateral_inertia);
      if (r.max_lateral_error > 0.02)
        std::fprintf(stderr,
                     "shear: warning: the lateral stress strayed %.1f %% from the target (more "
                     "than 2 %%): not a drained test at this strain rate\n",
                     100 * r.max_lateral_error);
      std::printf("wrote %s: %lld steps, %zu rows, %zu snapshots, %.1f s\n", out->c_str(),
                  (long long)r.steps, r.series.rows(), r.snapshots.size(), timer.seconds());
      return 0;
    };
  });
}
