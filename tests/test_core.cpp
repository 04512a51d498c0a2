// Unit tests of lib/core: the material check (METHODS 1.3) and the solid masses (METHODS 5),
// each computed in one place.
#include "core/material_check.hpp"
#include "core/solid_mass.hpp"
#include "core/sphere.hpp"
#include <catch2/catch.hpp>
#include <cmath>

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
