// The pair pass in SIMD lanes (dem/contact_batch.hpp) against the scalar contact law: every
// output bitwise equal, pair by pair (random pairs with every branch, a dense frictional
// packing) and over whole runs (any kernel, 1 and 2 threads, resume).
#include "core/error.hpp"
#include "dem/contact_batch.hpp"
#include "dem/contact_law.hpp"
#include "dem/simulation.hpp"
#include "test_dem_util.hpp"
#include <algorithm>
#include <bit>
#include <catch2/catch.hpp>
#include <cstring>
#include <memory>

using namespace erodem;
using namespace erodem::test;

namespace {

/// the SIMD kernels this CPU runs (may be none)
std::vector<dem::Kernel> simd_kernels() {
  std::vector<dem::Kernel> k;
  for (dem::Kernel q : {dem::Kernel::avx2, dem::Kernel::avx512})
    if (dem::resolve_kernel(q) == q)
      k.push_back(q);
  return k;
}

/// kernel k on `threads` threads, small scenes too, with the passes laid out as asked
dem::Options options(dem::Kernel k, int threads, dem::Layout layout = dem::Layout::automatic) {
  dem::Options o;
  o.kernel = k;
  o.threads = threads;
  o.serial_below = 0;
  o.layout = layout;
  return o;
}

/// the same state (positions, velocities, spins, contacts, box, dt), forces, torques and wall
/// forces, bit for bit
void check_same_run(const dem::Simulation& sim, const dem::Simulation& ref) {
  CHECK(same_bits(sim.state(), ref.state()));
  bool forces = true;
  for (std::size_t i = 0; i < sim.size(); ++i)
    forces = forces && bits_equal(sim.forces()[i], ref.forces()[i]) &&
             bits_equal(sim.torques()[i], ref.torques()[i]);
  CHECK(forces);
  CHECK(sim.wall_force() == ref.wall_force());
}

/// particles and pairs as the simulation holds them
struct Scene {
  std::vector<Vec3> x, v, w;
  std::vector<double> r, kn, kt;
  std::vector<std::int32_t> a, b;
  std::vector<Vec3> ft, nprev;
  double dt = 1e-6, tan_phi = std::tan(30.0 * pi / 180.0);
};

/// Evaluates every pair (all touching) with the scalar law and with kernel k on idx = the
/// pairs in order, m of them at a time, and counts the pairs where any output differs in a bit.
std::size_t mismatches(const Scene& s, dem::Kernel k, bool friction, std::size_t m_chunk) {
  const std::size_t np = s.a.size();
  // scalar reference
  std::vector<Vec3> ft0 = s.ft, np0 = s.nprev, f0(np), nc0(np, Vec3::Zero());
  std::vector<double> fn0(np), la0(np, 0.0), lb0(np, 0.0), delta0(np);
  std::vector<Vec3> n0(np);
  double worst0 = 0.0;
  for (std::size_t c = 0; c < np; ++c) {
    const auto a = std::size_t(s.a[c]), b = std::size_t(s.b[c]);
    const dem::PairForce pf =
        friction ? dem::contact_law<true>(s.x[a], s.x[b], s.v[a], s.v[b], s.w[a], s.w[b], s.r[a],
                                          s.r[b], s.kn[a], s.kn[b], s.kt[a], s.kt[b], s.dt,
                                          s.tan_phi, ft0[c], np0[c])
                 : dem::contact_law<false>(s.x[a], s.x[b], s.v[a], s.v[b], s.w[a], s.w[b], s.r[a],
                                           s.r[b], s.kn[a], s.kn[b], s.kt[a], s.kt[b], s.dt,
                                           s.tan_phi, ft0[c], np0[c]);
    REQUIRE(pf.delta > 0.0); // the scene is of touching pairs
    fn0[c] = pf.fn;
    delta0[c] = pf.delta;
    n0[c] = pf.n;
    f0[c] = pf.force;
    if (friction) {
      nc0[c] = pf.n_cross_ft;
      la0[c] = pf.la;
      lb0[c] = pf.lb;
    }
    worst0 = std::max(worst0, pf.delta / std::min(s.r[a], s.r[b]));
  }
  // the lanes
  std::vector<dem::PairRec> rec1(np); // the records as the simulation keeps them
  for (std::size_t c = 0; c < np; ++c) {
    rec1[c].ft = s.ft[c];
    rec1[c].n = s.nprev[c];
  }
  dem::PairBatch p;
  p.a = s.a.data();
  p.b = s.b.data();
  p.v = s.v.data()->data();
  p.w = s.w.data()->data();
  p.r = s.r.data();
  std::vector<double, dem::Aligned32<double>> xr(4 * s.x.size()); // as the simulation keeps it
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      xr[4 * i + std::size_t(k)] = s.x[i][k];
    xr[4 * i + 3] = s.r[i];
  }
  p.xr = xr.data();
  std::vector<double> kn_pair(np), kt_pair(np); // as the simulation keeps them
  for (std::size_t c = 0; c < np; ++c) {
    kn_pair[c] = dem::series_stiffness(s.kn[std::size_t(s.a[c])], s.kn[std::size_t(s.b[c])]);
    kt_pair[c] = dem::series_stiffness(s.kt[std::size_t(s.a[c])], s.kt[std::size_t(s.b[c])]);
  }
  p.kn_pair = kn_pair.data();
  p.kt_pair = kt_pair.data();
  p.rec = rec1.data()->ft.data();
  p.dt = s.dt;
  p.tan_phi = s.tan_phi;
  std::vector<std::int32_t> idx(np);
  for (std::size_t c = 0; c < np; ++c)
    idx[c] = std::int32_t(np - 1 - c); // not in storage order
  double worst1 = 0.0;
  for (std::size_t k0 = 0; k0 < np; k0 += m_chunk)
    worst1 =
        dem::contact_batch(k, friction, p, idx.data() + k0, std::min(m_chunk, np - k0), worst1);
  std::size_t bad = 0;
  for (std::size_t c = 0; c < np; ++c) {
    // the record as the law leaves it (with friction its n is the law's n_prev out)
    const dem::PairRec& q = rec1[c];
    bool same = bits_equal(fn0[c], q.fn) && bits_equal(delta0[c], q.delta) &&
                bits_equal(ft0[c], q.ft) && bits_equal(n0[c], q.n) &&
                (!friction || bits_equal(np0[c], q.n));
    // the force, n x ft and lever arms the gather makes from the record (PairRec) are the law's
    const double ra = s.r[std::size_t(s.a[c])], rb = s.r[std::size_t(s.b[c])];
    if (friction)
      same = same && bits_equal(f0[c], Vec3(q.ft - q.fn * q.n)) &&
             bits_equal(nc0[c], Vec3(q.n.cross(q.ft))) && bits_equal(la0[c], ra - 0.5 * q.delta) &&
             bits_equal(lb0[c], rb - 0.5 * q.delta);
    else
      same = same && bits_equal(f0[c], Vec3(-q.fn * q.n));
    if (!same && bad++ < 3)
      UNSCOPED_INFO("pair " << c << ": fn " << fn0[c] << " vs " << q.fn << ", force "
                            << f0[c].transpose() << ", ft " << ft0[c].transpose() << " vs "
                            << q.ft.transpose() << ", n " << n0[c].transpose() << " vs "
                            << q.n.transpose());
  }
  if (!bits_equal(worst0, worst1)) {
    UNSCOPED_INFO("worst " << worst0 << " vs " << worst1);
    ++bad;
  }
  return bad;
}

/// random touching pairs: overlaps up to 30 % of the smaller radius, random velocities and
/// spins, histories below and above the Coulomb cone, zero histories, histories along the
/// normal (f2_after == 0 with f2_before > 0), radii and stiffnesses of a gap-graded mixture
Scene random_pairs(std::size_t np, std::uint64_t seed) {
  Rng rng(seed);
  Scene s;
  for (std::size_t c = 0; c < np; ++c) {
    const double ra = rng.uniform() < 0.5 ? rng.uniform(0.2e-3, 0.4e-3) : rng.uniform(1e-3, 2e-3);
    const double rb = rng.uniform() < 0.5 ? rng.uniform(0.2e-3, 0.4e-3) : rng.uniform(1e-3, 2e-3);
    const int kind = int(c % 6);
    Vec3 n = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
    if (kind == 4)
      n = Vec3(0, 0, 1); // along an axis: a history along n projects to exactly 0
    const double dist = (ra + rb) - rng.uniform(1e-6, 0.3) * std::min(ra, rb);
    const Vec3 xa(rng.uniform(0, 0.01), rng.uniform(0, 0.01), rng.uniform(0, 0.01));
    const Vec3 xb = xa + dist * n;
    for (const auto& [x, r] : {std::pair{xa, ra}, std::pair{xb, rb}}) {
      s.x.push_back(x);
      s.r.push_back(r);
      s.kn.push_back(2e5 * 2 * r);
      s.kt.push_back(0.5 * 2e5 * 2 * r);
      s.v.emplace_back(rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3),
                       rng.uniform(-1e-3, 1e-3));
      s.w.emplace_back(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    }
    s.a.push_back(std::int32_t(2 * c));
    s.b.push_back(std::int32_t(2 * c + 1));
    const double fn_scale = 2e5 * std::min(ra, rb) * 0.05 * std::min(ra, rb);
    const Vec3 t = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).cross(n);
    Vec3 ft = Vec3::Zero();
    switch (kind) {
    case 0: // well inside the cone
      ft = 1e-3 * fn_scale * t;
      break;
    case 1: // far outside: the cap acts
      ft = 1e3 * fn_scale * t;
      break;
    case 2: // near the cone
      ft = rng.uniform(0.1, 2.0) * fn_scale * t;
      break;
    case 3: // no history (a new contact)
      break;
    case 4: // along the normal: rotated and projected to zero
      ft = fn_scale * n;
      s.v.back() = s.v[s.v.size() - 2];
      s.w.back() = s.w[s.w.size() - 2] = Vec3::Zero();
      break;
    case 5: // random, not in the tangent plane
      ft = fn_scale * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
      break;
    }
    s.ft.push_back(ft);
    // last step's normal, a little off
    s.nprev.push_back(
        kind == 3 || kind == 4
            ? n
            : Vec3(n + 1e-2 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)))
                  .normalized());
  }
  return s;
}

/// radii r times f (a growth phase's set_radii)
std::vector<double> grown(std::vector<double> r, double f) {
  for (double& v : r)
    v *= f;
  return r;
}
} // namespace

TEST_CASE("SIMD lanes: random touching pairs bitwise equal to the scalar contact law",
          "[dem][simd]") {
  const auto kernels = simd_kernels();
  if (kernels.empty())
    WARN("this CPU has no AVX2: only the scalar kernel runs");
  const Scene s = random_pairs(6000, 7);
  // the branches are exercised: the cap on some pairs and not others, f2_after == 0
  {
    Scene t = s;
    std::size_t capped = 0, free = 0, zero_after = 0;
    for (std::size_t c = 0; c < t.a.size(); ++c) {
      const auto a = std::size_t(t.a[c]), b = std::size_t(t.b[c]);
      const Vec3 before = t.ft[c];
      const dem::PairForce pf = dem::contact_law<true>(
          t.x[a], t.x[b], t.v[a], t.v[b], t.w[a], t.w[b], t.r[a], t.r[b], t.kn[a], t.kn[b], t.kt[a],
          t.kt[b], t.dt, t.tan_phi, t.ft[c], t.nprev[c]);
      const double cone = pf.fn * t.tan_phi;
      if (std::abs(t.ft[c].norm() - cone) < 1e-12 * cone)
        ++capped;
      else
        ++free;
      if (c % 6 == 4 && before.squaredNorm() > 0.0)
        ++zero_after;
    }
    CHECK(capped > 500);
    CHECK(free > 500);
    CHECK(zero_after > 500);
  }
  for (dem::Kernel k : kernels)
    for (bool friction : {true, false})
      for (std::size_t chunk : {std::size_t(1), std::size_t(3), std::size_t(7), std::size_t(8),
                                std::size_t(13), std::size_t(256), std::size_t(6000)}) {
        INFO(dem::kernel_name(k) << (friction ? ", friction" : ", frictionless") << ", " << chunk
                                 << " pairs per call");
        CHECK(mismatches(s, k, friction, chunk) == 0);
      }
}

namespace {
/// a dense frictional packing under shear (test_dem_util.hpp; 216 spheres)
State dense_sheared() {
  static const State base = test::dense_sheared_packing(6, 5);
  return base;
}
} // namespace

TEST_CASE("SIMD lanes: the contacts of a dense frictional packing bitwise equal to the scalar "
          "law",
          "[dem][simd]") {
  const State st = dense_sheared();
  REQUIRE(st.contacts.size() > 250);
  // every touching pair of the packing with its history; last normals a little off
  Scene s;
  s.x = st.pos;
  s.v = st.vel;
  s.w = st.angvel;
  s.r = st.radius;
  for (double r : st.radius) {
    s.kn.push_back(st.material.kn_over_d * 2 * r);
    s.kt.push_back(st.material.kt_over_kn * st.material.kn_over_d * 2 * r);
  }
  Rng rng(3);
  std::size_t sliding = 0;
  for (const Contact& c : st.contacts) {
    if (c.b < 0)
      continue;
    s.a.push_back(std::int32_t(c.a));
    s.b.push_back(std::int32_t(c.b));
    s.ft.push_back(c.ft);
    const Vec3 n = (st.pos[c.b] - st.pos[c.a]).normalized();
    s.nprev.push_back(
        (n + 1e-4 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1))).normalized());
    if (c.ft.norm() >= (1 - 1e-9) * c.fn * std::tan(30 * pi / 180))
      ++sliding;
  }
  s.dt = st.dt;
  s.tan_phi = std::tan(30 * pi / 180);
  INFO(s.a.size() << " contacts, " << sliding << " on the Coulomb cone");
  for (dem::Kernel k : simd_kernels())
    for (bool friction : {true, false}) {
      INFO(dem::kernel_name(k));
      CHECK(mismatches(s, k, friction, 256) == 0);
    }
}

TEST_CASE("SIMD lanes: a dense frictional run is bitwise the scalar kernel's, on 1 and 2 "
          "threads and after resume",
          "[dem][simd]") {
  const State s = dense_sheared();
  auto opts = [](dem::Kernel k, int threads) {
    dem::Options o;
    o.kernel = k;
    o.threads = threads;
    o.serial_below = 0; // really run the small scene on 2 threads
    return o;
  };
  dem::Simulation ref(s, opts(dem::Kernel::scalar, 1));
  ref.step(400);
  const State r = ref.state();
  REQUIRE(r.contacts.size() > 300);
  REQUIRE(ref.rebuilds() > 0);
  std::vector<dem::Kernel> ks = simd_kernels();
  ks.push_back(dem::Kernel::automatic);
  for (dem::Kernel k : ks)
    for (int threads : {1, 2}) {
      INFO(dem::kernel_name(k) << ", " << threads << " threads");
      dem::Simulation sim(s, opts(k, threads));
      sim.step(400);
      check_same_run(sim, ref);
      // resume: 200 + 200 steps through a state
      dem::Simulation half(s, opts(k, threads));
      half.step(200);
      dem::Simulation rest(half.state(), opts(k, threads));
      rest.step(200);
      dem::Simulation half0(s, opts(dem::Kernel::scalar, 1));
      half0.step(200);
      dem::Simulation rest0(half0.state(), opts(dem::Kernel::scalar, 1));
      rest0.step(200);
      CHECK(same_bits(rest.state(), rest0.state()));
    }
}

TEST_CASE("SIMD lanes: with and without friction and damping, bitwise the scalar kernel",
          "[dem][simd]") {
  for (const auto& [friction, damping] :
       {std::pair{30.0, 0.3}, std::pair{30.0, 0.0}, std::pair{0.0, 0.3}, std::pair{0.0, 0.0}}) {
    State s = dense_sheared();
    s.material.friction_deg = friction;
    s.material.damping = damping;
    auto run = [&](dem::Kernel k, int threads) {
      dem::Options o;
      o.kernel = k;
      o.threads = threads;
      o.serial_below = 0;
      dem::Simulation sim(s, o);
      sim.step(150);
      return sim.state();
    };
    const State ref = run(dem::Kernel::scalar, 1);
    for (int threads : {1, 2}) {
      INFO("friction " << friction << " deg, damping " << damping << ", " << threads << " threads");
      CHECK(same_bits(run(dem::Kernel::automatic, threads), ref));
    }
  }
}

TEST_CASE("SIMD lanes: several gather blocks, radius changes and removals keep the scalar "
          "kernel's bits on 1 and 2 threads",
          "[dem][simd]") {
  // 343 spheres: two blocks of the SIMD gather (each sorted by pair count), one per thread;
  // set_radii changes every k_n, k_t (the pairs' K_n, K_t follow), remove_particles rebuilds
  const State s = test::dense_sheared_packing(7, 5);
  REQUIRE(s.size() > 256);
  auto run = [&](dem::Kernel k, int threads) {
    dem::Options o;
    o.kernel = k;
    o.threads = threads;
    o.serial_below = 0;
    auto sim = std::make_unique<dem::Simulation>(s, o);
    sim->step(100);
    std::vector<double> r = sim->radii();
    for (double& v : r)
      v *= 1.002;
    sim->set_radii(r);
    sim->step(100);
    sim->remove_particles({3, 17, 40, 200});
    sim->step(100);
    return sim;
  };
  const auto ref = run(dem::Kernel::scalar, 1);
  REQUIRE(ref->contact_count() > 200);
  for (int threads : {1, 2}) {
    INFO(threads << " threads");
    const auto sim = run(dem::Kernel::automatic, threads);
    check_same_run(*sim, *ref);
  }
}

TEST_CASE("SIMD lanes: pairs that separate and touch again (the gather's live slots) keep the "
          "scalar kernel's bits on 1 and 2 threads",
          "[dem][simd]") {
  // the SIMD gather sums a particle's live pairs only (GatherBatch): shrinking every radius
  // opens most contacts in the pair pass (their records cleared, their slots out of the live
  // part), growing them back closes them again (new contacts: slots back in, in order)
  const State s = test::dense_sheared_packing(7, 5);
  struct Run {
    std::unique_ptr<dem::Simulation> sim;
    std::size_t before = 0, shrunk = 0, after = 0; // touching contacts
  };
  auto run = [&](dem::Kernel k, int threads) {
    dem::Options o;
    o.kernel = k;
    o.threads = threads;
    o.serial_below = 0;
    Run q;
    q.sim = std::make_unique<dem::Simulation>(s, o);
    q.sim->step(50);
    q.before = q.sim->contact_count();
    std::vector<double> r = q.sim->radii();
    for (double& v : r)
      v *= 0.98;
    q.sim->set_radii(r);
    q.sim->step(60);
    q.shrunk = q.sim->contact_count();
    for (double& v : r)
      v /= 0.98;
    q.sim->set_radii(r);
    q.sim->step(150);
    q.after = q.sim->contact_count();
    return q;
  };
  const Run ref = run(dem::Kernel::scalar, 1);
  INFO(ref.before << " contacts, " << ref.shrunk << " after the shrink, " << ref.after
                  << " after the growth");
  CHECK(ref.shrunk < ref.before / 2);
  CHECK(ref.after > 2 * ref.shrunk);
  for (int threads : {1, 2}) {
    INFO(threads << " threads");
    const Run q = run(dem::Kernel::automatic, threads);
    check_same_run(*q.sim, *ref.sim);
  }
}

TEST_CASE("SIMD lanes: the fused pass (pairs, sums and leapfrog block by block) is bitwise the "
          "separate passes and the scalar kernel on 1 to 4 threads",
          "[dem][simd]") {
  // 1,000 spheres: 4 blocks of the fused pass. With several threads each has a range of blocks
  // and the particles with a pair from an earlier range wait for the end of the pass (their
  // sums, leapfrog and live slots); 3 and 4 threads leave ranges with one block or none
  const State s = test::dense_sheared_packing(10, 3);
  REQUIRE(s.size() > 768);
  auto run = [&](dem::Kernel k, int threads, bool fused) {
    auto sim = std::make_unique<dem::Simulation>(
        s, options(k, threads, fused ? dem::Layout::fused : dem::Layout::separate));
    sim->step(300);
    return sim;
  };
  const auto ref = run(dem::Kernel::scalar, 1, true);
  REQUIRE(ref->contact_count() > 250);
  REQUIRE(ref->rebuilds() > 0);
  std::vector<dem::Kernel> ks = simd_kernels(); // the fused pass calls either ISA's lanes
  ks.push_back(dem::Kernel::automatic);
  for (dem::Kernel k : ks)
    for (int threads : {1, 2, 3, 4})
      for (bool fused : {true, false}) {
        INFO(dem::kernel_name(k) << ", " << threads << " threads, "
                                 << (fused ? "fused" : "separate"));
        const auto sim = run(k, threads, fused);
        check_same_run(*sim, *ref);
      }
}

TEST_CASE("SIMD lanes: an overlap past the limit inside the fused pass stops with the message "
          "of the separate passes (the positions of its step)",
          "[dem][simd]") {
  // the largest grain of a dense packing thrown at 45 m/s (0.04 of its radius a step, under the
  // blow-up limit):
  // it drives into its neighbours until an overlap passes max_overlap = 0.1, which the fused
  // pass finds in the middle of a step, after some blocks were integrated
  State s = test::dense_sheared_packing(10, 3);
  const std::size_t j = std::size_t(std::max_element(s.radius.begin(), s.radius.end()) -
                                    s.radius.begin()); // the largest
  s.vel[j] = Vec3(40.0, -18.0, 9.0);
  auto message = [&](dem::Kernel k, int threads, bool fused) {
    dem::Options o = options(k, threads, fused ? dem::Layout::fused : dem::Layout::separate);
    o.max_overlap = 0.1;
    dem::Simulation sim(s, o);
    try {
      sim.step(2000);
    } catch (const NumericalError& e) {
      return std::string(e.what());
    }
    return "no error; dt " + std::to_string(sim.dt()) + ", largest overlap " +
           std::to_string(sim.peak_relative_overlap());
  };
  const std::string ref = message(dem::Kernel::scalar, 1, true);
  INFO(ref);
  REQUIRE(ref.find("overlap 0.1") != std::string::npos);
  // inside the run (its later steps are fused), not at its first step
  REQUIRE(ref.find("step " + std::to_string(s.step) + ":") == std::string::npos);
  for (int threads : {1, 2, 3})
    for (bool fused : {true, false}) {
      INFO(threads << " threads, " << (fused ? "fused" : "separate"));
      CHECK(message(dem::Kernel::automatic, threads, fused) == ref);
    }
}

TEST_CASE("the Verlet skin changes no bit, only how often the list is rebuilt", "[dem][simd]") {
  // every touching pair is in the list whatever the skin (the rebuild rule), a pair's force and
  // history do not depend on the pairs around it, and each particle's sum runs over its touching
  // pairs in the order of their partners: the skin is a cost knob (README "Performance")
  const State s = test::dense_sheared_packing(10, 3);
  // fixed skins (skin_min = skin) and the default, which follows the motion (0.1 to 0.5)
  auto run = [&](dem::Kernel k, double skin, bool fixed) {
    dem::Options o;
    o.kernel = k;
    o.threads = 1;
    o.skin = skin;
    if (fixed)
      o.skin_min = skin;
    auto sim = std::make_unique<dem::Simulation>(s, o);
    sim->step(400);
    return sim;
  };
  const auto ref = run(dem::Kernel::scalar, 0.5, true);
  for (dem::Kernel k : {dem::Kernel::scalar, dem::Kernel::automatic})
    for (const auto& [skin, fixed] : {std::pair{0.05, true}, std::pair{0.2, true},
                                      std::pair{1.0, true}, std::pair{0.5, false}}) {
      INFO(dem::kernel_name(k) << ", skin " << skin << (fixed ? " fixed" : " adaptive"));
      const auto sim = run(k, skin, fixed);
      check_same_run(*sim, *ref);
      if (skin < 0.5)
        CHECK(sim->rebuilds() > ref->rebuilds());
      CHECK(sim->skin() <= skin);
      CHECK(sim->skin() >= std::min(skin, 0.1));
    }
  // growth as a compaction grows its radii (set_radii, then one step, which may rebuild the list
  // in between), with the time step made anew at every step: the wall contacts of the last pass
  // must survive a rebuild made by set_radii, or the time step would depend on the skin
  auto grow = [&](double skin, bool fixed) {
    dem::Options o;
    o.threads = 1;
    o.skin = skin;
    o.dt_interval = 1;
    if (fixed)
      o.skin_min = skin;
    auto sim = std::make_unique<dem::Simulation>(s, o);
    for (int k = 0; k < 3; ++k)
      sim->set_stress_target(k, 50e3);
    for (int i = 1; i <= 300; ++i) {
      sim->set_radii(grown(s.radius, 1.0 + 2e-4 * i));
      sim->step(1);
    }
    return sim;
  };
  const auto gref = grow(0.5, true);
  for (const auto& [skin, fixed] :
       {std::pair{0.05, true}, std::pair{0.2, true}, std::pair{0.5, false}}) {
    INFO("growth, skin " << skin << (fixed ? " fixed" : " adaptive"));
    const auto sim = grow(skin, fixed);
    CHECK(same_bits(sim->state(), gref->state()));
    CHECK(bits_equal(sim->dt(), gref->dt()));
    if (fixed && skin < 0.5)
      CHECK(sim->rebuilds() > gref->rebuilds());
  }
}

TEST_CASE("the per-step Verlet bound never lets a due rebuild pass (the exact test after every "
          "step)",
          "[dem][simd]") {
  // Simulation::maybe_rebuild_bounded: the exact largest displacement is computed only when a
  // bound calls for it; after each step the exact test must find no rebuild due, as it did when
  // it ran every step. A fast shear and a thin skin, so that the list is rebuilt often
  const State s = test::dense_sheared_packing(10, 3);
  for (dem::Kernel k : {dem::Kernel::scalar, dem::Kernel::automatic})
    for (int chunk : {1, 7}) {
      INFO(dem::kernel_name(k) << ", steps of " << chunk);
      dem::Options o;
      o.kernel = k;
      o.threads = 1;
      o.skin = o.skin_min = 0.05;
      dem::Simulation sim(s, o);
      sim.set_strain_rate(0, 20.0);
      bool due = false;
      for (int i = 0; i < 420 / chunk; ++i) {
        sim.step(chunk);
        due = due || sim.verlet_rebuild_due();
      }
      CHECK_FALSE(due);
      CHECK(sim.rebuilds() > 10);
    }
}

TEST_CASE("a rebuild made by set_radii keeps the last pass's wall contacts: the time step does "
          "not depend on the skin",
          "[dem][simd]") {
  // one grain pinched between the two walls of axis 1, its only contacts, growing by 1e-3 of its
  // radius a step with the time step made anew at every step (a smaller grain floats beside it):
  // a small skin makes set_radii rebuild the list every few steps; without the wall contacts
  // carried over, the time step after such a rebuild would fall back on the P-wave rule
  State s = empty_state(Vec3(-0.999e-3, -0.01, -0.01), Vec3(0.999e-3, 0.01, 0.01));
  add_particle(s, Vec3(0, 0, 0), 1e-3);
  add_particle(s, Vec3(0, 0.005, 0.005), 0.8e-3);
  auto grow = [&](dem::Kernel k, double skin) {
    dem::Options o;
    o.kernel = k;
    o.skin = o.skin_min = skin;
    o.dt_interval = 1;
    auto sim = std::make_unique<dem::Simulation>(s, o);
    std::vector<dem::DtRule> rules;
    for (int i = 1; i <= 100; ++i) {
      sim->set_radii(grown(s.radius, 1.0 + 1e-3 * i));
      sim->step(1);
      rules.push_back(sim->dt_rule());
    }
    return std::pair{std::move(sim), rules};
  };
  const auto [ref, ref_rules] = grow(dem::Kernel::scalar, 0.5);
  REQUIRE(ref->wall_contact_count() == 2);
  CHECK(std::count(ref_rules.begin(), ref_rules.end(), dem::DtRule::contacts) == 100);
  for (dem::Kernel k : {dem::Kernel::scalar, dem::Kernel::automatic})
    for (double skin : {0.02, 0.1}) {
      INFO(dem::kernel_name(k) << ", skin " << skin);
      const auto [sim, rules] = grow(k, skin);
      CHECK(sim->rebuilds() > ref->rebuilds());
      CHECK(rules == ref_rules);
      CHECK(same_bits(sim->state(), ref->state()));
    }
}
