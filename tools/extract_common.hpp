#pragma once
// The main shared by extract-random and extract-forcechain (METHODS 5): options, the
// extraction stage (stage/extraction.hpp), the file and the report.
#include "common.hpp"
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include "stage/extraction.hpp"
#include <cstdio>

namespace erodem {

/// `choose`: the tool offers --criterion forcechain|moment (else the criterion is `fixed`).
inline int extract_main(const char* name, erosion::Criterion fixed, bool choose, int argc,
                        char** argv) {
  return tool_main(name, argc, argv, [&](CLI::App& app, const ToolRun& run) {
    app.description(
        choose
            ? "Erosion by removal of fines chosen from the force network (METHODS 5): "
              "--criterion forcechain (loose-fraction fines,\nfewest contacts first, skeleton "
              "re-identified every step, skeleton fines only when the loose fraction runs out)\n"
              "or --criterion moment (smallest mean internal moment first, Scholtes et al. 2010)."
            : "Erosion by random removal of fines (METHODS 5), seeded and reproducible.");
    app.footer("Each step removes delta-mu-e of the ORIGINAL solid mass (the last particle may "
               "overshoot by one\n"
               "particle) and re-stabilises at the held stress state (servo on all walls) until "
               "equilibrium.\n"
               "Output: state file of kind 'eroded', per-step series under /observables, removed "
               "ids under /removed.");
    auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
    auto p = std::make_shared<stage::ExtractionSettings>();
    p->criterion = fixed;
    auto crit = std::make_shared<std::string>("forcechain");
    auto hold = std::make_shared<std::vector<double>>();
    add_input(app, *in, "input state (kind compacted, sheared or eroded; equilibrated)");
    app.add_option("-o,--output", *out, "output state file (kind eroded)")->required();
    app.add_option("--mu-e", p->mu_target, "total removed mass / original solid mass (-)")
        ->check(interval(0, 1, true, true))
        ->required();
    app.add_option("--delta-mu-e", p->dmu, "removal per step, fraction of the original mass (-)")
        ->check(interval(0, 1, true))
        ->capture_default_str();
    app.add_option("--seed", p->seed, "RNG seed (random order; tie breaks)")->capture_default_str();
    if (choose)
      app.add_option("--criterion", *crit, "forcechain | moment")
          ->capture_default_str()
          ->check(CLI::IsMember({"forcechain", "moment"}));
    app.add_option("--unbalanced-tol", p->criteria.unbalanced_tol,
                   "equilibrium: unbalanced force ratio below this")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--stress-tol", p->criteria.stress_tol,
                   "equilibrium: servo stresses within this relative error")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--max-steps-per-step", p->max_steps_per_step,
                   "DEM steps allowed to re-stabilise after one removal")
        ->check(at_least(1))
        ->capture_default_str();
    app.add_option("--stress-target,--hold-stress", *hold,
                   "servo targets s1 s2 s3 held during erosion (Pa; the state's "
                   "/walls/stress_target; --hold-stress: the old name); default: the input's")
        ->check(above(0))
        ->expected(3);
    app.add_flag("--allow-unequilibrated", p->allow_unequilibrated,
                 "accept an input that is not in equilibrium");
    app.add_option("--threads", p->threads, "OpenMP threads (0: default)")
        ->check(at_least(0))
        ->capture_default_str();
    add_density_scaling(app, p->density_scaling);
    add_servo_inertia(app, p->servo_inertia);
    const OptionNames names = {{"mu_e", "--mu-e"}, {"delta mu_e", "--delta-mu-e"}};
    return naming_options(names, [=, &app, &run]() -> int {
      check_distinct_files({{"--input", *in}}, {{"--output", *out}});
      h5::check_writable(*out, "--output");
      if (choose)
        p->criterion =
            *crit == "moment" ? erosion::Criterion::moment : erosion::Criterion::forcechain;
      if (!hold->empty())
        p->hold_stress = Vec3((*hold)[0], (*hold)[1], (*hold)[2]);
      stage::check_extraction_settings(*p);
      io::ReadOptions ro;
      ro.snapshots = false;
      ro.accept_kinds = {"compacted", "sheared", "eroded"};
      const io::StateFile src = io::read_state_file(*in, ro);
      auto progress = [&](int k, double mu, const stage::EquilibriumReport& er) {
        std::fprintf(stderr,
                     "%s: step %d mu_e = %.4f, re-stabilised in %lld steps (unbalanced %.3g)%s\n",
                     app.get_name().c_str(), k, mu, (long long)er.steps, er.unbalanced,
                     er.converged ? "" : " NOT CONVERGED");
      };
      stage::ExtractionResult r;
      try {
        r = stage::run_extraction(*p, src.state, progress);
      } catch (const InputError& e) { // the refusal that --allow-unequilibrated lifts
        const std::string m = e.what();
        if (m.find("not in equilibrium") != std::string::npos)
          throw InputError(m + " (--allow-unequilibrated)");
        throw;
      }
      if (!r.all_converged)
        throw NumericalError(
            "a removal step did not reach equilibrium within --max-steps-per-step " +
            std::to_string(p->max_steps_per_step) + " DEM steps; nothing written");
      io::StateFile sf;
      sf.kind = "eroded";
      sf.state = r.state;
      sf.series = r.series;
      sf.removed_id = r.removed_id;
      sf.removed_step = r.removed_step;
      sf.summary.values = r.summary.values;
      sf.summary.text = r.summary.text;
      sf.provenance = run.provenance({io::input_ref(*in)}, p->seed);
      io::write_state_file(*out, sf);
      const auto& S = r.summary;
      std::printf(
          "removed %zu fines, mu_e = %.5f (target %.5f), e = %.4f, e_c = %.4f, eps_v = %.3g\n",
          r.removed_id.size(), r.mu_e, p->mu_target, S.at("e"), S.at("e_c"), S.at("eps_v"));
      std::printf("wrote %s in %.1f s\n", out->c_str(), run.seconds());
      return 0;
    });
  });
}

} // namespace erodem
