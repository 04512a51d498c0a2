// Pore network (METHODS 6): analytic lattices and invariants on random packings.
#include "core/error.hpp"
#include "porenet/network.hpp"
#include "test_porenet_fixtures.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <set>
#include <string>

using namespace erodem;
using namespace erodem::porenet;
using namespace porenet_fixtures;

namespace {
const double R = 0.003;                            // 3 mm spheres
const double r_tet = (std::sqrt(6.0) / 2 - 1) * R; // METHODS 6.4 tetrahedral hole
const double r_oct = (std::sqrt(2.0) - 1) * R;     // octahedral hole / square gap
const double r_tri = (2 / std::sqrt(3.0) - 1) * R; // triangular gap
const double r_cube = (std::sqrt(3.0) - 1) * R;    // simple cubic pore

Options opts(const Packing& p, Criterion c = Criterion::new_technique, double gth = 0.0) {
  Options o;
  o.criterion = c;
  o.gamma_th = gth;
  o.wall_lo = p.lo;
  o.wall_hi = p.hi;
  return o;
}
Network build(const Packing& p, const Options& o) {
  return build_network(p.pos, p.radius, {}, o);
}
} // namespace

TEST_CASE("closed-form tangency: four touching equal spheres", "[porenet]") {
  const Packing p = four_touching(R);
  std::array<Vec3, 4> c{p.pos[0], p.pos[1], p.pos[2], p.pos[3]};
  const TangentBall tb = tangent_ball_4(c, {R, R, R, R});
  REQUIRE(tb.found);
  CHECK(tb.inside);
  CHECK(tb.ball.r == Approx(r_tet).epsilon(1e-12));
  const TangentBall td = tangent_disk_3({c[0], c[1], c[2]}, {R, R, R});
  REQUIRE(td.found);
  CHECK(td.ball.r == Approx(r_tri).epsilon(1e-12));
  // unequal radii: the tangency equations hold exactly
  const std::array<double, 4> rr{R, 0.8 * R, 0.6 * R, 0.7 * R};
  const TangentBall tu = tangent_ball_4(c, rr);
  REQUIRE(tu.found);
  for (int i = 0; i < 4; ++i)
    CHECK((tu.ball.c - c[i]).norm() == Approx(tu.ball.r + rr[i]).epsilon(1e-12));
}

TEST_CASE("sphere inside a tetrahedron: sector, cap correction, full cover", "[porenet]") {
  // apex o at height h = 1 above a large equilateral face centred below it
  const double side = 10.0, h = 1.0;
  const Vec3 o(0, 0, h);
  const Vec3 a(side / std::sqrt(3.0), 0, 0);
  const Vec3 b(-side / (2 * std::sqrt(3.0)), side / 2, 0),
      c(-side / (2 * std::sqrt(3.0)), -side / 2, 0);
  const double omega = solid_angle(o, a, b, c);
  // not reaching the face: Omega R^3 / 3 exactly
  CHECK(sphere_in_tet(o, 0.9, a, b, c) == Approx(omega * 0.729 / 3).epsilon(1e-14));
  // crossing it with the cap's base disk inside the face: sector minus the whole cap
  const double R = 1.2, hc = R - h;
  const double cap = M_PI * hc * hc * (3 * R - hc) / 3;
  // (closed form: the face here is 15 disk radii wide)
  CHECK(sphere_in_tet(o, R, a, b, c) == Approx(omega * R * R * R / 3 - cap).epsilon(1e-12));
  // covering the whole tetrahedron: its volume
  CHECK(sphere_in_tet(o, 20.0, a, b, c) ==
        Approx(std::abs(tet_signed_volume(o, a, b, c))).epsilon(1e-12));
}

TEST_CASE("sphere inside tetrahedra: a cube's fan of faces sums to sphere minus six caps",
          "[porenet]") {
  // a sphere of radius R at the centre of the cube [-s, s]^3, s < R < s sqrt(2): it crosses
  // every face and its six caps do not meet, so the cube holds 4/3 pi R^3 - 6 cap(R - s).
  // Each face is fanned into 4 tetrahedra from an off-centre point: the disk the sphere cuts
  // from the face crosses their edges (the closed form's general case)
  for (const double R : {1.05, 1.3, 1.41}) {
    const double s = 1.0;
    double total = 0;
    for (int ax = 0; ax < 3; ++ax)
      for (int sg = -1; sg <= 1; sg += 2) {
        const int i1 = (ax + 1) % 3, i2 = (ax + 2) % 3;
        const double uv[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        Vec3 q[4];
        for (int m = 0; m < 4; ++m) {
          q[m][ax] = sg * s;
          q[m][i1] = uv[m][0] * s;
          q[m][i2] = uv[m][1] * s;
        }
        const Vec3 p = 0.1 * q[0] + 0.5 * q[1] + 0.25 * q[2] + 0.15 * q[3];
        for (int m = 0; m < 4; ++m)
          total += sphere_in_tet(Vec3::Zero(), R, p, q[m], q[(m + 1) % 4]);
      }
    const double hc = R - s;
    const double exact = 4.0 / 3.0 * M_PI * R * R * R - 6 * M_PI * hc * hc * (3 * R - hc) / 3;
    CHECK(total == Approx(exact).epsilon(1e-12));
  }
}

TEST_CASE("four touching spheres: one pore, four face constrictions", "[porenet]") {
  const Packing p = four_touching(R);
  for (Criterion c : {Criterion::new_technique, Criterion::shire, Criterion::l1}) {
    const Network n = build(p, opts(p, c));
    REQUIRE(n.tri.n_tets() == 1);
    REQUIRE(n.pores.size() == 1);
    CHECK(n.pores[0].radius == Approx(r_tet).epsilon(1e-9));
    // void volume = tetrahedron minus four sectors, Omega = arccos(23/27) (METHODS 6.4)
    const double vt = std::pow(2 * R, 3) / (6 * std::sqrt(2.0));
    CHECK(n.pores[0].void_volume ==
          Approx(vt - 4 * std::acos(23.0 / 27.0) * R * R * R / 3).epsilon(1e-10));
    REQUIRE(n.constrictions.size() == 4);
    for (const auto& k : n.constrictions) {
      CHECK(k.pore_b < 0); // hull faces: boundary constrictions
      CHECK(k.radius == Approx(r_tri).epsilon(1e-9));
      CHECK(k.radius_disk == Approx(r_tri).epsilon(1e-9));
    }
  }
}

TEST_CASE("FCC lattice: octahedra merged back, tetrahedral holes kept", "[porenet]") {
  for (int ncell : {2, 3}) {
    const Packing p = fcc(ncell, R);
    const long nn = ncell;
    for (Criterion c : {Criterion::new_technique, Criterion::shire, Criterion::l1}) {
      if (ncell == 3 && c != Criterion::new_technique)
        continue;
      INFO("cells " << ncell << " criterion " << to_string(c));
      const Network n = build(p, opts(p, c));
      // every cell of the FCC Delaunay decomposition has volume a^3/24
      REQUIRE(static_cast<long>(n.tri.n_tets()) == 24 * nn * nn * nn);
      long tet_holes = 0, oct_full = 0, oct_half = 0, oct_quarter = 0;
      for (const Pore& q : n.pores) {
        if (q.n_tets == 1 && !q.walls) {
          CHECK(q.radius == Approx(r_tet).epsilon(1e-6));
          ++tet_holes;
        } else {
          CHECK(q.radius == Approx(r_oct).epsilon(1e-6));
          if (q.n_tets == 4 && !q.walls)
            ++oct_full;
          else if (q.n_tets == 2 && q.walls)
            ++oct_half;
          else if (q.n_tets == 1 && q.walls)
            ++oct_quarter;
          else
            FAIL("unexpected pore of " << q.n_tets << " tetrahedra");
        }
      }
      // per unit cell 8 tetrahedral holes, 4 octahedral holes (cell centre + 12 edges / 4)
      CHECK(tet_holes == 8 * nn * nn * nn);
      CHECK(oct_full == nn * nn * nn + 3 * nn * (nn - 1) * (nn - 1));
      CHECK(oct_half == 12 * nn * (nn - 1));
      CHECK(oct_quarter == 12 * nn);
      long inner = 0;
      for (const auto& k : n.constrictions) {
        if (k.pore_b < 0) {
          CHECK(k.radius == Approx(r_oct).epsilon(1e-6)); // square gaps on the block faces
          continue;
        }
        ++inner;
        CHECK(k.radius == Approx(r_tri).epsilon(1e-6));
        CHECK(k.radius_disk == Approx(r_tri).epsilon(1e-6));
        CHECK(k.n_faces == 1);
      }
      CHECK(inner == 4 * tet_holes); // each tetrahedral hole opens on 4 octahedra
      // interior pore void volume: tetrahedral hole, exact
      const double vt = std::pow(2 * R, 3) / (6 * std::sqrt(2.0));
      for (const Pore& q : n.pores)
        if (q.n_tets == 1 && !q.walls)
          CHECK(q.void_volume ==
                Approx(vt - 4 * std::acos(23.0 / 27.0) * R * R * R / 3).epsilon(1e-9));
    }
  }
}

TEST_CASE("simple cubic lattice: one pore per cube", "[porenet]") {
  const int nc = 3;
  const Packing p = simple_cubic(nc, R);
  for (Criterion c : {Criterion::new_technique, Criterion::shire, Criterion::l1}) {
    INFO("criterion " << to_string(c));
    const Network n = build(p, opts(p, c));
    REQUIRE(n.pores.size() == static_cast<std::size_t>(nc * nc * nc));
    for (const Pore& q : n.pores) {
      CHECK(q.radius == Approx(r_cube).epsilon(1e-6));
      // cube minus eight octants of spheres (METHODS 6.4 sectors)
      CHECK(q.void_volume == Approx((8 - 4 * M_PI / 3) * R * R * R).epsilon(1e-9));
    }
    long inner = 0, outer = 0;
    for (const auto& k : n.constrictions) {
      CHECK(k.radius == Approx(r_oct).epsilon(1e-6));
      CHECK(k.n_faces == 2); // the square face is two triangles, grouped
      CHECK(k.area == Approx((4 - M_PI) * R * R).epsilon(1e-9));
      (k.pore_b >= 0 ? inner : outer)++;
    }
    CHECK(inner == 3 * nc * nc * (nc - 1));
    CHECK(outer == 6 * nc * nc);
    CHECK(n.csd_number.quantile(0.35) == Approx(2 * r_oct).epsilon(1e-6));
  }
}

namespace {
// pore -> set of particles (vertices of its tetrahedra)
std::vector<std::set<int>> pore_particles(const Network& n) {
  std::vector<std::set<int>> s(n.pores.size());
  for (std::size_t t = 0; t < n.tri.n_tets(); ++t)
    for (int v : n.tri.vert[t])
      s[n.tet_pore[t]].insert(v);
  return s;
}
} // namespace

TEST_CASE("random packing: criteria invariants", "[porenet]") {
  const Packing p = rsa(300, 0.5e-3, 1e-3, 0.012, 7);
  const Network nn = build(p, opts(p));
  const std::size_t nt = nn.tri.n_tets();
  REQUIRE(nt > 1000);
  SECTION("new criterion: the final state violates no rule (METHODS 6.3)") {
    const auto parts = pore_particles(nn);
    const double tol = 1e-6;
    for (const auto& k : nn.constrictions) {
      if (k.pore_b < 0)
        continue;
      const Pore &a = nn.pores[k.pore_a], &b = nn.pores[k.pore_b];
      const double gamma =
          (a.radius + b.radius - (a.centre - b.centre).norm()) / (2 * std::min(a.radius, b.radius));
      CHECK(gamma <= tol); // rule 3 with gamma_th = 0
      for (int pa : {k.pore_a, k.pore_b}) {
        const int pb = pa == k.pore_a ? k.pore_b : k.pore_a;
        const Pore& A = nn.pores[pa];
        for (int v : parts[pb]) {
          if (parts[pa].count(v))
            continue;
          CHECK((A.centre - p.pos[v]).norm() - p.radius[v] >= A.radius * (1 - 1e-5)); // rule 1
        }
      }
    }
    long tets = 0;
    for (const Pore& q : nn.pores)
      tets += q.n_tets;
    CHECK(tets == static_cast<long>(nt));
  }
  SECTION("every inscribed sphere cuts no particle and no wall (constrained optimizer)") {
    for (const Pore& q : nn.pores) {
      for (std::size_t i = 0; i < p.pos.size(); ++i)
        CHECK((q.centre - p.pos[i]).norm() - p.radius[i] >= q.radius * (1 - 1e-5));
      for (int a = 0; a < 3; ++a) {
        CHECK(q.centre[a] - p.lo[a] >= q.radius * (1 - 1e-9));
        CHECK(p.hi[a] - q.centre[a] >= q.radius * (1 - 1e-9));
      }
    }
  }
  SECTION("sphere-definition constriction never exceeds the Reboul disk") {
    for (const auto& k : nn.constrictions)
      CHECK(k.radius <= k.radius_disk * (1 + 1e-9));
  }
  SECTION("Shire: gamma_th = 0.5 merges fewer tetrahedra than gamma_th = 0") {
    const Network s0 = build(p, opts(p, Criterion::shire, 0.0));
    const Network s5 = build(p, opts(p, Criterion::shire, 0.5));
    CHECK(s5.stats.merges_gamma < s0.stats.merges_gamma);
    CHECK(s5.pores.size() > s0.pores.size());
    int big0 = 0, big5 = 0;
    for (const Pore& q : s0.pores)
      big0 = std::max(big0, q.n_tets);
    for (const Pore& q : s5.pores)
      big5 = std::max(big5, q.n_tets);
    CHECK(big5 <= big0);
  }
  SECTION("L1 never merges beyond the host's direct neighbours") {
    const Network l = build(p, opts(p, Criterion::l1));
    REQUIRE(l.tet_group0.size() == nt);
    // adjacency of the L'0 groups
    std::set<std::pair<int, int>> gadj;
    for (std::size_t t = 0; t < nt; ++t)
      for (int u : l.tri.nbr[t])
        if (u >= 0)
          gadj.insert({l.tet_group0[t], l.tet_group0[u]});
    long absorbed = 0;
    for (std::size_t t = 0; t < nt; ++t) {
      const int host = l.tet_group0[l.pores[l.tet_pore[t]].host_tet];
      const int g = l.tet_group0[t];
      if (g != host) {
        ++absorbed;
        CHECK(gadj.count({host, g}) == 1);
      }
    }
    CHECK(absorbed > 0); // the test exercises absorption
  }
  SECTION("reproducible: the same input gives the same network") {
    const Network again = build(p, opts(p));
    REQUIRE(again.pores.size() == nn.pores.size());
    for (std::size_t i = 0; i < nn.pores.size(); ++i) {
      CHECK(again.pores[i].centre == nn.pores[i].centre);
      CHECK(again.pores[i].radius == nn.pores[i].radius);
      CHECK(again.pores[i].n_tets == nn.pores[i].n_tets);
    }
    CHECK(again.tet_pore == nn.tet_pore);
  }
  SECTION("the study's optimizer gives the same octahedral pores on FCC") {
    const Packing f = fcc(2, R);
    Options o = opts(f);
    o.optimizer = Optimizer::study;
    const Network s = build(f, o);
    for (const Pore& q : s.pores)
      CHECK((std::abs(q.radius - r_tet) < 1e-4 * R || std::abs(q.radius - r_oct) < 1e-4 * R));
  }
}

TEST_CASE("flat wall layer: no pore spreads along the wall", "[porenet]") {
  // The convex hull of the centres of a layer on a flat wall is a few large flat facets over
  // sliver tetrahedra whose void spheres are centred between the hull and the wall, in no
  // tetrahedron. METHODS 6.3 rule 2 must not merge them with the hull tetrahedron nearest
  // that centre: it chained the slivers into sheet-shaped pores along the wall (a 70k sample
  // had pores of 1,945 tetrahedra spanning 80 mm of its 85 mm walls). Rules 1-2 only
  // (gamma_th 10 merges nothing by rule 3); the widest pore along the wall over seeds 1-4 was
  // 7.5, 10.6, 11.5, 11.8 mm before and is 7.5, 4.9, 7.2, 6.7 mm (L = 16 mm).
  const double L = 0.016, rmax = 1e-3;
  double sum = 0;
  std::string widths;
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    const Packing p = rsa(450, 0.5e-3, rmax, L, seed, 120);
    const Network nn = build(p, opts(p, Criterion::new_technique, 10.0));
    std::vector<Vec3> lo(nn.pores.size(), Vec3::Constant(1e9)),
        hi(nn.pores.size(), Vec3::Constant(-1e9));
    for (std::size_t t = 0; t < nn.tri.n_tets(); ++t) {
      const auto q = static_cast<std::size_t>(nn.tet_pore[t]);
      lo[q] = lo[q].cwiseMin(nn.tet_ball[t].c);
      hi[q] = hi[q].cwiseMax(nn.tet_ball[t].c);
    }
    double widest = 0;
    for (std::size_t q = 0; q < nn.pores.size(); ++q)
      widest = std::max({widest, hi[q].x() - lo[q].x(), hi[q].y() - lo[q].y()});
    widths += ' '; // not " " + std::string: GCC 12 warns -Wrestrict (a false positive)
    widths += std::to_string(widest);
    sum += widest;
  }
  INFO("widest pore along the wall, seeds 1-4 (m):" << widths);
  CHECK(sum / 4 < 0.45 * L);
}

TEST_CASE("bad input: clear errors", "[porenet]") {
  Packing p = four_touching(R);
  SECTION("fewer than 4 particles") {
    p.pos.pop_back();
    p.radius.pop_back();
    CHECK_THROWS_AS(build(p, opts(p)), InputError);
  }
  SECTION("coplanar") {
    for (auto& x : p.pos)
      x.z() = 0;
    p.pos[3] = Vec3(5 * R, 5 * R, 0);
    CHECK_THROWS_AS(build(p, opts(p)), InputError);
  }
  SECTION("overlapping duplicates") {
    p.pos.push_back(p.pos[2]);
    p.radius.push_back(R);
    CHECK_THROWS_AS(build(p, opts(p)), InputError);
  }
  SECTION("mask leaves fewer than 4") {
    CHECK_THROWS_AS(build_network(p.pos, p.radius, {1, 1, 1, 0}, opts(p)), InputError);
  }
}
