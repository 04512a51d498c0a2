// DEM benchmark (README "Performance"): a dense gap-graded fc = 30 % mixture of ~10,000 spheres in
// the shear-stage step loop (friction 35 deg, axis 1 strain-controlled, axes 2 and 3
// servo-controlled at 100 kPa, damping 0.3, fixed dt), cost in microseconds per
// particle-step on 1 and 2 threads (median of repeats). Also writes the same packing
// and scene for YADE (pipeline/bench/run_bench.sh runs it and prints the ratio).
#include "core/spatial_order.hpp"
#include "dem/simulation.hpp"
#include "io/json.hpp"
#include "io/state_io.hpp"
#include "measure/coordination.hpp"
#include "sample/generate.hpp"
#include "stage/compaction.hpp"
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numeric>
#include <random>
#include <sys/resource.h>

using namespace erodem;

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

State make_packing(std::int64_t n_total, std::uint64_t seed, bool random_order) {
  sample::GenerateOptions go;
  go.sizing.n_total = n_total;
  go.seed = seed;
  go.material.damping = 0.3;
  go.radius_factor = 0.9; // a short radius expansion is enough for a benchmark packing
  sample::GenerateReport rep;
  const sample::Psd psd = sample::binary_psd(0.3, 3.0, 1e-3, 2.0, 2.0);
  State s = sample::generate_cloud(psd, go, rep); // in Morton order (sample::spatial_order)
  if (random_order) { // the order before spatial_order existed: to measure what it buys
    std::vector<std::size_t> perm(s.size());
    std::iota(perm.begin(), perm.end(), std::size_t{0});
    std::mt19937_64 g(seed);
    std::shuffle(perm.begin(), perm.end(), g);
    State o = s;
    for (std::size_t j = 0; j < perm.size(); ++j) {
      o.id[j] = std::int64_t(j);
      o.radius[j] = s.radius[perm[j]];
      o.pos[j] = s.pos[perm[j]];
      o.fraction[j] = s.fraction[perm[j]];
    }
    s = o;
  }
  std::fprintf(stderr, "packing: N_c %lld N_f %lld, compacting (phi_c 0, then 35 deg)...\n",
               (long long)rep.n_coarse, (long long)rep.n_fine);
  std::vector<double> rt = s.radius;
  for (double& r : rt)
    r /= go.radius_factor;
  // compact's own options (the servo walls' quasi-static cap included): without the cap the
  // walls closed the cloud at I ~ 1e-2 and pinched fines past the overlap limit (seed 1
  // at 2,000 particles stopped in the preparation; make stability lists seeds 1-20)
  dem::Simulation sim(s, dem::Options{});
  stage::CompactionParams p;
  p.phi_c_deg = 0.0; // dense
  p.growth_steps = 5000;
  p.max_steps = 200000; // per phase; dense enough for timing, equilibrium not needed
  p.criteria.unbalanced_tol = 0.02;
  p.criteria.stress_tol = 0.02;
  stage::CompactionProgress prog;
  const double t0 = now();
  const auto r = stage::compact_isotropic(
      sim, s.radius, rt, p, prog,
      [&](const dem::Simulation& q, const stage::CompactionProgress& pr) {
        if (pr.total_steps % 5000 == 0)
          std::fprintf(stderr, "  step %lld phase %d p %.4g unbalanced %.3g\n",
                       (long long)pr.total_steps, pr.phase, q.wall_stress().sum() / 3,
                       q.unbalanced_force_ratio());
      });
  std::fprintf(stderr, "packing: %lld steps, converged %d, %.1f s\n", (long long)r.steps,
               int(r.converged), now() - t0);
  return sim.state();
}
/// K^3 mirror images of a state (tile i along an axis: mirrored when i is odd), with the
/// velocities, spins and contact forces of the images (a reflection of axis a flips the a
/// component of a polar vector and the other two of the spin); wall contacts are dropped and
/// pairs across a mirror plane start without history
State mirror_tiles(const State& s, int k) {
  State o;
  o.material = s.material;
  o.box = s.box;
  const Vec3 lo = s.box.lo, len = s.box.size();
  o.box.hi = lo + double(k) * len;
  o.box.reference_size = o.box.size();
  const std::int64_t n = std::int64_t(s.size());
  for (int ix = 0; ix < k; ++ix)
    for (int iy = 0; iy < k; ++iy)
      for (int iz = 0; iz < k; ++iz) {
        const int t[3] = {ix, iy, iz};
        Vec3 flip, spin; // the sign of a polar vector's and of the spin's components
        for (int a = 0; a < 3; ++a)
          flip[a] = t[a] % 2 ? -1.0 : 1.0;
        for (int a = 0; a < 3; ++a)
          spin[a] = flip[(a + 1) % 3] * flip[(a + 2) % 3];
        const std::int64_t off = std::int64_t(o.id.size());
        for (std::int64_t i = 0; i < n; ++i) {
          Vec3 x;
          for (int a = 0; a < 3; ++a) {
            const double u = s.pos[i][a] - lo[a];
            x[a] = lo[a] + t[a] * len[a] + (t[a] % 2 ? len[a] - u : u);
          }
          o.id.push_back(off + i);
          o.pos.push_back(x);
          o.radius.push_back(s.radius[i]);
          o.vel.push_back(s.vel[i].cwiseProduct(flip));
          o.angvel.push_back(s.angvel[i].cwiseProduct(spin));
          o.fraction.push_back(s.fraction[i]);
        }
        for (const Contact& c : s.contacts)
          if (c.b >= 0)
            o.contacts.push_back(Contact{c.a + off, c.b + off, c.fn, c.ft.cwiseProduct(flip)});
      }
  return o;
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"DEM benchmark: shear-stage step loop on a dense gap-graded packing"};
  std::int64_t n_total = 10000, steps = 400, warm = 200;
  int repeats = 5;
  std::vector<int> threads{1, 2};
  std::string dir = "build/bench/dem";
  std::uint64_t seed = 1;
  double skin = dem::Options{}.skin;
  app.add_option("--skin", skin, "Verlet skin, fraction of the smallest radius (the largest)")
      ->capture_default_str();
  double skin_min = dem::Options{}.skin_min;
  app.add_option("--skin-min", skin_min,
                 "smallest Verlet skin (dem::Options::skin_min; >= --skin: fixed)")
      ->capture_default_str();
  app.add_option("--particles", n_total, "particle budget of the packing")->capture_default_str();
  app.add_option("--steps", steps, "steps per timed repeat")->capture_default_str();
  app.add_option("--warmup", warm, "untimed steps before timing")->capture_default_str();
  app.add_option("--repeats", repeats, "timed repeats (median reported)")->capture_default_str();
  app.add_option("--threads", threads, "thread counts to time")->capture_default_str();
  app.add_option("--dir", dir, "directory for the cached packing and the YADE scene")
      ->capture_default_str();
  app.add_option("--seed", seed, "packing seed")->capture_default_str();
  std::string state_path;
  app.add_option("--state", state_path,
                 "time this state (a compacted file of the pipeline: generate + compact) "
                 "instead of the built-in packing")
      ->check(CLI::ExistingFile);
  int tile = 1;
  app.add_option("--tile", tile,
                 "replicate the scene K x K x K by mirror images (large packings from a compacted "
                 "one; not in equilibrium: a wall contact becomes a pair with twice its force)")
      ->check(CLI::Range(1, 20))
      ->capture_default_str();
  double strain_rate = 0.01;
  app.add_option("--strain-rate", strain_rate,
                 "axial strain rate of the timed shear (1/s; the peers' scenes use it too): the "
                 "validate campaign shears at 0.5, which moves the particles enough to rebuild "
                 "the Verlet list every few hundred steps")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  bool random_order = false;
  app.add_flag("--random-order", random_order,
               "shuffle the particles' storage order (generate writes them in Morton order)");
  bool morton = false;
  auto* random_flag = app.get_option("--random-order");
  app.add_flag("--morton", morton,
               "put a --state in Morton order first (core::spatial_order, ids kept: what compact "
               "writes since 2026-12-18; a state compacted before is in its cloud's order)")
      ->excludes(random_flag);
  std::vector<std::string> kernel_names{"automatic"};
  app.add_option("--kernel", kernel_names,
                 "pair-pass kernels to time, alternating repeat by repeat on the same scene "
                 "(automatic, scalar, avx2, avx512; every kernel gives the same bits; "
                 "-fused, -separate: the SIMD passes' layout, dem::Layout, else automatic); "
                 "the first one's figures go to erodem.txt")
      ->check(
          CLI::IsMember({"automatic", "scalar", "avx2", "avx512", "automatic-fused", "avx2-fused",
                         "avx512-fused", "automatic-separate", "avx2-separate", "avx512-separate"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  std::vector<dem::Kernel> kernels;
  std::vector<dem::Layout> layouts;
  for (std::string k : kernel_names) {
    layouts.push_back(dem::Layout::automatic);
    for (const auto& [suffix, l] :
         {std::pair{"-fused", dem::Layout::fused}, std::pair{"-separate", dem::Layout::separate}})
      if (k.ends_with(suffix)) {
        layouts.back() = l;
        k.resize(k.size() - std::string(suffix).size());
      }
    kernels.push_back(k == "scalar"   ? dem::Kernel::scalar
                      : k == "avx2"   ? dem::Kernel::avx2
                      : k == "avx512" ? dem::Kernel::avx512
                                      : dem::Kernel::automatic);
  }
  auto layout_tag = [&](std::size_t q) {
    return layouts[q] == dem::Layout::fused      ? "-fused"
           : layouts[q] == dem::Layout::separate ? "-separate"
                                                 : "";
  };
  std::filesystem::create_directories(dir);
  const std::string cache = dir + "/packing_" + std::to_string(n_total) + "_" +
                            std::to_string(seed) + (random_order ? "_random" : "_morton") + ".h5";
  State s;
  if (!state_path.empty()) {
    s = io::read_state_file(state_path).state;
  } else if (std::filesystem::exists(cache)) {
    s = io::read_state_file(cache).state;
  } else {
    s = make_packing(n_total, seed, random_order);
    io::StateFile f;
    f.kind = "compacted";
    f.state = s;
    f.provenance.tool = "bench_dem";
    io::write_state_file(cache, f);
  }
  if (morton)
    spatial_order(s, false);
  if (tile > 1)
    s = mirror_tiles(s, tile);
  // the shear-stage scene
  s.material.friction_deg = 35.0;
  s.material.damping = 0.3;
  s.box.control = {AxisControl::strain, AxisControl::stress, AxisControl::stress};
  s.box.strain_rate = Vec3(strain_rate, 0, 0);
  s.box.stress_target = Vec3(0, 100e3, 100e3);
  s.box.reference_size = s.box.size();
  const std::size_t n = s.size();
  double dt = 0.0;
  {
    // one probe: the time step, and what the scene is (a compacted sample has several
    // contacts per coarse grain)
    const dem::Simulation probe(s);
    dt = probe.dt();
    const measure::Coordination co = measure::coordination(probe.state());
    std::printf("scene: unbalanced force ratio %.3g at the start\n",
                probe.unbalanced_force_ratio());
    std::printf("scene: %zu particles (%lld coarse), %.3f contacts per particle, Z_mech %.3f, "
                "rattlers %.1f %%, friction 35 deg, damping 0.3, fixed dt %.6g s\n",
                n, (long long)co.N_C, double(co.n_CC + co.n_CF + co.n_FF) / double(n), co.Z_mech,
                100.0 * double(co.n_rattlers) / double(n), dt);
  }
  // YADE: the same packing and scene
  {
    std::ofstream t(dir + "/packing.txt");
    t.precision(17);
    for (std::size_t i = 0; i < n; ++i)
      t << s.pos[i].x() << " " << s.pos[i].y() << " " << s.pos[i].z() << " " << s.radius[i] << "\n";
    io::Json p = io::Json::object();
    p["young"] = s.material.kn_over_d;
    p["poisson"] = s.material.kt_over_kn;
    p["density"] = s.material.density;
    p["friction_deg"] = 35;
    p["damping"] = 0.3;
    p["dt"] = dt;
    p["strain_rate"] = strain_rate;
    p["stress"] = 100000.0;
    p["lo"] = {s.box.lo.x(), s.box.lo.y(), s.box.lo.z()};
    p["hi"] = {s.box.hi.x(), s.box.hi.y(), s.box.hi.z()};
    p["steps"] = steps;
    p["warmup"] = warm;
    p["repeats"] = repeats;
    p["particles"] = n;
    std::ofstream(dir + "/scene.json") << io::dump_json(p) << "\n";
  }
  std::vector<double> medians, cpus;
  for (int t : threads) {
    dem::Options o;
    o.threads = t;
    o.fixed_dt = dt;
    o.skin = skin;
    o.skin_min = skin_min;
    // one simulation per kernel, timed in turn (repeat r of each kernel, then r + 1): the
    // machine's load falls on all of them alike
    std::vector<std::unique_ptr<dem::Simulation>> sims;
    for (std::size_t q = 0; q < kernels.size(); ++q) {
      o.kernel = kernels[q];
      o.layout = layouts[q];
      sims.push_back(std::make_unique<dem::Simulation>(s, o));
      sims.back()->step(warm);
    }
    const std::size_t nk = kernels.size();
    std::vector<std::vector<double>> us(nk), cpu(nk);
    std::vector<std::int64_t> rb0(nk);
    for (std::size_t q = 0; q < nk; ++q)
      rb0[q] = sims[q]->rebuilds();
    for (int r = 0; r < repeats; ++r)
      for (std::size_t q = 0; q < nk; ++q) {
        const double t0 = now();
        const std::clock_t c0 = std::clock();
        sims[q]->step(steps);
        us[q].push_back((now() - t0) / (double(steps) * double(n)) * 1e6);
        cpu[q].push_back(double(std::clock() - c0) / CLOCKS_PER_SEC / (double(steps) * double(n)) *
                         1e6);
      }
    std::vector<double> med(nk);
    for (std::size_t q = 0; q < nk; ++q) {
      const dem::Simulation& sim = *sims[q];
      std::sort(us[q].begin(), us[q].end());
      std::sort(cpu[q].begin(), cpu[q].end());
      med[q] = us[q][us[q].size() / 2];
      if (q == 0) {
        medians.push_back(med[q]);
        cpus.push_back(cpu[q][cpu[q].size() / 2]);
      }
      const std::string kn = std::string(dem::kernel_name(sim.kernel())) + layout_tag(q);
      const std::string tag = nk > 1 ? " kernel " + kn : "";
      std::printf("erodem threads %d%s: %.4f us per particle-step wall (median of %d x %lld "
                  "steps; min %.4f max %.4f); process CPU %.4f us; %lld Verlet rebuilds; %zu "
                  "contacts, %zu Verlet pairs (skin %.3f r_min); kernel %s\n",
                  t, tag.c_str(), med[q], repeats, (long long)steps, us[q].front(), us[q].back(),
                  cpu[q][cpu[q].size() / 2], (long long)(sim.rebuilds() - rb0[q]),
                  sim.contact_count(), sim.pair_count(), sim.skin(), kn.c_str());
      struct rusage ru {};
      getrusage(RUSAGE_SELF, &ru);
      std::printf("erodem threads %d%s memory: the simulation's arrays %.0f bytes per particle "
                  "(%.1f MB), process peak %.1f MB\n",
                  t, tag.c_str(), double(sim.memory_bytes()) / double(n),
                  double(sim.memory_bytes()) / 1e6, double(ru.ru_maxrss) / 1024.0);
      const Vec3 sw = sim.wall_stress();
      std::printf("erodem threads %d%s after timing: wall stresses %.1f %.1f %.1f kPa, "
                  "unbalanced %.3g, box %.5f %.5f %.5f m\n",
                  t, tag.c_str(), sw[0] / 1e3, sw[1] / 1e3, sw[2] / 1e3,
                  sim.unbalanced_force_ratio(), sim.box().size()[0], sim.box().size()[1],
                  sim.box().size()[2]);
    }
    for (std::size_t q = 1; q < nk; ++q) {
      const bool same = sims[q]->state().pos == sims[0]->state().pos;
      std::printf("erodem threads %d: kernel %s%s / kernel %s%s (wall medians): %.3fx; "
                  "positions %s\n",
                  t, dem::kernel_name(sims[0]->kernel()), layout_tag(0),
                  dem::kernel_name(sims[q]->kernel()), layout_tag(q), med[0] / med[q],
                  same ? "bit-identical" : "DIFFER");
    }
  }
  for (std::size_t k = 1; k < medians.size(); ++k)
    std::printf("erodem speed-up %d -> %d threads (wall): %.3fx\n", threads[0], threads[k],
                medians[0] / medians[k]);
  std::FILE* f = std::fopen((dir + "/erodem.txt").c_str(), "w");
  for (std::size_t k = 0; k < medians.size(); ++k)
    std::fprintf(f, "%d %.6f %.6f\n", threads[k], medians[k], cpus[k]);
  std::fclose(f);
  return 0;
}
