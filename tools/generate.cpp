// generate: a random loose cloud of a gap-graded (or tabulated-PSD) sample in a cube of
// six rigid walls, radii reduced by --radius-factor (METHODS 1, 3.1); or import a packing.
#include "sample/generate.hpp"
#include "common.hpp"
#include "core/material_check.hpp"
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include <cstdio>

using namespace erodem;

int main(int argc, char** argv) {
  return tool_main("generate", argc, argv, [&](CLI::App& app, const ToolRun& run) {
    app.description(
        "Generate a random non-overlapping cloud of spheres (state file kind 'sample').\n"
        "Binary gap-graded mixture by default (fine diameters [fine-min, fine-min*fine-width],\n"
        "coarse [Gr*d_max, Gr*d_max*coarse-width], uniform by mass within each fraction),\n"
        "or a PSD table (--psd), or an imported packing (--from-text). Size by exactly one of\n"
        "--coarse, --total, --l-over-dmax. Prints N_c, N_f, box edge and expected L/D_max.");
    auto out = std::make_shared<std::string>();
    auto o = std::make_shared<sample::GenerateOptions>();
    auto fc = std::make_shared<double>(0.3);
    auto gr = std::make_shared<double>(3.0);
    auto fmin = std::make_shared<double>(1.0);
    auto fw = std::make_shared<double>(2.0);
    auto cw = std::make_shared<double>(2.0);
    auto psd_file = std::make_shared<std::string>();
    auto text_file = std::make_shared<std::string>();
    auto fine_below = std::make_shared<double>(0.0);
    auto nc = std::make_shared<std::int64_t>(0), nt = std::make_shared<std::int64_t>(0);
    auto lod = std::make_shared<double>(0.0);
    app.add_option("-o,--output", *out, "output state file (HDF5)")->required();
    app.add_option("--fc", *fc, "fine content m_F/(m_F+m_C) in [0,1] (binary mixture)")
        ->check(interval(0, 1))
        ->capture_default_str();
    app.add_option("--gap-ratio", *gr, "gap ratio Gr = D_min/d_max (>= 1)")
        ->check(at_least(1))
        ->capture_default_str();
    app.add_option("--fine-min-mm", *fmin, "smallest fine diameter d_min (mm)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--fine-width", *fw, "fine width ratio d_max/d_min")
        ->check(at_least(1))
        ->capture_default_str();
    app.add_option("--coarse-width", *cw, "coarse width ratio D_max/D_min")
        ->check(at_least(1))
        ->capture_default_str();
    auto opsd = app.add_option(
        "--psd", *psd_file,
        "PSD table file: lines 'diameter_mm percent_passing' (replaces the binary mixture)");
    auto otext = app.add_option(
        "--from-text", *text_file,
        "import a packing: lines 'x y z r' in m (YADE export.text); box = bounding box");
    app.add_option("--fine-below-mm", *fine_below,
                   "with --psd/--from-text: diameters below this are fines (mm); required there")
        ->check(above(0));
    auto onc =
        app.add_option("--coarse", *nc, "size: number of coarse particles N_c")->check(at_least(1));
    auto ont = app.add_option("--total", *nt, "size: total particle budget")->check(at_least(1));
    auto olod = app.add_option("--l-over-dmax", *lod,
                               "size: cube edge / largest diameter at the assumed --porosity")
                    ->check(above(0));
    app.add_option(
           "--porosity", o->sizing.porosity,
           "assumed porosity of the compacted sample (for --l-over-dmax and the expected L/D_max)")
        ->check(interval(0, 1, true, true))
        ->capture_default_str();
    app.add_option("--initial-porosity", o->initial_porosity,
                   "porosity of the generated box were radii at full size")
        ->check(interval(0, 1, true, true))
        ->capture_default_str();
    app.add_option("--radius-factor", o->radius_factor,
                   "generated radius / nominal radius (compact grows them back)")
        ->check(interval(0, 1, true))
        ->capture_default_str();
    app.add_option("--seed", o->seed, "RNG seed (GSL mt19937)")->capture_default_str();
    app.add_option("--max-attempts", o->max_attempts, "random trials to place one particle")
        ->check(at_least(1))
        ->capture_default_str();
    app.add_option("--density", o->material.density, "solid density rho (kg/m3)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--kn-over-d", o->material.kn_over_d,
                   "normal stiffness k_n/D (Pa); k_n = (k_n/D)*diameter")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--kt-over-kn", o->material.kt_over_kn, "tangential/normal stiffness ratio")
        ->check(at_least(0))
        ->capture_default_str();
    app.add_option("--friction", o->material.friction_deg,
                   "inter-particle friction angle phi (deg)")
        ->check(interval(0, 90, false, true))
        ->capture_default_str();
    app.add_option("--damping", o->material.damping, "Cundall local damping zeta")
        ->check(interval(0, 1, false, true))
        ->capture_default_str();
    app.add_option("--dt-safety", o->material.dt_safety,
                   "time-step safety factor alpha (METHODS 2.2); 0.8 needs damping: an "
                   "undamped binary collision at 0.8 gains 5 % energy on average (up to 44 %), "
                   "keep alpha <= 0.2 for undamped collisions (README \"DEM decisions\")")
        ->check(interval(0, 1, true))
        ->capture_default_str();
    opsd->excludes(otext);
    const OptionNames names = {{"fine content", "--fc"},
                               {"gap ratio", "--gap-ratio"},
                               {"smallest fine diameter", "--fine-min-mm"},
                               {"fine width ratio", "--fine-width"},
                               {"coarse width ratio", "--coarse-width"},
                               {"coarse count", "--coarse"},
                               {"total count", "--total"},
                               {"L/D_max", "--l-over-dmax"},
                               {"assumed porosity", "--porosity"},
                               {"initial porosity", "--initial-porosity"},
                               {"radius factor", "--radius-factor"},
                               {"solid density", "--density"},
                               {"k_n/D", "--kn-over-d"},
                               {"k_t/k_n", "--kt-over-kn"},
                               {"friction angle", "--friction"},
                               {"damping", "--damping"},
                               {"time-step safety factor", "--dt-safety"}};
    return naming_options(names, [=, &run]() -> int {
      check_distinct_files({{"--psd", *psd_file}, {"--from-text", *text_file}},
                           {{"--output", *out}});
      h5::check_writable(*out, "--output");
      const Material& m = o->material;
      if (const std::string bad = material_problem(m); !bad.empty())
        throw UsageError(bad);
      if (m.damping < 0.05 && m.dt_safety > 0.2)
        std::fprintf(stderr,
                     "generate: warning: --damping %g with --dt-safety %g: collisions gain "
                     "energy at this time step (README \"DEM decisions\"); use alpha <= 0.2 "
                     "without damping\n",
                     m.damping, m.dt_safety);
      if (onc->count())
        o->sizing.n_coarse = *nc;
      if (ont->count())
        o->sizing.n_total = *nt;
      if (olod->count())
        o->sizing.l_over_dmax = *lod;
      io::StateFile sf;
      sf.kind = "sample";
      std::vector<io::InputRef> inputs;
      std::optional<std::uint64_t> seed;
      if (!text_file->empty()) {
        if (!(*fine_below > 0))
          throw UsageError("--from-text needs --fine-below-mm > 0");
        sf.state = sample::read_text_packing(*text_file, *fine_below * 1e-3, m);
        inputs.push_back(io::input_ref(*text_file));
        sf.summary.set("radius_factor", 1.0);
        io::validate_state(sf.state, *text_file);
        std::size_t nf = 0;
        for (auto f : sf.state.fraction)
          nf += f == fine;
        std::printf("imported %zu particles (%zu fines) from %s\n", sf.state.size(), nf,
                    text_file->c_str());
      } else {
        if (onc->count() + ont->count() + olod->count() != 1)
          throw UsageError("give exactly one of --coarse, --total, --l-over-dmax");
        sample::Psd psd;
        if (!psd_file->empty()) {
          if (!(*fine_below > 0))
            throw UsageError("--psd needs --fine-below-mm > 0");
          psd = sample::read_psd_table(*psd_file, *fine_below * 1e-3);
          inputs.push_back(io::input_ref(*psd_file));
        } else {
          psd = sample::binary_psd(*fc, *gr, *fmin * 1e-3, *fw, *cw);
        }
        sample::GenerateReport rep;
        sf.state = sample::generate_cloud(psd, *o, rep);
        seed = o->seed;
        sf.summary.set("radius_factor", o->radius_factor);
        sf.summary.set("n_coarse", double(rep.n_coarse));
        sf.summary.set("n_fine", double(rep.n_fine));
        sf.summary.set("fc_target", rep.fc_target);
        sf.summary.set("fc", rep.fc_actual);
        sf.summary.set("fine_below", psd.fine_below);
        sf.summary.set("d_max", rep.d_max);
        sf.summary.set("box_edge", rep.box_edge);
        sf.summary.set("expected_edge", rep.expected_edge);
        sf.summary.set("expected_l_over_dmax", rep.expected_l_over_dmax);
        sf.summary.set("assumed_porosity", o->sizing.porosity);
        std::printf("N_c = %lld  N_f = %lld  fc = %.5f (target %.5f)\n", (long long)rep.n_coarse,
                    (long long)rep.n_fine, rep.fc_actual, rep.fc_target);
        std::printf("box edge %.6g m (radii x %.3g), expected compacted edge %.6g m, expected "
                    "L/D_max = %.3g\n",
                    rep.box_edge, o->radius_factor, rep.expected_edge, rep.expected_l_over_dmax);
      }
      sf.provenance = run.provenance(inputs, seed);
      io::write_state_file(*out, sf);
      std::printf("wrote %s (%zu particles) in %.3f s\n", out->c_str(), sf.state.size(),
                  run.seconds());
      return 0;
    });
  });
}
