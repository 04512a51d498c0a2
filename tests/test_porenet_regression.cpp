// Pore-network regression (METHODS 6, issue 12 item 5): the network of a fixed gap-graded
// packing keeps its counts and d50, and is the same for 1 and 2 threads.
#include "porenet/network.hpp"
#include "sample/generate.hpp"
#include "sample/psd.hpp"
#include <catch2/catch.hpp>

using namespace erodem;
using namespace erodem::porenet;

namespace {
// bench_porenet's packing at 2,000 particles: random sequential addition of the GG PSD
// (METHODS 1.2) at full radii, seed 1
State gg_packing() {
  const sample::Psd psd =
      sample::read_psd_table(std::string(ERODEM_SOURCE_DIR) + "/pipeline/psd/GG.txt", 2e-3);
  sample::GenerateOptions go;
  go.sizing.n_total = 2000;
  go.radius_factor = 1.0;
  go.initial_porosity = 0.55;
  go.seed = 1;
  go.max_attempts = 200000;
  sample::GenerateReport rep;
  return sample::generate_cloud(psd, go, rep);
}

Network build(const State& s, int threads, Optimizer which = Optimizer::constrained) {
  Options o;
  o.wall_lo = s.box.lo;
  o.wall_hi = s.box.hi;
  o.threads = threads;
  o.optimizer = which;
  return build_network(s.pos, s.radius, {}, o);
}
} // namespace

TEST_CASE("pore-network regression: the solver before (slsqp) keeps the network before",
          "[porenet]") {
  const State s = gg_packing();
  REQUIRE(s.size() == 1881); // n_total 2000: what RSA places
  const Network a = build(s, 1, Optimizer::slsqp);
  // the values of the code before issue 12 (commit 959b76f, bench_porenet --n 2000: the
  // same counts, solver calls and evaluations, d50 to the last printed digit)
  CHECK(a.stats.tets == 10999);
  CHECK(a.pores.size() == 1564);
  CHECK(a.constrictions.size() == 5285);
  CHECK(a.stats.solver.calls == 13662);
  CHECK(a.stats.solver.evaluations == 85114);
  CHECK(a.stats.plane_solver.calls == 7733);
  CHECK(a.stats.fast_path == 8493);
  CHECK(a.psd_number.quantile(0.5) == Approx(1.2245043407773035e-3).epsilon(1e-12));
  CHECK(a.csd_number.quantile(0.5) == Approx(0.87552837964032548e-3).epsilon(1e-12));
}

TEST_CASE("pore-network regression: gap-graded packing, counts, d50, 1 and 2 threads",
          "[porenet]") {
  const State s = gg_packing();
  REQUIRE(s.size() == 1881);
  const Network a = build(s, 1);
  // the exact maximal-ball solver (ball_slp.hpp, issue 12). Against SLSQP above: 3 more
  // pores of 1,564 and one more constriction; d50 of pores +0.056 %, of constrictions
  // +0.28 %. SLSQP stops at xtol 1e-6 below the maximum (8 % of the fallback balls of a
  // 25k state were 1e-6 to 1e-4 smaller than the exact ones), and the merging rules
  // compare radii and overlaps, so pores near a threshold change; SLSQP's own change from
  // --tol 1e-6 to 1e-8 moves the 25k state's d50 by as much (README "Pore network").
  // Since 2026-12-18 a climb trapped inside a solid restarts from the tetrahedron's (the
  // sub-domain's) own spheres' centroid and from its bounds' centre before SLSQP: before,
  // 5 tetrahedra of this packing kept a ball of radius 0 (SLSQP from the seed found none),
  // now none; one more constriction (5,286 -> 5,287), 3 more plane solves, the constrictions'
  // d50 -0.0018 %, the pores' unchanged; 392 fewer solves (13,502 -> 13,110: the trapped
  // ones no longer loop in feasible_max_ball), 278 -> 5 failures
  CHECK(a.stats.tets == 10999);
  CHECK(a.pores.size() == 1567);
  CHECK(a.constrictions.size() == 5287);
  CHECK(a.stats.solver.calls == 13110);
  CHECK(a.stats.solver.evaluations == 47885);
  CHECK(a.stats.solver.failures == 5);
  CHECK(a.stats.plane_solver.calls == 7790);
  CHECK(a.stats.fast_path == 8619);
  CHECK(a.psd_number.quantile(0.5) == Approx(1.22518504486488e-3).epsilon(1e-12));
  CHECK(a.csd_number.quantile(0.5) == Approx(0.87793303695978e-3).epsilon(1e-12));
  // the spheres of this packing do not overlap (RSA): every tetrahedron keeps void, and its
  // maximal ball a radius > 0
  long zero_balls = 0;
  for (const auto& b : a.tet_ball)
    zero_balls += !(b.r > 0.0);
  CHECK(zero_balls == 0);
  CHECK(a.stats.zero_radius_tets == zero_balls); // the count the file's /summary reports
  CHECK(a.stats.zero_radius_pores == 0);

  const Network b = build(s, 2);
  REQUIRE(b.pores.size() == a.pores.size());
  REQUIRE(b.constrictions.size() == a.constrictions.size());
  CHECK(b.tet_pore == a.tet_pore);
  CHECK(b.face_radius == a.face_radius);
  long differ = 0;
  for (std::size_t t = 0; t < a.tet_ball.size(); ++t)
    differ += a.tet_ball[t].c != b.tet_ball[t].c || a.tet_ball[t].r != b.tet_ball[t].r;
  for (std::size_t i = 0; i < a.pores.size(); ++i) {
    const Pore &p = a.pores[i], &q = b.pores[i];
    differ += p.centre != q.centre || p.radius != q.radius || p.void_volume != q.void_volume ||
              p.volume != q.volume || p.n_tets != q.n_tets || p.walls != q.walls ||
              p.host_tet != q.host_tet;
  }
  for (std::size_t i = 0; i < a.constrictions.size(); ++i) {
    const Constriction &p = a.constrictions[i], &q = b.constrictions[i];
    differ += p.pore_a != q.pore_a || p.pore_b != q.pore_b || p.centre != q.centre ||
              p.radius != q.radius || p.radius_disk != q.radius_disk || p.area != q.area ||
              p.n_faces != q.n_faces;
  }
  CHECK(differ == 0);
  CHECK(b.stats.solver.calls == a.stats.solver.calls);
  CHECK(b.stats.solver.evaluations == a.stats.solver.evaluations);
  CHECK(b.stats.plane_solver.calls == a.stats.plane_solver.calls);
  CHECK(b.stats.closed_form == a.stats.closed_form);
  CHECK(b.stats.overlap_tets == a.stats.overlap_tets);
  CHECK(b.stats.zero_radius_tets == a.stats.zero_radius_tets);
  CHECK(b.psd_volume.cum == a.psd_volume.cum);
  CHECK(b.csd_number.size == a.csd_number.size);
}
