// compact: isotropic compaction of a generated sample (METHODS 3.2): grow the radii
// back to full size with the compaction friction phi_c (walls fixed), servo the six
// walls to the isotropic target, reset the friction to the shear value and
// re-stabilise. phi_c is given (--phi) or searched (--relative-density, --target-ec).
// The stage: stage/compaction.hpp. Output: state file kind "compacted" (summary keys:
// data-schema/compact.md).
#include "checkpoint.hpp"
#include "common.hpp"
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include "measure/contact_geometry.hpp"
#include "stage/compaction.hpp"
#include <cstdio>
#include <filesystem>

using namespace erodem;

namespace {

/// progress: a rewritten line on a terminal, plain log lines (every ~10 s) otherwise
struct Progress {
  bool tty = stderr_is_tty();
  WallTimer t;
  double last = -1e9;
  void report(const dem::Simulation& s, const stage::CompactionProgress& p, double phi,
              bool force) {
    const double now = t.seconds();
    if (!force && now - last < (tty ? 0.5 : 10.0))
      return;
    last = now;
    static const char* names[] = {"growth", "servo", "re-stabilise", "done"};
    std::fprintf(
        stderr,
        "%sphi_c %.3f  %-12s step %9lld  e %.5f  p %.4g kPa  unbalanced %.3g (all particles "
        "%.3g)  dt %.3g s  %.0f s%s",
        tty ? "\r" : "", phi, names[std::min(p.phase, 3)], (long long)p.total_steps, p.e,
        measure::mean_stress(s.wall_stress()) / 1e3, s.unbalanced_force_ratio(),
        s.unbalanced_force_ratio_all(), s.dt(), now, tty ? "   " : "\n");
    std::fflush(stderr);
  }
};

} // namespace

int main(int argc, char** argv) {
  return tool_main("compact", argc, argv, [&](CLI::App& app, const ToolRun& run) {
    app.description(
        "Isotropic compaction of a generated sample (METHODS 3.2): radius expansion with the\n"
        "compaction friction phi_c (walls fixed), six-wall servo to --confining until "
        "equilibrium,\n"
        "friction reset to --friction and re-stabilisation. Writes kind 'compacted'.\n"
        "Exactly one mode: --phi, --relative-density (with --emax-file/--emin-file) or "
        "--target-ec.");
    auto c = std::make_shared<stage::CompactSettings>();
    auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
    auto emax_file = std::make_shared<std::string>(), emin_file = std::make_shared<std::string>();
    auto checkpoint_every = std::make_shared<std::int64_t>(0);
    auto resume = std::make_shared<bool>(false);
    add_input(app, *in, "input state file (kind sample or compacted)");
    app.add_option("-o,--output", *out, "output state file (HDF5)")->required();
    auto o_phi = app.add_option("--phi", c->phi, "compaction friction phi_c (deg), in [0, 90)")
                     ->check(interval(0, 90, false, true));
    auto o_dr = app.add_option("--relative-density", c->dr,
                               "target relative density Dr = (e_max - e)/(e_max - e_min), [0, 1]")
                    ->check(interval(0, 1));
    auto o_ec = app.add_option("--target-ec", c->target_ec,
                               "target intergranular void ratio e_c (-): search on phi_c")
                    ->check(above(0));
    auto o_emax = app.add_option(
        "--emax-file", *emax_file,
        "loosest compacted state of the same input file and settings (summary e = e_max)");
    auto o_emin = app.add_option(
        "--emin-file", *emin_file,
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
    app.add_option("--resort-every", c->resort_every,
                   "servo and re-stabilisation: the particles put in Morton order at the phase's "
                   "start and every this many steps (memory locality, a cost knob; 0: never). It "
                   "changes the last bits, so a checkpoint is resumed only with the same value")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--stress-tol", c->stress_tol,
                   "equilibrium: servo stresses within this relative error of the target (-)")
        ->check(above(0))
        ->capture_default_str();
    add_servo_inertia(app, c->servo_inertia);
    add_density_scaling(app, c->density_scaling);
    app.add_option("--checkpoint-every", *checkpoint_every,
                   "write <output>.checkpoint every this many DEM steps (0: never)")
        ->check(at_least(0))
        ->capture_default_str();
    app.add_flag("--resume", *resume,
                 "continue from <output>.checkpoint when present (same input and options)");
    o_phi->excludes(o_dr)->excludes(o_ec);
    o_dr->excludes(o_ec);
    o_emax->needs(o_dr);
    o_emin->needs(o_dr);
    o_dr->needs(o_emax)->needs(o_emin);
    const OptionNames names = {
        {"search tolerance", "--tol"},        {"friction", "--friction"},
        {"confining stress", "--confining"},  {"threads", "--threads"},
        {"growth steps", "--growth-steps"},   {"max steps", "--max-steps"},
        {"growth rate", "--growth-rate"},     {"unbalanced force tolerance", "--unbalanced-tol"},
        {"stress tolerance", "--stress-tol"}, {"max evaluations", "--max-evaluations"}};

    return naming_options(names, [=, &run]() -> int {
      const stage::CompactSettings& cf = *c;
      if (o_phi->count() && !(cf.phi >= 0 && cf.phi < 90))
        throw UsageError("--phi " + std::to_string(cf.phi) + ": must be in [0, 90) deg");
      if (!o_phi->count() && !o_dr->count() && !o_ec->count())
        throw UsageError("one of --phi, --relative-density, --target-ec is required");
      if (o_dr->count() && !(cf.dr >= 0 && cf.dr <= 1))
        throw UsageError("--relative-density must be in [0, 1]");
      if (o_ec->count() && !(cf.target_ec > 0))
        throw UsageError("--target-ec must be > 0");
      stage::check_compact_settings(cf);
      if (*checkpoint_every < 0)
        throw UsageError("--checkpoint-every must be >= 0");
      check_distinct_files(
          {{"input", *in}, {"--emax-file", *emax_file}, {"--emin-file", *emin_file}},
          {{"--output", *out},
           {"--checkpoint-every",
            *checkpoint_every > 0 || *resume ? io::checkpoint_path(*out) : std::string()}});
      h5::check_writable(*out, "--output");

      io::ReadOptions ro;
      ro.snapshots = false;
      ro.accept_kinds = {"sample", "compacted"};
      const io::StateFile f = io::read_state_file(*in, ro);
      const stage::CompactInput si{*in, &f.state, f.kind == "sample", f.summary.values,
                                   h5::sha256_file(*in)};
      std::vector<io::InputRef> inputs = {{*in, si.sha256}};
      std::vector<stage::BracketState> brackets; // e_max, e_min
      if (cf.dr >= 0) {
        ro.accept_kinds = {"compacted"};
        for (const PathArg& b : {PathArg{"--emax-file", *emax_file}, {"--emin-file", *emin_file}}) {
          const io::StateFile bf = io::read_state_file(b.path, ro);
          brackets.push_back({b.option + " " + b.path, bf.state.size(),
                              bf.provenance.inputs.empty() ? "" : bf.provenance.inputs[0].sha256,
                              bf.summary.values});
          inputs.push_back(io::input_ref(b.path));
        }
      }
      stage::CompactHooks hooks;
      hooks.log.warn = [](const std::string& m) {
        std::fprintf(stderr, "compact: warning: %s\n", m.c_str());
      };
      hooks.log.note = [](const std::string& m) {
        std::fprintf(stderr, "compact: %s\n", m.c_str());
      };
      auto progress = std::make_shared<Progress>();
      hooks.progress = [progress](const dem::Simulation& s, const stage::CompactionProgress& p,
                                  double phi, bool final) { progress->report(s, p, phi, final); };
      stage::Checkpointing ck =
          checkpointing("compact", *out, *in, *checkpoint_every, *resume, false);
      // whether this run has a checkpoint to go on from: one it resumed or one it wrote
      auto have_ckpt = std::make_shared<bool>(false);
      if (ck.write)
        ck.write = [w = ck.write, have_ckpt](const stage::Checkpoint& c) {
          w(c);
          *have_ckpt = true;
        };
      if (ck.resume)
        ck.resume = [rd = ck.resume, have_ckpt](const stage::Checkpoint& tags) {
          std::optional<stage::Checkpoint> c = rd(tags);
          *have_ckpt = *have_ckpt || c.has_value();
          return c;
        };
      const stage::CompactResult r = [&] {
        try {
          return stage::run_compact(cf, si, brackets, ck, hooks);
        } catch (const BudgetError& e) { // how to go on from here
          std::string m = e.what();
          if (*have_ckpt)
            m += "; the checkpoint " + io::checkpoint_path(*out) +
                 " is kept: the same command with a larger --max-steps" +
                 (*resume ? "" : " and --resume") + " goes on from it";
          else if (*checkpoint_every > 0)
            m += "; no checkpoint was written yet (the budget ran out within the first "
                 "--checkpoint-every interval): rerun with a larger --max-steps";
          else
            m += "; rerun with a larger --max-steps (with --checkpoint-every N --resume a rerun "
                 "goes on where a run stopped)";
          throw BudgetError(m);
        }
      }();
      if (progress->tty)
        std::fprintf(stderr, "\n");

      io::StateFile o;
      o.kind = "compacted";
      o.state = r.state;
      o.series = r.series;
      o.summary.values = r.summary.values;
      o.summary.text = r.summary.text;
      o.summary.set("wall_time_s", run.seconds());
      o.provenance = run.provenance(inputs);
      io::write_state_file(*out, o);
      std::error_code ec;
      std::filesystem::remove(io::checkpoint_path(*out), ec);
      const stage::Summary& S = r.summary;
      std::printf("compact: phi_c %.4f deg: e %.5f n %.5f e_c %.5f e_f %.5f  N_C^CC %.3f Z %.3f\n",
                  S.at("phi_c"), S.at("e"), S.at("n"), S.at("e_c"), S.at("e_f"), S.at("N_C_CC"),
                  S.at("Z"));
      std::printf("compact: sigma %.5g %.5g %.5g Pa (homogenised vs wall %.3g)  unbalanced %.3g  "
                  "steps %lld  dt %.4g s (%s)\n",
                  S.at("sigma_1"), S.at("sigma_2"), S.at("sigma_3"),
                  S.at("homogenised_vs_wall_mismatch"), S.at("unbalanced"),
                  (long long)S.at("steps"), S.at("dt"), S.text.at("dt_rule").c_str());
      std::printf("compact: wrote %s in %.2f s\n", out->c_str(), run.seconds());
      return 0;
    });
  });
}
