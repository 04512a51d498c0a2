// rev-stats: representative elementary volume statistics across replicate samples
// (METHODS 4) from analysis files of analyze-micro: per replicate set the means and
// coefficients of variation C_v of porosity, N_C^CC and (q/p)_max; the study's
// fitted C_v relations; the minimum L/D_max (and particle count) for an admissible
// C_v; and a least-squares refit of the relation's coefficients (GSL).
#include "common.hpp"
#include "io/analysis_io.hpp"
#include "io/h5.hpp"
#include "measure/rev.hpp"
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

using namespace erodem;

namespace {

std::string num(double v) {
  if (!std::isfinite(v))
    return "nan";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
} // namespace

int main(int argc, char** argv) {
  return tool_main("rev-stats", argc, argv, [&](CLI::App& app) {
    app.description(
        "REV statistics (METHODS 4) across replicate samples. Each --set lists the analysis\n"
        "files (from analyze-micro) of replicates of one sample definition (same PSD, fc, size;\n"
        "different seeds). Prints per set the means and C_v = std/mean (%) of porosity,\n"
        "N_C^CC and (q/p)_max, the study's relations C_v = -2.0 L/D - 0.196 fc + 21.8 (Gr = 3)\n"
        "and C_v = -2.11 L/D - 0.15 fc + 1.41 Gr + 17.96, the minimum L/D_max (and particles)\n"
        "for --cv-admissible, and refits the relation on the sets (GSL linear least squares).\n"
        "With --shear-set (one per --set, the same files in the same order), porosity and\n"
        "N_C^CC come from the analysis files (of the compacted samples) and (q/p)_max from the\n"
        "summaries of their shears; each shear must have been sheared from the state its\n"
        "analysis file analysed (SHA-256 in the provenance).\n"
        "--sets-csv reads sets back from CSVs that -o wrote (their per-set means and C_v; e.g.\n"
        "the committed pieces of a size study whose files are gone), after the --set sets, so\n"
        "the refit can span sets made at different times.");
    auto sets = std::make_shared<std::vector<std::vector<std::string>>>();
    auto shear_sets = std::make_shared<std::vector<std::vector<std::string>>>();
    auto sets_csv = std::make_shared<std::vector<std::string>>();
    auto label = std::make_shared<std::string>("final");
    auto qp_key = std::make_shared<std::string>("qp_max");
    auto quantity = std::make_shared<std::string>("max");
    auto cv_adm = std::make_shared<double>(2.0);
    auto out = std::make_shared<std::string>();
    app.add_option("--set", *sets,
                   "analysis files of one replicate set (repeat --set for each set; >= 2 files)")
        ->expected(1, -1);
    app.add_option("--sets-csv", *sets_csv,
                   "a CSV that rev-stats -o wrote: its rows are sets too, after the --set ones "
                   "(repeatable)");
    app.add_option("--shear-set", *shear_sets,
                   "the shear files of the replicates of the matching --set, in its order "
                   "((q/p)_max from their summaries)")
        ->expected(1, -1);
    app.add_option("--label", *label, "which analysis of each file (label under /analyses)")
        ->capture_default_str();
    app.add_option("--qp-key", *qp_key,
                   "name of (q/p)_max in the analysed file's summary (/source_summary)")
        ->capture_default_str();
    app.add_option("--fit-quantity", *quantity,
                   "C_v fitted and used for the minimum L/D: porosity | N_C_CC | qp_max | max "
                   "(the largest of those available)")
        ->check(CLI::IsMember({"porosity", "N_C_CC", "qp_max", "max"}))
        ->capture_default_str();
    app.add_option("--cv-admissible", *cv_adm, "admissible coefficient of variation C_v (%)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("-o,--output", *out, "also write the per-set table as CSV to this file");
    return [=]() -> int {
      WallTimer timer;
      if (!(*cv_adm > 0))
        throw UsageError("--cv-admissible must be > 0");
      if (sets->empty() && sets_csv->empty())
        throw UsageError("give --set (analysis files) or --sets-csv (a rev-stats CSV)");
      for (const auto& s : *sets)
        if (s.size() < 2)
          throw UsageError("--set needs at least 2 replicate files");
      std::vector<PathArg> inputs;
      if (!shear_sets->empty()) {
        if (shear_sets->size() != sets->size())
          throw UsageError("--shear-set must be given once per --set (" +
                           std::to_string(shear_sets->size()) + " against " +
                           std::to_string(sets->size()) + ")");
        for (std::size_t i = 0; i < sets->size(); ++i)
          if ((*shear_sets)[i].size() != (*sets)[i].size())
            throw UsageError("--shear-set " + std::to_string(i + 1) + " has " +
                             std::to_string((*shear_sets)[i].size()) + " files, its --set " +
                             std::to_string((*sets)[i].size()));
      }
      for (const auto& s : *sets)
        for (const auto& f : s)
          inputs.push_back({"--set", f});
      for (const auto& s : *shear_sets)
        for (const auto& f : s)
          inputs.push_back({"--shear-set", f});
      for (const auto& f : *sets_csv)
        inputs.push_back({"--sets-csv", f});
      check_distinct_files(inputs, {{"--output", *out}});
      if (!out->empty())
        h5::check_writable(*out, "--output");

      const measure::CvQuantity q = *quantity == "porosity" ? measure::CvQuantity::porosity
                                    : *quantity == "N_C_CC" ? measure::CvQuantity::N_C_CC
                                    : *quantity == "qp_max" ? measure::CvQuantity::qp_max
                                                            : measure::CvQuantity::max;
      std::vector<measure::RevRow> rows;
      for (std::size_t i = 0; i < sets->size(); ++i) {
        const auto& files = (*sets)[i];
        std::vector<measure::Replicate> reps;
        for (std::size_t j = 0; j < files.size(); ++j)
          reps.push_back(
              io::read_replicate(files[j], *label, *qp_key,
                                 shear_sets->empty() ? std::string() : (*shear_sets)[i][j]));
        rows.push_back(measure::rev_row(measure::replicate_set_stats(reps), q, *cv_adm));
      }
      for (const auto& f : *sets_csv)
        for (const auto& s : io::read_rev_sets_csv(f))
          rows.push_back(measure::rev_row(s, q, *cv_adm));

      std::ostringstream csv;
      csv << io::kRevCsvHeader << "\n";
      std::printf("%-4s %3s %8s %7s %5s %9s %8s %8s %8s %8s %8s %8s %9s %9s %9s %10s\n", "set", "n",
                  "L/D", "fc%", "Gr", "N", "n_por", "Cv_n%", "NcCC", "Cv_Nc%", "qpmax", "Cv_qp%",
                  "Cv_gr3%", "Cv_all%", "minL/D", "minN");
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const auto& r = rows[i];
        const auto& s = r.stats;
        std::printf("%-4zu %3d %8.3f %7.2f %5.2f %9.0f %8.5f %8.4f %8.4f %8.4f %8.4f %8.4f %9.4f "
                    "%9.4f %9.3f %10.0f\n",
                    i + 1, s.n, s.L_over_D, s.fc_percent, s.Gr, s.n_particles, s.porosity,
                    s.cv_porosity, s.N_C_CC, s.cv_N_C_CC, s.qp_max, s.cv_qp_max, r.cv_study_gr3,
                    r.cv_study_all_gr, r.min_L_over_D_study, r.min_particles_study);
        csv << i + 1 << "," << s.n;
        for (double v : {s.L_over_D, s.fc_percent, s.Gr, s.n_particles, s.porosity, s.cv_porosity,
                         s.N_C_CC, s.cv_N_C_CC, s.qp_max, s.cv_qp_max, r.cv, r.cv_study_gr3,
                         r.cv_study_all_gr, r.min_L_over_D_study, r.min_particles_study})
          csv << "," << num(v);
        csv << "\n";
      }
      std::printf("minimum L/D_max for C_v <= %.3g %% from the study's relation (Gr = 3 fit when "
                  "Gr ~ 3, else the general one); minN = particles at that L/D\n",
                  *cv_adm);

      // refit: with Gr when the sets span several gap ratios
      const std::vector<measure::CvPoint> pts = measure::cv_points(rows);
      const bool several_gr = measure::spans_gap_ratios(pts);
      const std::size_t need = several_gr ? 4 : 3;
      if (pts.size() >= need) {
        try {
          const auto fit = measure::fit_cv_relation(pts, several_gr);
          const auto& c = fit.relation;
          std::printf("refit of C_v(%s) on %d sets: C_v = %.4g (L/D_max) %+.4g fc %+.4g Gr %+.4g  "
                      "(residual sum of squares %.3g)\n",
                      quantity->c_str(), fit.n_points, c.c_LD, c.c_fc, c.c_Gr, c.c0, fit.chi2);
          if (pts.size() == need)
            std::printf("  (as many sets as coefficients: the refit passes through every set and "
                        "its residual says nothing; add sizes or fine contents)\n");
          if (!(c.c_LD < 0))
            std::printf("  the refit C_v does not decrease with L/D_max: no minimum L/D_max\n");
          else
            for (std::size_t i = 0; i < rows.size(); ++i) {
              const double ld = c.min_L_over_D(*cv_adm, rows[i].stats.fc_percent, rows[i].stats.Gr);
              std::printf("  set %zu: refit minimum L/D_max %.3f (%.0f particles)\n", i + 1, ld,
                          rows[i].stats.particles_at(ld));
            }
        } catch (const InputError& e) {
          std::printf("no refit: %s\n", e.what());
        }
      } else {
        std::printf("no refit: %zu sets with a finite C_v, %zu needed (vary L/D_max and fc%s)\n",
                    pts.size(), need, several_gr ? " and Gr" : "");
      }

      if (!out->empty()) {
        h5::AtomicOutput o(*out);
        {
          std::ofstream f(o.temp_path(), std::ios::binary);
          f << csv.str();
          f.close();
          if (!f)
            throw IoError(*out + ": cannot write");
        }
        o.commit();
        std::printf("wrote %s\n", out->c_str());
      }
      std::printf("wall time %.3f s\n", timer.seconds());
      return 0;
    };
  });
}
