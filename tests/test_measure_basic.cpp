// Unit tests of lib/measure: void ratios, contact geometry, wall stress,
// coordination numbers, strong/weak contacts and the skeleton (METHODS 2.3, 3.4, 4).
#include "core/error.hpp"
#include "measure/contact_geometry.hpp"
#include "measure/coordination.hpp"
#include "measure/skeleton.hpp"
#include "measure/void_ratio.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace erodem;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {
constexpr double pi = 3.14159265358979323846;

int add(State& s, Vec3 x, double r, Fraction f) {
  const std::size_t i = s.size();
  s.resize(i + 1);
  s.id[i] = static_cast<std::int64_t>(i);
  s.pos[i] = x;
  s.radius[i] = r;
  s.fraction[i] = f;
  return static_cast<int>(i);
}
void touch(State& s, std::int64_t a, std::int64_t b, double fn, Vec3 ft = Vec3::Zero()) {
  s.contacts.push_back(Contact{a, b, fn, ft});
}
State unit_box(Vec3 hi = Vec3(1, 1, 1)) {
  State s;
  s.box.lo = Vec3::Zero();
  s.box.hi = hi;
  s.box.reference_size = hi;
  return s;
}
} // namespace

TEST_CASE("void ratios of a hand-built box (METHODS 3.4)", "[measure]") {
  State s = unit_box(Vec3(1.0, 2.0, 0.5)); // V = 1 m3
  add(s, Vec3(0.3, 0.3, 0.25), 0.2, coarse);
  add(s, Vec3(0.7, 0.7, 0.25), 0.1, fine);
  add(s, Vec3(0.7, 1.5, 0.25), 0.1, fine);
  const auto r = measure::void_ratios(s);
  const double vc = 4.0 / 3.0 * pi * 0.008, vf = 2.0 * 4.0 / 3.0 * pi * 0.001;
  const double vs = vc + vf, fc = vf / vs, e = (1.0 - vs) / vs;
  const double tol = 1e-13;
  CHECK_THAT(r.V, WithinRel(1.0, tol));
  CHECK_THAT(r.V_s, WithinRel(vs, tol));
  CHECK_THAT(r.mass, WithinRel(2600.0 * vs, tol));
  CHECK_THAT(r.mass_fine, WithinRel(2600.0 * vf, tol));
  CHECK_THAT(r.mass_coarse, WithinRel(2600.0 * vc, tol));
  CHECK_THAT(r.fc, WithinRel(0.2, tol)); // 2 * 0.001 / (0.008 + 0.002)
  CHECK_THAT(r.fc, WithinRel(fc, tol));
  CHECK_THAT(r.e, WithinRel(e, tol));
  CHECK_THAT(r.n, WithinRel(1.0 - vs, tol));
  CHECK_THAT(r.e_c, WithinRel((e + 0.2) / 0.8, tol));
  CHECK_THAT(r.e_f, WithinRel(e / 0.2, tol));
  // e_c expressed as (V - V_s^C)/V_s^C: the same identity
  CHECK_THAT(r.e_c, WithinRel((1.0 - vc) / vc, 1e-12));

  SECTION("fc = 0: e_f undefined") {
    State c = unit_box();
    add(c, Vec3(0.5, 0.5, 0.5), 0.2, coarse);
    const auto q = measure::void_ratios(c);
    CHECK(q.fc == 0.0);
    CHECK(std::isnan(q.e_f));
    CHECK_THAT(q.e_c, WithinRel(q.e, tol));
  }
  SECTION("fc = 1: e_c undefined") {
    State f = unit_box();
    add(f, Vec3(0.5, 0.5, 0.5), 0.1, fine);
    const auto q = measure::void_ratios(f);
    CHECK(q.fc == 1.0);
    CHECK(std::isnan(q.e_c));
    CHECK_THAT(q.e_f, WithinRel(q.e, tol));
  }
  SECTION("no particle: NaN, no crash") {
    const auto q = measure::void_ratios(unit_box());
    CHECK(std::isnan(q.fc));
    CHECK(std::isnan(q.e));
  }
}

TEST_CASE("contact geometry follows the state.hpp conventions", "[measure]") {
  State s = unit_box();
  // two spheres along (1,2,2)/3, distance 0.27, radii 0.1 + 0.2: overlap 0.03
  const Vec3 u = Vec3(1, 2, 2) / 3.0;
  add(s, Vec3(0.3, 0.3, 0.3), 0.1, fine);
  add(s, Vec3(0.3, 0.3, 0.3) + 0.27 * u, 0.2, coarse);
  touch(s, 0, 1, 5.0, Vec3(0.0, 1.0, -1.0));
  touch(s, 1, wall_code(5), 2.0); // upper z wall (z = 1)
  touch(s, 0, wall_code(0), 1.0); // lower x wall (x = 0)
  const auto g = measure::contact_geometry(s);
  REQUIRE(g.size() == 3);
  const double tol = 1e-14;
  CHECK((g.normal[0] - u).norm() < tol);
  CHECK((g.branch[0] - 0.27 * u).norm() < tol);
  CHECK((g.point[0] - (s.pos[0] + (0.1 - 0.015) * u)).norm() < tol);
  CHECK((g.force[0] - (-5.0 * u + Vec3(0.0, 1.0, -1.0))).norm() < tol);
  CHECK(g.category[0] == measure::Category::cf);
  // wall 5 = axis z, upper side: outward normal +z, point on the face z = 1
  CHECK((g.normal[1] - Vec3(0, 0, 1)).norm() == 0.0);
  CHECK((g.point[1] - Vec3(s.pos[1].x(), s.pos[1].y(), 1.0)).norm() < tol);
  CHECK((g.branch[1] - Vec3(0, 0, 1.0 - s.pos[1].z())).norm() < tol);
  CHECK((g.force[1] - Vec3(0, 0, -2.0)).norm() < tol); // the wall pushes the particle down
  CHECK(g.category[1] == measure::Category::wall);
  CHECK((g.normal[2] - Vec3(-1, 0, 0)).norm() == 0.0);
  CHECK((g.branch[2] - Vec3(-0.3, 0, 0)).norm() < tol);
  CHECK((g.force[2] - Vec3(1.0, 0, 0)).norm() < tol);

  SECTION("bad contacts are input errors") {
    State b = s;
    b.contacts.push_back(Contact{0, 7, 1.0, Vec3::Zero()});
    CHECK_THROWS_AS(measure::contact_geometry(b), InputError);
    b.contacts.back() = Contact{0, wall_code(6), 1.0, Vec3::Zero()};
    CHECK_THROWS_AS(measure::contact_geometry(b), InputError);
    b.contacts.back() = Contact{1, 1, 1.0, Vec3::Zero()};
    CHECK_THROWS_AS(measure::contact_geometry(b), InputError);
    b.contacts.back() = Contact{-1, 1, 1.0, Vec3::Zero()};
    CHECK_THROWS_AS(measure::coordination(b), InputError);
  }
}

TEST_CASE("wall stress of a hand-built configuration (METHODS 2.3)", "[measure]") {
  State s = unit_box(Vec3(2.0, 3.0, 4.0)); // wall areas: x 12, y 8, z 6 m2
  add(s, Vec3(1, 1.5, 2), 0.5, coarse);
  add(s, Vec3(0.1, 1, 1), 0.2, fine);
  touch(s, 0, wall_code(0), 7.0);
  touch(s, 1, wall_code(0), 5.0);
  touch(s, 0, wall_code(1), 12.0); // x walls: 24 N / (2 * 12)
  touch(s, 0, wall_code(2), 4.0);
  touch(s, 0, wall_code(3), 4.0); // y walls: 8 N / (2 * 8)
  touch(s, 0, wall_code(5), 3.0); // z walls: 3 N / (2 * 6)
  touch(s, 0, 1, 100.0);          // particle contacts do not enter
  const Vec3 sig = measure::wall_stress(s);
  CHECK_THAT(sig[0], WithinRel(1.0, 1e-15));
  CHECK_THAT(sig[1], WithinRel(0.5, 1e-15));
  CHECK_THAT(sig[2], WithinRel(0.25, 1e-15));
  CHECK_THAT(measure::mean_stress(sig), WithinRel(1.75 / 3.0, 1e-15));
  CHECK_THAT(measure::deviator_stress(sig), WithinRel(1.0 - 0.375, 1e-15));
}

TEST_CASE("coordination numbers of a hand-built configuration (METHODS 4)", "[measure]") {
  State s = unit_box();
  const int c0 = add(s, Vec3(0.2, 0.5, 0.5), 0.1, coarse);
  const int c1 = add(s, Vec3(0.4, 0.5, 0.5), 0.1, coarse);
  const int f2 = add(s, Vec3(0.3, 0.6, 0.5), 0.02, fine);
  const int f3 = add(s, Vec3(0.3, 0.7, 0.5), 0.02, fine);
  const int f4 = add(s, Vec3(0.9, 0.9, 0.9), 0.02, fine);
  (void)f4;
  touch(s, c0, c1, 1.0);
  touch(s, f2, c0, 1.0);
  touch(s, c1, f2, 1.0);
  touch(s, f2, f3, 1.0);
  touch(s, f3, wall_code(3), 1.0);
  const auto z = measure::coordination(s);
  CHECK(z.N == 5);
  CHECK(z.N_C == 2);
  CHECK(z.N_F == 3);
  CHECK(z.n_CC == 1);
  CHECK(z.n_CF == 2);
  CHECK(z.n_FF == 1);
  CHECK(z.n_wall == 1);
  CHECK(z.N_C_CC == 1.0);       // 2 * 1 / 2
  CHECK(z.N_C_CF_study == 2.0); // 2 * 2 / 2
  CHECK(z.N_C_CF == 1.0);       // 2 / 2
  CHECK_THAT(z.N_F_FC, WithinRel(2.0 / 3.0, 1e-15));
  CHECK_THAT(z.N_F_FF, WithinRel(2.0 / 3.0, 1e-15));
  CHECK_THAT(z.Z, WithinRel(8.0 / 5.0, 1e-15));
  // z = (2, 2, 3, 1, 0): non-rattlers 2, 2, 3
  CHECK_THAT(z.Z_mech, WithinRel(7.0 / 3.0, 1e-15));
  CHECK(z.n_rattlers == 2);
  SECTION("no fines: fine numbers undefined") {
    State c = unit_box();
    add(c, Vec3(0.5, 0.5, 0.5), 0.1, coarse);
    const auto q = measure::coordination(c);
    CHECK(std::isnan(q.N_F_FF));
    CHECK(q.N_C_CC == 0.0);
    CHECK(std::isnan(q.Z_mech));
  }
}

TEST_CASE("strong/weak contacts and skeleton of a hand-built chain (METHODS 4)", "[measure]") {
  // A chain wall - 0 - 1 - 2 - 3 - wall carrying 3 N, a side branch 1 - 4 - 5
  // carrying 0.5 N and a floating fine 6. Particle-particle mean: (3*3 + 2*0.5)/5 = 2 N.
  State s = unit_box(Vec3(0.8, 1, 1));
  for (int i = 0; i < 4; ++i)
    add(s, Vec3(0.1 + 0.2 * i, 0.5, 0.5), 0.1, coarse);
  add(s, Vec3(0.3, 0.65, 0.5), 0.05, fine);
  add(s, Vec3(0.3, 0.75, 0.5), 0.05, fine);
  add(s, Vec3(0.6, 0.9, 0.9), 0.05, fine);
  touch(s, 0, wall_code(0), 3.0);
  touch(s, 0, 1, 3.0);
  touch(s, 1, 2, 3.0);
  touch(s, 3, 2, 3.0);
  touch(s, 3, wall_code(1), 3.0);
  touch(s, 1, 4, 0.5);
  touch(s, 5, 4, 0.5);
  CHECK_THAT(measure::mean_normal_force(s), WithinRel(2.0, 1e-15));
  const auto strong = measure::strong_contacts(s);
  CHECK(strong == std::vector<std::uint8_t>{1, 1, 1, 1, 1, 0, 0});

  const auto k = measure::classify_skeleton(s);
  CHECK_THAT(k.fn_mean, WithinRel(2.0, 1e-15));
  CHECK(k.n_contacts == std::vector<std::int32_t>{2, 3, 2, 2, 2, 1, 0});
  CHECK(k.n_strong == std::vector<std::int32_t>{2, 2, 2, 2, 0, 0, 0});
  CHECK(k.in_skeleton == std::vector<std::uint8_t>{1, 1, 1, 1, 0, 0, 0});
  CHECK(k.loose == std::vector<std::uint8_t>{0, 0, 0, 0, 1, 1, 1});
  CHECK(k.floating == std::vector<std::uint8_t>{0, 0, 0, 0, 0, 0, 1});

  SECTION("wall contacts not counted: the chain ends become loose") {
    const auto w = measure::classify_skeleton(s, {false});
    CHECK(w.n_contacts == std::vector<std::int32_t>{1, 3, 2, 1, 2, 1, 0});
    CHECK(w.n_strong == std::vector<std::int32_t>{1, 2, 2, 1, 0, 0, 0});
    CHECK(w.in_skeleton == std::vector<std::uint8_t>{0, 1, 1, 0, 0, 0, 0});
  }
  SECTION("a force equal to the mean is weak (strict inequality)") {
    State e = s;
    e.contacts[5].fn = 2.375; // pp forces 3,3,3,2.375,0.5 -> mean 2.375 (exact in binary)
    REQUIRE(measure::mean_normal_force(e) == 2.375);
    const auto w = measure::strong_contacts(e);
    CHECK(w[5] == 0);
    e.contacts.assign({Contact{0, 1, 1.0, Vec3::Zero()}, Contact{1, 2, 1.0, Vec3::Zero()}});
    CHECK(measure::strong_contacts(e) == std::vector<std::uint8_t>{0, 0});
  }
}
