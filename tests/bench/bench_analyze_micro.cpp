// Benchmark of the METHODS 4 analysis: a synthetic state of n^3 particles on a
// jittered cubic lattice (fines on a random 30 % of the sites, radius 1/3 of the
// coarse ones), contacts to the +x, +y, +z neighbours and the walls, random
// forces. Times measure::analyze_micro in-process and the analyze-micro tool on a
// state file written from it.
//   build/bench/bench_analyze_micro [--n 47] [--dir /tmp]   (47^3 = 103,823 particles)
#include "core/rng.hpp"
#include "io/analysis_io.hpp"
#include "io/state_io.hpp"
#include "measure/micro.hpp"
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>

using namespace erodem;

int main(int argc, char** argv) {
  CLI::App app("analyze-micro benchmark on a synthetic state");
  int n = 47;
  std::string dir = "/tmp";
  // the tool next to this benchmark: build/bench/.. /bin/analyze-micro
  std::string tool = std::string(argv[0]);
  tool = tool.substr(0, tool.find_last_of('/') + 1) + "../bin/analyze-micro";
  app.add_option("--n", n, "lattice sites per edge (particles = n^3)")->capture_default_str();
  app.add_option("--dir", dir, "directory for the temporary state and analysis files")
      ->capture_default_str();
  app.add_option("--tool", tool, "path of the analyze-micro executable")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const double a = 0.01; // lattice spacing (m)
  Rng rng(1);
  State s;
  s.box.lo = Vec3::Zero();
  s.box.hi = Vec3::Constant(n * a);
  s.box.reference_size = s.box.size();
  s.resize(std::size_t(n) * n * n);
  auto idx = [n](int i, int j, int k) { return (std::size_t(i) * n + j) * n + k; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const std::size_t p = idx(i, j, k);
        s.id[p] = std::int64_t(p);
        s.fraction[p] = rng.uniform() < 0.3 ? fine : coarse;
        s.radius[p] = s.fraction[p] == fine ? 0.15 * a : 0.45 * a;
        s.pos[p] = Vec3((i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a) +
                   0.02 * a * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        const int ijk[3] = {i, j, k};
        for (int ax = 0; ax < 3; ++ax) {
          int q[3] = {i, j, k};
          q[ax] += 1;
          auto f = [&]() { return rng.uniform(0.0, 2.0); };
          if (q[ax] < n)
            s.contacts.push_back(Contact{std::int64_t(p), std::int64_t(idx(q[0], q[1], q[2])), f(),
                                         0.1 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 0)});
          if (ijk[ax] == 0)
            s.contacts.push_back(Contact{std::int64_t(p), wall_code(2 * ax), f(), Vec3::Zero()});
          if (ijk[ax] == n - 1)
            s.contacts.push_back(
                Contact{std::int64_t(p), wall_code(2 * ax + 1), f(), Vec3::Zero()});
        }
      }
  std::printf("synthetic state: %zu particles, %zu contacts\n", s.size(), s.contacts.size());

  using clk = std::chrono::steady_clock;
  auto secs = [](clk::time_point t0) {
    return std::chrono::duration<double>(clk::now() - t0).count();
  };
  auto t0 = clk::now();
  const auto res = measure::analyze_micro(s);
  std::printf("measure::analyze_micro: %.3f s (p = %.4g Pa, N_C^CC = %.3f, skeleton %.1f %%)\n",
              secs(t0), measure::mean_stress(res.stress.total), res.coordination.N_C_CC,
              res.skeleton_stats.skeleton_percent);

  const std::string in = dir + "/bench_am_state.h5", out = dir + "/bench_am_analysis.h5";
  io::StateFile sf;
  sf.kind = "compacted";
  sf.state = s;
  sf.provenance.tool = "bench_analyze_micro";
  io::write_state_file(in, sf);
  const std::string cmd = tool + " " + in + " -o " + out;
  t0 = clk::now();
  const int rc = std::system((cmd + " > /dev/null").c_str());
  std::printf("analyze-micro tool (read + analyse + write): %.3f s, exit %d\n", secs(t0), rc);
  t0 = clk::now();
  const int rc2 = std::system((cmd + " --no-particles > /dev/null").c_str());
  std::printf("analyze-micro tool --no-particles: %.3f s, exit %d\n", secs(t0), rc2);
  std::remove(in.c_str());
  std::remove(out.c_str());
  std::remove((dir + "/bench_am_analysis.summary.json").c_str());
  return rc == 0 && rc2 == 0 ? 0 : 1;
}
