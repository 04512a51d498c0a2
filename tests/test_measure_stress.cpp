// Homogenised stress, internal moments and fraction stresses (METHODS 4):
// exact identities on a random, unbalanced configuration and analytic answers
// on a cubic lattice in equilibrium.
#include "core/error.hpp"
#include "core/rng.hpp"
#include "lattice_fixture.hpp"
#include "measure/micro.hpp"
#include "stage/compaction.hpp"
#include "test_dem_util.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace erodem;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

double maxabs(const Mat3& m) {
  return m.cwiseAbs().maxCoeff();
}

/// N particles at random in a box, random radii and fractions, random contacts
/// (pairs and walls) with random normal and tangential forces: no equilibrium,
/// so only the exact identities hold.
State random_state(std::uint64_t seed, int n = 60, int m = 300) {
  Rng rng(seed);
  State s;
  s.box.lo = Vec3(-0.01, 0.0, 0.02);
  s.box.hi = Vec3(0.05, 0.04, 0.09);
  s.box.reference_size = s.box.size();
  s.resize(n);
  for (int i = 0; i < n; ++i) {
    s.id[i] = 100 + i;
    s.fraction[i] = rng.uniform() < 0.4 ? fine : coarse;
    s.radius[i] = s.fraction[i] == fine ? rng.uniform(5e-4, 1e-3) : rng.uniform(3e-3, 6e-3);
    for (int k = 0; k < 3; ++k)
      s.pos[i][k] = rng.uniform(s.box.lo[k], s.box.hi[k]);
  }
  for (int k = 0; k < m; ++k) {
    Contact c;
    c.a = static_cast<std::int64_t>(rng.index(n));
    if (rng.uniform() < 0.2) {
      c.b = wall_code(static_cast<int>(rng.index(6)));
    } else {
      do
        c.b = static_cast<std::int64_t>(rng.index(n));
      while (c.b == c.a);
      c.ft = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    }
    c.fn = rng.uniform(0.0, 10.0);
    s.contacts.push_back(c);
  }
  return s;
}

/// the cubic lattice of tests/lattice_fixture.hpp: every contact along axis i carries f[i];
/// the centre one is fine.
State lattice(double R, Vec3 f) {
  return test::cubic_lattice(R, f);
}

} // namespace

TEST_CASE("homogenised stress identities on an unbalanced random state", "[measure]") {
  const State s = random_state(12345);
  const auto g = measure::contact_geometry(s);
  const auto h = measure::homogenised_stress(s, g);
  const double scale = maxabs(h.total);
  REQUIRE(scale > 0.0);
  const double tol = 1e-12 * scale; // round-off over ~300 terms
  // sigma = sigma^CC + sigma^CF + sigma^FF + sigma^wall, each part against a reference
  // computed here from the raw state: sigma = -(1/V) sum F_a (x) l (METHODS 4), F_a =
  // -fn n + ft, l = x_b - x_a (wall: centre -> its projection on the face)
  {
    Mat3 ref[4] = {Mat3::Zero(), Mat3::Zero(), Mat3::Zero(), Mat3::Zero()};
    for (const Contact& c : s.contacts) {
      const Vec3 xa = s.pos[std::size_t(c.a)];
      Vec3 l, n;
      int cat;
      if (c.b >= 0) {
        l = s.pos[std::size_t(c.b)] - xa;
        n = l.normalized();
        const bool fa = s.fraction[std::size_t(c.a)] == fine,
                   fb = s.fraction[std::size_t(c.b)] == fine;
        cat = fa && fb ? 2 : (fa || fb ? 1 : 0);
      } else {
        const int w = wall_of_code(c.b), ax = w / 2;
        const double face = w % 2 ? s.box.hi[ax] : s.box.lo[ax];
        l = Vec3::Zero();
        l[ax] = face - xa[ax];
        n = Vec3::Zero();
        n[ax] = w % 2 ? 1.0 : -1.0;
        cat = 3;
      }
      ref[cat] -= (-c.fn * n + c.ft) * l.transpose() / s.box.volume();
    }
    CHECK(maxabs(h.cc - ref[0]) <= tol);
    CHECK(maxabs(h.cf - ref[1]) <= tol);
    CHECK(maxabs(h.ff - ref[2]) <= tol);
    CHECK(maxabs(h.wall - ref[3]) <= tol);
  }
  CHECK(maxabs(h.total - (h.cc + h.cf + h.ff + h.wall)) <= tol);
  CHECK(maxabs(h.interior() + h.wall - h.total) <= tol);
  // every category is populated, so the identity is not trivially 0 = 0
  CHECK(maxabs(h.cc) > 0.0);
  CHECK(maxabs(h.cf) > 0.0);
  CHECK(maxabs(h.ff) > 0.0);
  CHECK(maxabs(h.wall) > 0.0);

  // sum over particles of M^p = V sigma
  const auto im = measure::internal_moments(s, g);
  Mat3 sum = Mat3::Zero();
  for (const Mat3& M : im.M)
    sum += M;
  const double V = s.box.volume();
  CHECK(maxabs(sum - V * h.total) <= tol * V);
  for (std::size_t p = 0; p < s.size(); ++p)
    CHECK(im.m[p] == im.M[p].trace());

  // particle stress = M^p / V_s^p
  const auto ps = measure::particle_stress(s, im);
  CHECK(maxabs(ps[7] * measure::sphere_volume(s.radius[7]) - im.M[7]) <= 1e-14 * maxabs(im.M[7]));

  // sigma = phi_F sigma^F + phi_C sigma^C (dry sample) = hat sigma^F + hat sigma^C
  const auto fr = measure::fraction_stresses(s, im);
  const auto vr = measure::void_ratios(s);
  CHECK_THAT(fr.phi_F, WithinRel(vr.V_s_fine / V, 1e-14));
  CHECK_THAT(fr.phi_C, WithinRel(vr.V_s_coarse / V, 1e-14));
  CHECK(maxabs(fr.phi_F * fr.intrinsic_F + fr.phi_C * fr.intrinsic_C - h.total) <= tol);
  CHECK(maxabs(fr.partial_F + fr.partial_C - h.total) <= tol);
  CHECK(maxabs(fr.partial_F - fr.phi_F * fr.intrinsic_F) <= tol);
  CHECK_THAT(fr.alpha,
             WithinRel(measure::mean_stress(fr.partial_F) / measure::mean_stress(h.total), 1e-12));

  // skeleton + loose and strong + weak partitions
  const auto sk = measure::classify_skeleton(s);
  const auto st = measure::skeleton_stats(s, sk, im);
  CHECK(maxabs(st.sigma_skeleton + st.sigma_loose - h.total) <= tol);
  const auto nw = measure::force_networks(s, g);
  CHECK(maxabs(nw.sigma_strong + nw.sigma_weak - h.interior()) <= tol);
  CHECK_THAT(nw.p_share_strong + nw.p_share_weak, WithinAbs(1.0, 1e-12));
}

TEST_CASE("cubic lattice in equilibrium: homogenised = wall stress, analytic values", "[measure]") {
  const double R = 0.004;
  const Vec3 f(6.0, 3.0, 2.0); // N per contact along x, y, z
  const State s = lattice(R, f);
  const auto a = measure::analyze_micro(s);
  // METHODS 2.3: 9 rows of f_i on a wall of area (6R)^2 -> f_i / (4 R^2)
  for (int i = 0; i < 3; ++i) {
    CHECK_THAT(a.wall_stress[i], WithinRel(f[i] / (4 * R * R), 1e-14));
    CHECK_THAT(a.stress.total(i, i), WithinRel(a.wall_stress[i], 1e-12));
  }
  CHECK(maxabs(a.stress.total - a.stress.total.diagonal().asDiagonal().toDenseMatrix()) <=
        1e-12 * maxabs(a.stress.total));
  CHECK(a.homogenised_vs_wall_mismatch < 1e-12);
  // interior: each axis has 9 rows x 2 contacts of branch 2R -> 36 f R / (216 R^3);
  // walls: 9 rows x 2 contacts of branch R -> 18 f R / (216 R^3)
  for (int i = 0; i < 3; ++i) {
    CHECK_THAT(a.stress.interior()(i, i), WithinRel(36 * f[i] / (216 * R * R), 1e-12));
    CHECK_THAT(a.stress.wall(i, i), WithinRel(18 * f[i] / (216 * R * R), 1e-12));
  }
  // the centre (fine) particle carries 1/27 of the mean stress: alpha = 1/27
  CHECK_THAT(a.fractions.alpha, WithinRel(1.0 / 27.0, 1e-12));
  CHECK_THAT(a.moments.m[13], WithinRel(2 * R * (f[0] + f[1] + f[2]), 1e-12));
  // its particle stress is the lattice stress
  CHECK_THAT(a.particle_stress[13](0, 0),
             WithinRel(2 * R * f[0] / measure::sphere_volume(R), 1e-12));
  // mechanical check of coordination on the lattice: 54 pp contacts, 6 of them C-F
  CHECK(a.coordination.n_CC == 48);
  CHECK(a.coordination.n_CF == 6);
  CHECK(a.coordination.n_wall == 54);
  CHECK_THAT(a.coordination.Z, WithinRel(108.0 / 27.0, 1e-15));
  // fabric: 18 contacts of length 2R along each axis -> isotropic
  CHECK_THAT(a.fabric.total.H(0, 0), WithinRel(36 * R, 1e-14));
  CHECK(a.fabric.H_d() < 1e-12);
  // p, q of the homogenised stress (METHODS 2.3)
  const double p = (f[0] + f[1] + f[2]) / (12 * R * R),
               q = (f[0] - 0.5 * (f[1] + f[2])) / (4 * R * R);
  CHECK_THAT(measure::mean_stress(a.stress.total), WithinRel(p, 1e-12));
  CHECK_THAT(measure::deviator_stress(a.stress.total), WithinRel(q, 1e-12));
}

TEST_CASE("analyze_micro refuses a state without contacts", "[measure]") {
  State s = lattice(0.004, Vec3(1, 1, 1));
  s.contacts.clear();
  CHECK_THROWS_AS(measure::analyze_micro(s), InputError);
}

// A real DEM equilibrium (lib/dem): a small gap-graded cloud compacted
// isotropically to 100 kPa. The state exported by the DEM is analysed here with
// the conventions of state.hpp; METHODS 4: homogenised and wall stress agree
// within ~1 % at equilibrium.
TEST_CASE("DEM equilibrium: homogenised stress = wall stress within 1 %", "[measure][dem]") {
  State s = test::random_cloud(5, 0.8e-3, 1.2e-3, 3.0e-3, 11, 0.3, 0.4e-3);
  s.material.friction_deg = 20;
  dem::Simulation sim(s);
  REQUIRE(test::compact_small(sim).converged);
  const State st = sim.state();
  REQUIRE(!st.contacts.empty());
  const auto a = measure::analyze_micro(st);
  for (int i = 0; i < 3; ++i) {
    CHECK_THAT(a.wall_stress[i], WithinRel(100e3, 0.01));
    CHECK_THAT(a.stress.total(i, i), WithinRel(a.wall_stress[i], 0.01));
  }
  CHECK(a.homogenised_vs_wall_mismatch < 0.01);
  // the measure wall stress is the DEM's (METHODS 2.3, the same definition)
  CHECK(maxabs(Mat3(a.wall_stress.asDiagonal()) - Mat3(sim.wall_stress().asDiagonal())) <=
        1e-9 * 100e3);
  // equilibrium: the off-diagonal part is small against p
  const double pm = measure::mean_stress(a.stress.total);
  CHECK(maxabs(a.stress.total - a.stress.total.transpose()) < 0.02 * pm);
  // exact identities still hold on a real packing
  Mat3 sum = Mat3::Zero();
  for (const Mat3& M : a.moments.M)
    sum += M;
  CHECK(maxabs(sum - a.voids.V * a.stress.total) <= 1e-10 * a.voids.V * pm);
  CHECK(maxabs(a.fractions.partial_F + a.fractions.partial_C - a.stress.total) <= 1e-10 * pm);
  CHECK(a.fractions.alpha > 0.0);
  CHECK(a.fractions.alpha < 1.0);
  CHECK(a.coordination.Z_mech >= 2.0);
}

TEST_CASE("the homogenised vs wall stress mismatch: the one definition (METHODS 7)",
          "[measure][stress]") {
  // max_i |sigma_ii - s_i| / |p_wall|: the diagonal only, the worst axis, not the mean
  Mat3 sigma = Mat3::Zero();
  sigma.diagonal() << 110.0, 95.0, 100.0;
  sigma(0, 1) = 50.0; // off-diagonal entries do not count
  const Vec3 s(100.0, 100.0, 100.0);
  CHECK(measure::homogenised_vs_wall_mismatch(sigma, s) == 0.1); // 10 / 100
  // the p-based measure |p_h - p_wall| / p_wall would be 5/3/100: the per-axis one is larger
  CHECK(measure::homogenised_vs_wall_mismatch(sigma, s) > std::abs(sigma.trace() / 3 - 100) / 100);
  // tension: divided by |p_wall|
  CHECK(measure::homogenised_vs_wall_mismatch(-sigma, -s) == 0.1);
  CHECK(measure::homogenised_vs_wall_mismatch(sigma, Vec3(100.0, 125.0, 75.0)) == 0.3); // 30/100
  CHECK(std::isnan(measure::homogenised_vs_wall_mismatch(sigma, Vec3(1.0, -1.0, 0.0))));
  CHECK(measure::homogenised_vs_wall_mismatch(Mat3::Identity() * 7.0, Vec3::Constant(7.0)) == 0.0);
}
