// Unit tests of lib/core: the material check (METHODS 1.3), the solid masses (METHODS 5), the
// RNG's shuffle and weighted draw, each computed in one place, and the Morton order of a state.
#include "core/material_check.hpp"
#include "core/rng.hpp"
#include "core/solid_mass.hpp"
#include "core/spatial_order.hpp"
#include "core/sphere.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using namespace erodem;

TEST_CASE("material_problem names the first parameter out of range and passes the defaults",
          "[core]") {
  CHECK(material_problem(Material{}).empty());
  auto with = [](auto edit) {
    Material m;
    edit(m);
    return material_problem(m);
  };
  CHECK(with([](Material& m) { m.density = 0; }) == "solid density must be > 0");
  CHECK(with([](Material& m) { m.kn_over_d = -1; }) == "k_n/D must be > 0");
  CHECK(with([](Material& m) { m.kt_over_kn = -0.1; }) == "k_t/k_n must be >= 0");
  CHECK(with([](Material& m) { m.friction_deg = 90; }) == "friction angle must be in [0, 90) deg");
  CHECK(with([](Material& m) { m.damping = 1; }) == "damping must be in [0, 1)");
  CHECK(with([](Material& m) { m.dt_safety = 1.5; }) ==
        "time-step safety factor must be in (0, 1]");
  CHECK(with([](Material& m) { m.dt_safety = std::nan(""); }) ==
        "time-step safety factor must be in (0, 1]");
  // the edges of the ranges
  CHECK(with([](Material& m) {
          m.kt_over_kn = 0;
          m.friction_deg = 0;
          m.damping = 0;
          m.dt_safety = 1;
        }).empty());
}

TEST_CASE("original_solid_mass: the recorded one or else the current solid mass", "[core]") {
  State s;
  s.resize(3);
  s.radius = {1e-3, 2e-3, 3e-3};
  s.material.density = 2000;
  const double m = sphere_mass(1e-3, 2000) + sphere_mass(2e-3, 2000) + sphere_mass(3e-3, 2000);
  CHECK(solid_mass(s) == m); // the DEM's masses, summed in index order
  CHECK(original_solid_mass(s) == m);
  s.original_solid_mass = 1.0;
  CHECK(original_solid_mass(s) == 1.0);
  CHECK(solid_mass(s) == m);
}

TEST_CASE("Rng shuffle is the Fisher-Yates shuffle of before draw for draw", "[core]") {
  for (std::uint64_t seed : {1u, 7u, 12345u})
    for (std::size_t n : {0u, 1u, 2u, 3u, 10u, 257u}) {
      std::vector<std::size_t> v(n), w(n);
      for (std::size_t i = 0; i < n; ++i)
        v[i] = w[i] = 3 * i + 1;
      Rng a(seed), b(seed);
      a.shuffle(v);
      for (std::size_t i = w.size(); i > 1; --i) // the loop the helper replaced
        std::swap(w[i - 1], w[b.index(i)]);
      CHECK(v == w);
      CHECK(a.uniform() == b.uniform()); // as many draws
    }
}

TEST_CASE("Rng discrete draws as the weighted loops of before", "[core]") {
  const std::vector<double> w = {0.5, 0.0, 2.0, 1e-9, 3.0};
  Rng a(99), b(99);
  std::vector<int> count(w.size(), 0);
  for (int t = 0; t < 20000; ++t) {
    const std::size_t k = a.discrete(w);
    // the loop it replaced: u = uniform() * sum, first k with u - w[0..k] < 0, else the last
    double total = 0;
    for (double x : w)
      total += x;
    double u = b.uniform() * total;
    std::size_t ref = w.size() - 1;
    for (std::size_t j = 0; j < w.size(); ++j) {
      u -= w[j];
      if (u < 0) {
        ref = j;
        break;
      }
    }
    REQUIRE(k == ref);
    ++count[k];
  }
  CHECK(count[1] == 0); // zero weight: never drawn
  CHECK(count[4] == Approx(20000 * 3.0 / 5.5).epsilon(0.05));
  CHECK(Rng(3).discrete(std::vector<double>{1.0}) == 0);
}

TEST_CASE("spatial_order: Morton order, each particle keeps its data and its contacts", "[core]") {
  // six particles on the box's diagonal in descending order: the Morton order reverses them
  State s;
  s.resize(6);
  s.box.lo = Vec3::Zero();
  s.box.hi = Vec3(1, 1, 1);
  for (std::size_t i = 0; i < 6; ++i) {
    const double t = 0.05 + 0.15 * double(5 - i);
    s.id[i] = std::int64_t(10 + i);
    s.radius[i] = 0.01 * double(i + 1);
    s.pos[i] = Vec3(t, t, t);
    s.vel[i] = Vec3(double(i), 0, 0);
    s.angvel[i] = Vec3(0, double(i), 0);
    s.fraction[i] = std::uint8_t(i % 2);
  }
  // pairs (the tangential force is the one on a), and a wall contact
  s.contacts = {Contact{0, 1, 1.0, Vec3(1, 2, 3)}, Contact{2, 5, 2.0, Vec3(0, 1, 0)},
                Contact{3, -2, 3.0, Vec3::Zero()}, Contact{1, 4, 4.0, Vec3(0, 0, 5)}};
  const State before = s;
  spatial_order(s, false);
  CHECK(s.id == std::vector<std::int64_t>{15, 14, 13, 12, 11, 10});
  for (std::size_t j = 0; j < 6; ++j) {
    const std::size_t i = std::size_t(s.id[j] - 10);
    CHECK(s.radius[j] == before.radius[i]);
    CHECK(s.pos[j] == before.pos[i]);
    CHECK(s.vel[j] == before.vel[i]);
    CHECK(s.angvel[j] == before.angvel[i]);
    CHECK(s.fraction[j] == before.fraction[i]);
  }
  // old index i is new 5 - i: (0, 1) -> (5, 4) swapped, ft on the new a (old b) is -ft;
  // (2, 5) -> (3, 0) swapped; wall of 3 -> wall of 2; (1, 4) -> (4, 1) swapped. Listed by a,
  // its pairs by b, then its walls.
  REQUIRE(s.contacts.size() == 4);
  auto same = [](const Contact& c, std::int64_t a, std::int64_t b, double fn, const Vec3& ft) {
    return c.a == a && c.b == b && c.fn == fn && c.ft == ft;
  };
  CHECK(same(s.contacts[0], 0, 3, 2.0, Vec3(0, -1, 0)));
  CHECK(same(s.contacts[1], 1, 4, 4.0, Vec3(0, 0, -5)));
  CHECK(same(s.contacts[2], 2, -2, 3.0, Vec3::Zero()));
  CHECK(same(s.contacts[3], 4, 5, 1.0, Vec3(-1, -2, -3)));
  // a new cloud: ids 0..N-1 in the new order
  State g = before;
  spatial_order(g, true);
  CHECK(g.id == std::vector<std::int64_t>{0, 1, 2, 3, 4, 5});
  CHECK(g.pos == s.pos);
}

TEST_CASE("spatial_order: the Z order of a 2 x 2 x 2 grid and the DEM's contact list", "[core]") {
  // cell code x + 2 y + 4 z (x the lowest bit of the Morton key); input i sits in cell code[i]
  const int code[8] = {5, 2, 7, 0, 3, 6, 1, 4};
  State s;
  s.resize(8);
  s.box.lo = Vec3::Zero();
  s.box.hi = Vec3(2, 2, 2);
  for (std::size_t i = 0; i < 8; ++i) {
    const int c = code[i];
    s.id[i] = std::int64_t(100 + i);
    s.radius[i] = 0.1;
    s.pos[i] = Vec3(0.5 + (c & 1), 0.5 + ((c >> 1) & 1), 0.5 + ((c >> 2) & 1));
  }
  // unsorted: pairs that swap and that do not, two pairs and two walls of one particle
  s.contacts = {Contact{0, 3, 1.0, Vec3(1, 0, 0)}, Contact{3, -4, 2.0, Vec3::Zero()},
                Contact{7, 2, 3.0, Vec3(0, 1, 0)}, Contact{3, 1, 4.0, Vec3(0, 0, 1)},
                Contact{3, -1, 5.0, Vec3::Zero()}, Contact{3, 6, 6.0, Vec3(1, 1, 0)}};
  spatial_order(s, false);
  for (std::size_t j = 0; j < 8; ++j) // new index j holds the input of code j
    CHECK(code[s.id[j] - 100] == int(j));
  // input 3 (code 0) is new 0: its pairs by partner (6 -> 1, 1 -> 2, 0 -> 5, that one swapped),
  // then its walls in their order; then (7, 2) -> (4, 7), not swapped
  REQUIRE(s.contacts.size() == 6);
  const std::int64_t a[6] = {0, 0, 0, 0, 0, 4}, b[6] = {1, 2, 5, -4, -1, 7};
  const double fn[6] = {6.0, 4.0, 1.0, 2.0, 5.0, 3.0};
  const Vec3 ft[6] = {Vec3(1, 1, 0), Vec3(0, 0, 1), Vec3(-1, 0, 0),
                      Vec3::Zero(),  Vec3::Zero(),  Vec3(0, 1, 0)};
  for (std::size_t k = 0; k < 6; ++k) {
    INFO("contact " << k);
    CHECK(s.contacts[k].a == a[k]);
    CHECK(s.contacts[k].b == b[k]);
    CHECK(s.contacts[k].fn == fn[k]);
    CHECK(s.contacts[k].ft == ft[k]);
  }
}
