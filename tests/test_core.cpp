// Unit tests of lib/core: the material check (METHODS 1.3), the solid masses (METHODS 5) and
// the RNG's shuffle and weighted draw, each computed in one place.
#include "core/material_check.hpp"
#include "core/rng.hpp"
#include "core/solid_mass.hpp"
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
