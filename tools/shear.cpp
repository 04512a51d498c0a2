// shear: drained triaxial compression (METHODS 3.3) of a compacted or eroded state
// (stage/triaxial.hpp: the shear stage).
#include "checkpoint.hpp"
#include "common.hpp"
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include "measure/contact_geometry.hpp"
#include "stage/triaxial.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

using namespace erodem;

int main(int argc, char** argv) {
  return tool_main("shear", argc, argv, [&](CLI::App& app, const ToolRun& run) {
    app.description(
        "Drained triaxial compression along axis 1 (x): imposed axial strain rate, lateral\n"
        "stresses held by the servo, up to --final-strain or until q/p reaches --target-eta\n"
        "(then held: used to erode at a sheared state). Writes a state file of kind 'sheared'\n"
        "with the METHODS 3.3 time series under /observables, snapshots at --snapshot-at strains,\n"
        "at the peak of q/p and at the end, and the summary ((q/p)_max, its strain, residual,\n"
        "maximum dilatancy). Strains in the series are counted from the input state.");
    auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
    auto s = std::make_shared<stage::ShearSettings>();
    stage::TriaxialParams* p = &s->triaxial;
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
    app.add_option(
           "--stop-past-peak", p->stop_past_peak,
           "stop at the first record this much axial strain past the largest q/p so far "
           "and at least --peak-drop below it (-; 0: run to --final-strain). For studies "
           "of the peak only (make rev): the rows and the peak up to the stop are the whole "
           "run's (a later, higher peak is not looked for); no residual in the summary. For dense "
           "samples with a peak: a loose sample's q/p can dip and rise again (README "
           "\"Sample size (REV)\")")
        ->check(interval(0, 0.9, false, true))
        ->capture_default_str();
    auto odrop =
        app.add_option(
               "--peak-drop", p->peak_drop,
               "with --stop-past-peak: the fall of q/p below its largest value that the stop "
               "also needs (fraction)")
            ->check(interval(0, 1, true, true))
            ->capture_default_str();
    auto oeta = app.add_option("--target-eta", *eta,
                               "stop when q/p reaches this value and hold it (servo on s1)")
                    ->check(interval(0, 3, true, true));
    auto ofric = app.add_option("--friction", *friction,
                                "inter-particle friction during shear (deg; default: the input's)")
                     ->check(interval(0, 90, false, true));
    app.add_option("--threads", s->threads, "OpenMP threads (0: OMP_NUM_THREADS or all cores)")
        ->check(at_least(0))
        ->capture_default_str();
    add_density_scaling(app, s->density_scaling);
    add_servo_inertia(app, s->servo_inertia);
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
        "--force", s->force,
        "run even when the inertia number exceeds the quasi-static limit 1e-2, the contacts are "
        "too soft for the axial stress of a peak (METHODS 1.3) or the "
        "lateral stress error exceeds --max-lateral-error");
    const OptionNames names = {
        {"strain rate", "--strain-rate"},       {"final strain", "--final-strain"},
        {"record interval", "--record-every"},  {"snapshot strain", "--snapshot-at"},
        {"target eta", "--target-eta"},         {"friction", "--friction"},
        {"confining stress", "--confining"},    {"max lateral error", "--max-lateral-error"},
        {"stop past peak", "--stop-past-peak"}, {"peak drop", "--peak-drop"}};
    return naming_options(names, [=, &run]() -> int {
      // options first, before the input is read
      if (ofric->count())
        s->friction = *friction;
      if (oeta->count())
        p->target_eta = *eta;
      if (odrop->count() && !(p->stop_past_peak > 0))
        throw UsageError("--peak-drop is a condition of --stop-past-peak: give both or neither");
      stage::check_shear_settings(*s);
      if (*ckpt_every < 0)
        throw UsageError("--checkpoint-every must be >= 0");
      check_distinct_files({{"--input", *in}},
                           {{"--output", *out},
                            {"--checkpoint-every",
                             *ckpt_every > 0 || *resume ? *out + ".checkpoint" : std::string()}});
      h5::check_writable(*out, "--output");
      io::ReadOptions ro;
      ro.snapshots = false;
      ro.accept_kinds = {"compacted", "eroded"};
      const io::StateFile src = io::read_state_file(*in, ro);
      const std::string sha = io::input_ref(*in).sha256;
      const stage::Checkpointing ck = checkpointing("shear", *out, *in, *ckpt_every, *resume, true);
      stage::Log log;
      log.warn = [](const std::string& m) {
        std::fprintf(stderr, "shear: warning: %s\n", m.c_str());
      };
      const bool tty = stderr_is_tty();
      double last_print = -1;
      auto progress = [&](const dem::Simulation& sim, double eps1) {
        if (eps1 - last_print < 0.01 && eps1 < p->final_strain)
          return;
        last_print = eps1;
        const Vec3 sig = sim.wall_stress();
        std::fprintf(stderr,
                     tty ? "\rshear: eps_1 = %6.4f  q/p = %6.4f  steps %lld  %.0f s   "
                         : "shear: eps_1 = %.4f q/p = %.4f steps %lld %.0f s\n",
                     eps1, measure::deviator_stress(sig) / measure::mean_stress(sig),
                     (long long)sim.steps_done(), run.seconds());
      };
      stage::ShearResult r;
      try {
        r = stage::run_shear(*s, src.state, *in, sha, ck, log, progress);
      } catch (const UsageError& e) { // the refusals that --force lifts
        const std::string m = e.what();
        if (m.find("inertia number") != std::string::npos)
          throw UsageError(m + "; lower it or pass --force");
        if (m.find("dense peak") != std::string::npos)
          throw UsageError(m + " (or pass --force)");
        throw;
      }
      if (tty)
        std::fprintf(stderr, "\n");
      io::StateFile sf;
      sf.kind = "sheared";
      sf.state = r.state;
      sf.series = r.series;
      for (auto& sn : r.snapshots)
        sf.snapshots.push_back({sn.label, sn.state});
      sf.summary.values = r.summary.values;
      sf.summary.text = r.summary.text;
      sf.provenance = run.provenance({{*in, sha}});
      io::write_state_file(*out, sf);
      std::filesystem::remove(io::checkpoint_path(*out));
      const stage::TriaxialResult& t = r.triaxial;
      const auto e1 = std::find(r.series.names.begin(), r.series.names.end(), "eps_1");
      const double eps_end =
          e1 == r.series.names.end()
              ? std::nan("")
              : r.series.columns[std::size_t(e1 - r.series.names.begin())].back();
      if (t.stopped_past_peak)
        std::printf("(q/p)_max = %.4f at eps_1 = %.4f; stopped past the peak at eps_1 = %.4f (no "
                    "residual); max dilatancy %.3f\n",
                    t.qp_max, t.eps_at_peak, eps_end, t.max_dilatancy);
      else
        std::printf("(q/p)_max = %.4f at eps_1 = %.4f; residual %.4f; max dilatancy %.3f\n",
                    t.qp_max, t.eps_at_peak, t.qp_residual, t.max_dilatancy);
      std::printf("indicators: lateral stress error max %.2g, homogenised vs wall mismatch max "
                  "%.2g, I = %.2g, lateral walls' I max %.2g\n",
                  t.max_lateral_error, t.max_hom_mismatch, r.inertia_number, t.max_lateral_inertia);
      std::printf("wrote %s: %lld steps, %zu rows, %zu snapshots, %.1f s\n", out->c_str(),
                  (long long)t.steps, r.series.rows(), r.snapshots.size(), run.seconds());
      return 0;
    });
  });
}
