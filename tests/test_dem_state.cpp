// DEM state round trip, determinism across thread counts, checkpoint/resume,
// friction change, particle removal.
#include "core/spatial_order.hpp"
#include "dem/contact_law.hpp"
#include "dem/inertia.hpp"
#include "dem/simulation.hpp"
#include "stage/compaction.hpp"
#include "test_dem_util.hpp"
#include <catch2/catch.hpp>
#include <map>

using namespace erodem;
using namespace erodem::test;

namespace {
State sheared_scene() {
  static const State base = dense_sheared_packing(5, 21);
  return base;
}
} // namespace

TEST_CASE("same scene on 1 and 2 threads gives bit-identical results", "[dem]") {
  State s = sheared_scene();
  dem::Options o1, o2;
  o1.threads = 1;
  o2.threads = 2;
  o1.serial_below = o2.serial_below = 0; // really run the small scene on 2 threads
  dem::Simulation a(s, o1), b(s, o2);
  a.step(3000);
  b.step(3000);
  REQUIRE(a.contact_count() > 50);
  CHECK(same_bits(a.state(), b.state()));
}

namespace {
/// the scales of the force and torque errors: the mean contact force (normal and tangential)
/// and the mean radius
std::pair<double, double> force_scales(const State& st) {
  double fmean = 0.0, rmean = 0.0;
  for (const Contact& c : st.contacts)
    fmean += std::hypot(c.fn, c.ft.norm()) / double(st.contacts.size());
  for (double r : st.radius)
    rmean += r / double(st.size());
  return {fmean, rmean};
}

/// Resultant forces and torques from a state's contact list, pair by pair with the contact
/// law's static form (independent of the kernel's gather).
void reference_resultants(const State& s, std::vector<Vec3>& f, std::vector<Vec3>& t) {
  f.assign(s.size(), Vec3::Zero());
  t.assign(s.size(), Vec3::Zero());
  for (const Contact& c : s.contacts) {
    const auto a = static_cast<std::size_t>(c.a);
    if (c.b < 0) { // wall w = -1 - b: its normal force pushes the particle into the box
      const int w = static_cast<int>(-1 - c.b);
      f[a][w / 2] += (w % 2 == 0) ? c.fn : -c.fn;
      continue;
    }
    const auto b = static_cast<std::size_t>(c.b);
    const double kna = s.material.kn_over_d * 2 * s.radius[a];
    const double knb = s.material.kn_over_d * 2 * s.radius[b];
    const dem::PairForce p =
        dem::contact_force_static(s.pos[a], s.pos[b], s.radius[a], s.radius[b], kna, knb, c.ft);
    f[a] += p.force;
    f[b] -= p.force;
    t[a] += p.la * p.n_cross_ft;
    t[b] += p.lb * p.n_cross_ft;
  }
}
} // namespace

TEST_CASE("the resultant forces equal a pair-by-pair sum of the contacts to 1e-12", "[dem]") {
  // a dense frictional packing under shear, on 1 and 2 threads
  State s = sheared_scene();
  for (int threads : {1, 2}) {
    dem::Options o;
    o.threads = threads;
    o.serial_below = 0;
    dem::Simulation sim(s, o);
    sim.step(700);
    const State st = sim.state();
    REQUIRE(st.contacts.size() > 100);
    std::vector<Vec3> f, t;
    reference_resultants(st, f, t);
    const auto [fmean, rmean] = force_scales(st);
    double ef = 0.0, et = 0.0;
    for (std::size_t i = 0; i < st.size(); ++i) {
      ef = std::max(ef, (sim.forces()[i] - f[i]).norm() / fmean);
      et = std::max(et, (sim.torques()[i] - t[i]).norm() / (fmean * rmean));
    }
    INFO(threads << " threads: largest force error " << ef << ", torque error " << et
                 << " (of the mean contact force, times the mean radius)");
    CHECK(ef < 1e-12);
    CHECK(et < 1e-12);
    // the torques are not all zero (friction is on): the check is not vacuous
    double tmax = 0.0;
    for (const Vec3& v : t)
      tmax = std::max(tmax, v.norm());
    CHECK(tmax > 1e-3 * fmean * rmean);
  }
}

TEST_CASE("a state in Morton order gives every particle the same forces and history (1e-12)",
          "[dem]") {
  // compact writes its state through spatial_order: the same packing, other storage order, so
  // the same contacts with their history and the same resultants but for the order of the sums
  State s = sheared_scene();
  dem::Simulation sim(s);
  sim.step(700);
  const State st = sim.state();
  State so = st;
  spatial_order(so, false);
  std::map<std::int64_t, std::size_t> at; // id -> index in st
  for (std::size_t i = 0; i < st.size(); ++i)
    at[st.id[i]] = i;
  std::size_t moved = 0;
  for (std::size_t j = 0; j < so.size(); ++j)
    moved += at.at(so.id[j]) != j;
  REQUIRE(moved > so.size() / 2); // the compaction left the cloud's order behind
  dem::Simulation re(so);
  const State back = re.state();
  REQUIRE(back.contacts.size() == st.contacts.size());
  REQUIRE(st.contacts.size() > 100);
  // the reordered list is the one the DEM writes for that order
  bool same_list = true;
  for (std::size_t k = 0; k < so.contacts.size(); ++k)
    same_list = same_list && so.contacts[k].a == back.contacts[k].a &&
                so.contacts[k].b == back.contacts[k].b;
  CHECK(same_list);
  const auto [fmean, rmean] = force_scales(st);
  double ef = 0.0, et = 0.0;
  for (std::size_t j = 0; j < so.size(); ++j) {
    const std::size_t i = at.at(so.id[j]);
    ef = std::max(ef, (re.forces()[j] - sim.forces()[i]).norm() / fmean);
    et = std::max(et, (re.torques()[j] - sim.torques()[i]).norm() / (fmean * rmean));
  }
  INFO("largest force difference " << ef << ", torque " << et);
  CHECK(ef < 1e-12);
  CHECK(et < 1e-12);
  // and each contact's history by the ids of its particles (the sign of ft follows a)
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> ft;
  for (const Contact& c : st.contacts)
    if (c.b >= 0)
      ft[{st.id[std::size_t(c.a)], st.id[std::size_t(c.b)]}] = c.ft;
  std::size_t found = 0;
  for (const Contact& c : back.contacts) {
    if (c.b < 0)
      continue;
    const std::int64_t ia = so.id[std::size_t(c.a)], ib = so.id[std::size_t(c.b)];
    if (auto it = ft.find({ia, ib}); it != ft.end()) {
      CHECK(c.ft == it->second);
      ++found;
    } else if (auto jt = ft.find({ib, ia}); jt != ft.end()) {
      CHECK(c.ft == Vec3(-jt->second));
      ++found;
    }
  }
  CHECK(found == ft.size());
}

TEST_CASE("export/import continues the same contacts bit-identically (resume)", "[dem]") {
  State s = sheared_scene();
  dem::Simulation whole(s);
  whole.step(1000);
  const State mid = whole.state();
  whole.step(1234);
  dem::Simulation resumed(mid);
  // the contact history survives the round trip
  const State again = resumed.state();
  REQUIRE(again.contacts.size() == mid.contacts.size());
  bool any_ft = false;
  for (std::size_t c = 0; c < mid.contacts.size(); ++c) {
    CHECK(again.contacts[c].ft == mid.contacts[c].ft);
    CHECK(again.contacts[c].fn == mid.contacts[c].fn);
    any_ft = any_ft || mid.contacts[c].ft.norm() > 0;
  }
  CHECK(any_ft);
  resumed.step(1234);
  CHECK(same_bits(whole.state(), resumed.state()));
}

TEST_CASE("a state's dt far above the time-step rule is not used", "[dem]") {
  State s = sheared_scene();
  REQUIRE(s.step % 100 == 0);
  const double rule = dem::Simulation(s).dt(); // at an interval: recomputed by the rule
  s.step += 50;                                // mid-interval: a resume takes the file's dt
  s.dt = 1.01 * rule;
  CHECK(dem::Simulation(s).dt() == s.dt);
  s.dt = 1.0; // a damaged file (or another density scaling): blew up on the first step
  dem::Simulation sim(s);
  CHECK(sim.dt() == rule);
  CHECK_NOTHROW(sim.step(200));
}

TEST_CASE("friction change scales f_t onto the new cone, friction 0 clears history", "[dem]") {
  State s = sheared_scene();
  dem::Simulation sim(s);
  sim.step(2000);
  const State before = sim.state();
  const double e_before = sim.elastic_energy();
  sim.set_friction(5.0);
  const double t = std::tan(5.0 * pi / 180.0);
  const State after = sim.state();
  // every contact keeps f_n; f_t above the new cone is scaled onto it (same direction),
  // f_t inside it is unchanged
  std::map<std::pair<std::int64_t, std::int64_t>, const Contact*> old;
  for (const Contact& c : before.contacts)
    old[contact_key(before, c)] = &c;
  REQUIRE(after.contacts.size() == before.contacts.size());
  std::size_t scaled = 0, kept = 0;
  for (const Contact& c : after.contacts) {
    const auto it = old.find(contact_key(after, c));
    REQUIRE(it != old.end());
    const Contact& o = *it->second;
    CHECK(c.fn == o.fn);
    const double cone = o.fn * t;
    if (o.ft.norm() > cone) {
      ++scaled;
      CHECK(c.ft.norm() == Approx(cone).epsilon(1e-12));
      CHECK((c.ft - o.ft * (cone / o.ft.norm())).norm() <= 1e-12 * o.ft.norm());
    } else {
      ++kept;
      CHECK(c.ft == o.ft);
    }
  }
  INFO(scaled << " scaled, " << kept << " inside the new cone");
  CHECK(scaled > 0); // the 5 deg cone is tighter than the shear's: some f_t were on it
  CHECK(sim.elastic_energy() <= e_before); // never creates energy
  sim.set_friction(0.0);
  for (const Contact& c : sim.state().contacts)
    CHECK(c.ft.norm() == 0.0);
  sim.step(10); // frictionless kernel runs
}

TEST_CASE("remove_particles drops particles and their contacts", "[dem]") {
  State s = sheared_scene();
  dem::Simulation sim(s);
  sim.step(500);
  const State before = sim.state();
  sim.remove_particles({0, 5, 7});
  const State after = sim.state();
  CHECK(after.size() == before.size() - 3);
  CHECK(after.id[0] == before.id[1]);
  for (const Contact& c : after.contacts)
    CHECK(c.a < static_cast<std::int64_t>(after.size()));
  // contacts between survivors keep their history (f_n and f_t, matched by ids); the
  // removed particles' contacts are gone
  std::map<std::pair<std::int64_t, std::int64_t>, const Contact*> survivors;
  for (const Contact& c : before.contacts) {
    if (c.b < 0 || c.a == 0 || c.a == 5 || c.a == 7 || c.b == 0 || c.b == 5 || c.b == 7)
      continue;
    survivors[contact_key(before, c)] = &c;
  }
  REQUIRE_FALSE(survivors.empty());
  std::size_t pp = 0;
  for (const Contact& c : after.contacts) {
    if (c.b < 0)
      continue;
    ++pp;
    const auto it = survivors.find(contact_key(after, c));
    REQUIRE(it != survivors.end());
    CHECK(c.fn == it->second->fn);
    CHECK(c.ft == it->second->ft);
  }
  CHECK(pp == survivors.size());
  sim.step(100);
}

TEST_CASE("inertia number I = eps_dot sqrt(m/(D p))", "[dem]") {
  CHECK(dem::inertia_number(0.01, 4.0, 1.0, 100.0) == Approx(0.01 * 0.2));
}
