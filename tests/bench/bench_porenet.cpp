// Pore-network benchmark (METHODS 6; run by hand from build/bench/): full pore network of a
// gap-graded "GG" sample (METHODS 1.2: 0.7-10 mm, ~20 % fines) with the new criterion,
// gamma_th = 0, one thread unless --threads.
// The packing: random sequential addition at full radii, largest first, of the GG
// PSD (sample::generate_cloud with radius_factor 1 at the densest initial porosity
// RSA reaches), i.e. a plausible loose random packing, not a compacted one.
// Usage: bench_porenet [--n 25000] [--seed 1] [--criterion new] [--threads 1]
//                      [--compare-optimizers]
#include "porenet/network.hpp"
#include "sample/generate.hpp"
#include "sample/psd.hpp"
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <omp.h>

using namespace erodem;

int main(int argc, char** argv) {
  CLI::App app{"pore-network benchmark on an RSA packing of the GG PSD"};
  std::int64_t n = 25000;
  std::uint64_t seed = 1;
  std::string crit = "new", psd_path = std::string(ERODEM_SOURCE_DIR) + "/pipeline/psd/GG.txt";
  double porosity = 0.55, gamma_th = 0.0;
  bool compare = false;
  int threads = 1;
  app.add_option("--n", n, "total number of particles")->capture_default_str();
  app.add_option("--seed", seed, "RNG seed")->capture_default_str();
  app.add_option("--criterion", crit, "new | shire | l1")->capture_default_str();
  app.add_option("--gamma-th", gamma_th, "gamma_th (-)")->capture_default_str();
  app.add_option("--porosity", porosity, "initial porosity of the RSA box")->capture_default_str();
  app.add_option("--psd", psd_path, "PSD table")->capture_default_str();
  app.add_option("--threads", threads, "OpenMP threads of build_network")->capture_default_str();
  app.add_flag("--compare-optimizers", compare, "also run --optimizer study and compare");
  CLI11_PARSE(app, argc, argv);
  omp_set_num_threads(std::max(1, threads));
  std::setvbuf(stdout, nullptr, _IOLBF, 0);

  auto t0 = std::chrono::steady_clock::now();
  const sample::Psd psd = sample::read_psd_table(psd_path, 2e-3);
  sample::GenerateOptions go;
  go.sizing.n_total = n;
  go.radius_factor = 1.0;
  go.initial_porosity = porosity;
  go.seed = seed;
  go.max_attempts = 200000;
  sample::GenerateReport rep;
  const State s = sample::generate_cloud(psd, go, rep);
  double vs = 0;
  for (double r : s.radius)
    vs += 4.0 / 3.0 * M_PI * r * r * r;
  const double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("packing: %zu particles (%lld coarse, %lld fine), box %.4f m, porosity %.3f, "
              "built in %.1f s\n",
              s.size(), (long long)rep.n_coarse, (long long)rep.n_fine, s.box.size().x(),
              1 - vs / s.box.volume(), gen_s);

  porenet::Options o;
  o.criterion = porenet::parse_criterion(crit);
  o.gamma_th = gamma_th;
  o.wall_lo = s.box.lo;
  o.wall_hi = s.box.hi;
  o.threads = std::max(1, threads);
  const porenet::Network net = porenet::build_network(s.pos, s.radius, {}, o);
  const auto& t = net.time;
  const auto& st = net.stats;
  int big = 0;
  for (const auto& p : net.pores)
    big = std::max(big, p.n_tets);
  std::printf("threads %d, criterion %s gamma_th %g: %ld tets -> %zu pores (largest %d tets), %zu "
              "constrictions\n",
              o.threads, crit.c_str(), gamma_th, st.tets, net.pores.size(), big,
              net.constrictions.size());
  std::printf("timings (s): triangulation %.3f  inscribed %.3f  merging %.3f  pores %.3f  "
              "constrictions %.3f  distributions %.3f  TOTAL %.3f\n",
              t.triangulation, t.inscribed, t.merging, t.pores, t.constrictions, t.distributions,
              t.total);
  std::printf("closed form %ld, rejected %ld; merges primary %ld gamma %ld rounds %ld; fast path "
              "%ld; NLopt calls %ld (evals %ld, failures %ld); plane NLopt %ld; centre outside "
              "%ld; overlap tets %ld\n",
              st.closed_form, st.closed_form_rejected, st.merges_primary, st.merges_gamma,
              st.merge_rounds, st.fast_path, st.solver.calls, st.solver.evaluations,
              st.solver.failures, st.plane_solver.calls, st.centre_outside, st.overlap_tets);
  std::printf("solver max constraints %ld max evals %ld; plane solver calls %ld evals %ld max "
              "constraints %ld max evals %ld\n",
              st.solver.max_constraints, st.solver.max_evaluations, st.plane_solver.calls,
              st.plane_solver.evaluations, st.plane_solver.max_constraints,
              st.plane_solver.max_evaluations);
  std::printf("PSD(number) D50 %.3f mm; CSD D_c35 %.3f mm D_c50 %.3f mm\n",
              1e3 * net.psd_number.quantile(0.5), 1e3 * net.csd_number.quantile(0.35),
              1e3 * net.csd_number.quantile(0.5));
  if (compare) {
    o.optimizer = porenet::Optimizer::study;
    const porenet::Network ns = porenet::build_network(s.pos, s.radius, {}, o);
    int bigs = 0;
    for (const auto& p : ns.pores)
      bigs = std::max(bigs, p.n_tets);
    std::printf("optimizer study: %zu pores (largest %d), merging %.3f s, total %.3f s, PSD D50 "
                "%.3f mm (constrained %.3f mm)\n",
                ns.pores.size(), bigs, ns.time.merging, ns.time.total,
                1e3 * ns.psd_number.quantile(0.5), 1e3 * net.psd_number.quantile(0.5));
  }
  return 0;
}
