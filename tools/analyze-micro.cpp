// analyze-micro: the micro-mechanical analysis of METHODS 4 for a state file, or
// for every snapshot and the final state of a shear file; writes an analysis file
// (data-schema/analysis.md) and a JSON summary beside it.
#include "common.hpp"
#include "io/analysis_io.hpp"
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include "measure/micro.hpp"
#include <algorithm>
#include <cstdio>
#include <filesystem>

using namespace erodem;

namespace {
std::string default_summary_path(const std::string& out) {
  std::string base = out;
  for (const char* ext : {".h5", ".hdf5"}) {
    const std::string e(ext);
    if (base.size() > e.size() && base.compare(base.size() - e.size(), e.size(), e) == 0) {
      base.resize(base.size() - e.size());
      break;
    }
  }
  return base + ".summary.json";
}
} // namespace

int main(int argc, char** argv) {
  return tool_main("analyze-micro", argc, argv, [&](CLI::App& app, const ToolRun& run) {
    app.description(
        "Micro-mechanical analysis (METHODS 4) of a state file, or of every snapshot and the\n"
        "final state of a shear file: void ratios, coordination numbers, fabric, homogenised\n"
        "stress split by contact category and walls, internal moments, fine/coarse stresses,\n"
        "strong/weak networks, skeleton/loose fraction, micro-structure category. Writes an\n"
        "analysis file (schema erodem.analysis) and a JSON summary. A state without contacts\n"
        "(a fresh sample) is refused (exit 3).");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto summary = std::make_shared<std::string>();
    auto snaps = std::make_shared<std::vector<std::string>>();
    auto final_only = std::make_shared<bool>(false);
    auto no_particles = std::make_shared<bool>(false);
    auto no_walls = std::make_shared<bool>(false);
    auto opt = std::make_shared<measure::MicroOptions>();
    add_input(app, *in, "input state file (any erodem.state kind with contacts)");
    app.add_option("-o,--output", *out, "output analysis file (HDF5)")->required();
    app.add_option("--summary", *summary,
                   "JSON summary path (default: the output name with .h5 replaced by "
                   ".summary.json)");
    app.add_option("--snapshot", *snaps,
                   "analyse only these snapshot labels (repeatable; a missing label is an "
                   "error); default: every snapshot")
        ->take_all();
    app.add_flag("--final-only", *final_only, "analyse the final state only, no snapshot");
    app.add_flag("--no-particles", *no_particles,
                 "omit the per-particle datasets (moments, particle stress, class)");
    app.add_flag("--skeleton-ignores-walls", *no_walls,
                 "do not count particle-wall contacts for the skeleton (default: they count)");
    app.add_option("--pdf-bins", opt->pdf_bins, "bins of the f_n/<f_n> histogram")
        ->check(interval(1, 1e6))
        ->capture_default_str();
    app.add_option("--pdf-xmax", opt->pdf_x_max, "upper end of the f_n/<f_n> histogram (-)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--floating-share", opt->category.fines_floating_share,
                   "category 1 (fines floating) when C-C dominates and the C-F + F-F share of "
                   "q is below this (-)")
        ->check(interval(0, 1))
        ->capture_default_str();
    app.add_option("--isotropic-qp", opt->category.isotropic_q_over_p,
                   "below this |q/p| the categories use the shares of p, not q (-)")
        ->check(at_least(0))
        ->capture_default_str();
    return [=, &run]() -> int {
      if (*final_only && !snaps->empty())
        throw UsageError("--final-only and --snapshot exclude each other");
      if (opt->pdf_bins < 1 || opt->pdf_bins > 1'000'000 || !(opt->pdf_x_max > 0))
        throw UsageError("--pdf-bins must be in [1, 1000000] and --pdf-xmax > 0");
      if (!(opt->category.fines_floating_share >= 0 && opt->category.fines_floating_share <= 1))
        throw UsageError("--floating-share must be in [0, 1]");
      if (!(opt->category.isotropic_q_over_p >= 0))
        throw UsageError("--isotropic-qp must be >= 0");
      opt->skeleton.count_wall_contacts = !*no_walls;
      const std::string sum_path = summary->empty() ? default_summary_path(*out) : *summary;
      h5::check_writable(*out, "--output");
      h5::check_writable(sum_path, "--summary");
      check_distinct_files({{"input", *in}}, {{"--output", *out}, {"--summary", sum_path}});

      io::ReadOptions ro;
      ro.snapshots = !*final_only;
      io::StateFile sf = io::read_state_file(*in, ro);
      // which states: the chosen snapshots (or all), then the final state
      std::vector<std::pair<std::string, const State*>> todo;
      if (!snaps->empty()) {
        for (const std::string& l : *snaps) {
          auto it = std::find_if(sf.snapshots.begin(), sf.snapshots.end(),
                                 [&](const io::Snapshot& s) { return s.label == l; });
          if (it == sf.snapshots.end()) {
            std::string have;
            for (auto& s : sf.snapshots)
              have += (have.empty() ? "" : ", ") + s.label;
            throw InputError(*in + ": no snapshot '" + l + "' (the file has " +
                             (have.empty() ? std::string("no snapshots") : have) + ")");
          }
          todo.emplace_back(l, &it->state);
        }
      } else {
        for (const io::Snapshot& s : sf.snapshots)
          todo.emplace_back(s.label, &s.state);
        // chronological order (the order of a shear run), whatever order the file lists them
        std::stable_sort(todo.begin(), todo.end(), [](const auto& x, const auto& y) {
          return x.second->step < y.second->step ||
                 (x.second->step == y.second->step && x.second->time < y.second->time);
        });
      }
      std::string final_label = "final";
      for (const auto& t : todo)
        if (t.first == final_label)
          final_label = "final_state";
      todo.emplace_back(final_label, &sf.state);

      io::AnalysisFile af;
      af.source_path = *in;
      af.source_kind = sf.kind;
      af.source_summary = sf.summary.values;
      af.particles = !*no_particles;
      for (const auto& [label, st] : todo) {
        WallTimer t;
        io::AnalysisEntry e;
        e.label = label;
        e.time = st->time;
        e.step = st->step;
        if (af.particles)
          e.ids = st->id;
        try {
          e.a = measure::analyze_micro(*st, *opt);
        } catch (const InputError& err) {
          throw InputError(
              *in + ": " +
              (label == final_label ? std::string("final state") : "snapshot '" + label + "'") +
              ": " + err.what());
        }
        const auto& a = e.a;
        const double p = measure::mean_stress(a.stress.total);
        std::printf("%-12s N %lld  contacts %zu  e %.4f  e_c %.4f  p %.4g Pa  q/p %.4f  "
                    "N_C^CC %.3f  alpha %.3f  weak %.1f%%  skeleton %.1f%%  category %d (%s)  "
                    "|sigma-wall|/p %.2e  (%.3f s)\n",
                    label.c_str(), (long long)a.coordination.N, st->contacts.size(), a.voids.e,
                    a.voids.e_c, p, measure::deviator_stress(a.stress.total) / p,
                    a.coordination.N_C_CC, a.fractions.alpha, a.networks.weak_percent,
                    a.skeleton_stats.skeleton_percent, a.category.category, a.category.name.c_str(),
                    a.homogenised_vs_wall_mismatch, t.seconds());
        af.entries.push_back(std::move(e));
      }
      af.provenance = run.provenance({io::input_ref(*in)});
      io::write_analysis_file(*out, sum_path, af);
      std::printf("wrote %s and %s (%zu analyses) in %.3f s\n", out->c_str(), sum_path.c_str(),
                  af.entries.size(), run.seconds());
      return 0;
    };
  });
}
