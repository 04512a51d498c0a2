// Unit tests of lib/erosion/select: mass accounting, reproducibility, ordering rules.
#include "erosion/select.hpp"
#include "measure/skeleton.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <set>

using namespace erodem;
using namespace erodem::erosion;

namespace {
/// A column of 3 coarse spheres (loaded chain, walls at both ends) plus fines: fines 0..3
/// float, fine 4 touches one coarse weakly, fines 5,6 sit in the chain (two strong contacts).
State chain_state() {
  State s;
  const int n = 3 + 7;
  s.resize(n);
  s.box.lo = Vec3::Zero();
  s.box.hi = Vec3(0.1, 0.1, 0.1);
  for (int i = 0; i < n; ++i) {
    s.id[i] = 100 + i;
    s.fraction[i] = i < 3 ? coarse : fine;
    s.radius[i] = i < 3 ? 5e-3 : 1e-3;
    s.pos[i] = Vec3(0.01 + 0.008 * i, 0.05, 0.05);
  }
  // chain: wall0 - c0 - f5 - c1 - f6 - c2 - wall1, strong forces 10 N; weak c0-f4 0.1 N
  auto add = [&](std::int64_t a, std::int64_t b, double fn) {
    s.contacts.push_back({a, b, fn, Vec3::Zero()});
  };
  add(0, wall_code(0), 10);
  add(0, 3 + 5, 10);
  add(3 + 5, 1, 10);
  add(1, 3 + 6, 10);
  add(3 + 6, 2, 10);
  add(2, wall_code(1), 10);
  add(0, 3 + 4, 0.1);
  return s;
}
std::set<std::int64_t> ids(const State& s, const Selection& sel) {
  std::set<std::int64_t> r;
  for (auto i : sel.indices)
    r.insert(s.id[i]);
  return r;
}
} // namespace

TEST_CASE("removed mass reaches the target within one particle", "[erosion]") {
  State s = chain_state();
  const double m1 = particle_mass(s, 3);
  Rng rng(3);
  for (double k : {0.5, 1.0, 2.2, 3.9}) {
    Selection sel = select_random(s, k * m1, rng);
    CHECK(sel.mass >= k * m1);
    CHECK(sel.mass < k * m1 + m1 * (1 + 1e-12));
    for (auto i : sel.indices)
      CHECK(s.fraction[i] == fine);
  }
  // more than all the fines: everything fine is taken, mass < target
  Selection all = select_random(s, 100 * m1, rng);
  CHECK(all.indices.size() == 7);
  CHECK(all.mass == Approx(fine_mass(s)));
}

TEST_CASE("same seed gives the same removed ids and another seed differs", "[erosion]") {
  State s = chain_state();
  const double t = 3 * particle_mass(s, 3);
  Rng a(7), b(7), c(8);
  auto sa = ids(s, select_random(s, t, a)), sb = ids(s, select_random(s, t, b));
  CHECK(sa == sb);
  bool differs = false;
  for (int k = 0; k < 5 && !differs; ++k)
    differs = ids(s, select_random(s, t, c)) != sa;
  CHECK(differs);
}

TEST_CASE("force-chain removal takes floating fines first, then by contact count, skeleton last",
          "[erosion]") {
  State s = chain_state();
  auto k = measure::classify_skeleton(s);
  REQUIRE(k.in_skeleton[3 + 5] == 1);
  REQUIRE(k.in_skeleton[3 + 6] == 1);
  REQUIRE(k.n_contacts[3 + 4] == 1);
  const double m1 = particle_mass(s, 3);
  Rng rng(1);
  Selection four = select_forcechain(s, 4 * m1 - 1e-12 * m1, rng);
  CHECK(ids(s, four) == std::set<std::int64_t>{103, 104, 105, 106}); // the 4 floating fines
  CHECK(four.n_floating == 4);
  CHECK(four.mass_from_skeleton == 0);
  Selection five = select_forcechain(s, 5 * m1 - 1e-12 * m1, rng);
  CHECK(ids(s, five).count(107) == 1); // the 1-contact loose fine comes next
  Selection six = select_forcechain(s, 6 * m1 - 1e-12 * m1, rng);
  CHECK(six.mass_from_skeleton == Approx(m1)); // the rest from the skeleton
}

TEST_CASE("moment removal takes the smallest internal moment first", "[erosion]") {
  State s = chain_state();
  const double m1 = particle_mass(s, 3);
  Selection sel = select_moment(s, 5 * m1 - 1e-12 * m1);
  // floating fines (m = 0) and the weakly loaded fine: the chain fines carry larger moments
  CHECK(ids(s, sel) == std::set<std::int64_t>{103, 104, 105, 106, 107});
}

TEST_CASE("remove_particles drops particles and their contacts and re-indexes", "[erosion]") {
  State s = chain_state();
  remove_particles(s, {3 + 5, 3 + 4});
  CHECK(s.size() == 8);
  CHECK(std::find(s.id.begin(), s.id.end(), 108) == s.id.end());
  CHECK(s.contacts.size() == 4); // 0-w0, 1-f6, f6-2, 2-w1
  for (auto& c : s.contacts) {
    CHECK(c.a < 8);
    CHECK(c.b < 8);
  }
}
