// DEM core verification against analytic answers (METHODS 2). Tolerances are stated
// with each check.
#include "core/error.hpp"
#include "dem/contact_law.hpp"
#include "dem/inertia.hpp"
#include "dem/neighbour.hpp"
#include "dem/pair_arrays.hpp"
#include "dem/rigidity.hpp"
#include "dem/simulation.hpp"
#include "measure/stress.hpp"
#include "stage/compaction.hpp"
#include "stage/triaxial.hpp"
#include "test_dem_util.hpp"
#include <Eigen/Geometry>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

using namespace erodem;
using namespace erodem::test;

TEST_CASE("hierarchical grid finds exactly the brute-force pairs (size ratio 12)", "[dem]") {
  Rng rng(7);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 1500; ++i) {
    const bool big = i % 50 == 0;
    r.push_back(big ? rng.uniform(5e-3, 6e-3) : rng.uniform(0.5e-3, 1e-3));
    x.emplace_back(rng.uniform(0, 0.04), rng.uniform(0, 0.03), rng.uniform(0, 0.05));
  }
  const double skin = 0.25e-3;
  const dem::PairList ref = dem::find_pairs_brute(x, r, skin);
  for (int t : {1, 2}) {
    const dem::PairList p = dem::find_pairs(x, r, skin, t);
    REQUIRE(p.a == ref.a);
    REQUIRE(p.b == ref.b);
  }
  REQUIRE(ref.a.size() > 1000);
}

TEST_CASE("head-on collision without damping: duration pi sqrt(m*/K_n), energy recovered",
          "[dem]") {
  const double R = 1e-3, v0 = 0.05;
  State s = empty_state(Vec3::Constant(-0.02), Vec3::Constant(0.02));
  add_particle(s, Vec3(-1.0002 * R, 0, 0), R, Vec3(v0, 0, 0));
  add_particle(s, Vec3(1.0002 * R, 0, 0), R, Vec3(-v0, 0, 0));
  const double m = sphere_mass(s, R);
  const double Kn = 0.5 * s.material.kn_over_d * 2 * R; // k_n in series with itself
  const double expected = pi * std::sqrt(0.5 * m / Kn);
  dem::Options o;
  o.fixed_dt = expected / 400; // fixed: a step change inside the contact would spoil the check
  dem::Simulation sim(s, o);
  const double e0 = sim.kinetic_energy();
  std::int64_t in_contact = 0;
  bool touched = false;
  for (int i = 0; i < 200000; ++i) {
    sim.step(1);
    if (sim.contact_count() > 0) {
      ++in_contact;
      touched = true;
    } else if (touched) {
      break;
    }
  }
  const double duration = in_contact * sim.dt();
  CHECK(duration == Approx(expected).epsilon(0.01));
  CHECK(sim.kinetic_energy() == Approx(e0).epsilon(1e-3));
  CHECK(sim.velocities()[0].x() == Approx(-v0).epsilon(1e-3));
}

namespace {
// sphere squeezed between two walls along x: harmonic, K = 2 * k_n/2 = k_n
double wall_oscillator_error(double dt, double T) {
  const double R = 1e-3;
  State s = empty_state(Vec3(-0.99 * R, -0.01, -0.01), Vec3(0.99 * R, 0.01, 0.01));
  const double m = sphere_mass(s, R), k = s.material.kn_over_d * 2 * R;
  const double w = std::sqrt(k / m), v0 = 0.004 * R * w; // amplitude 0.004 R < overlap 0.01 R
  add_particle(s, Vec3::Zero(), R, Vec3(v0, 0, 0));
  dem::Options o;
  o.fixed_dt = dt;
  dem::Simulation sim(s, o);
  const auto n = static_cast<std::int64_t>(std::llround(T / dt));
  sim.step(n);
  return std::abs(sim.positions()[0].x() - v0 / w * std::sin(w * n * dt));
}
} // namespace

TEST_CASE("leapfrog is second order: halving dt divides the position error by ~4", "[dem]") {
  const double R = 1e-3;
  State probe = empty_state(Vec3::Zero(), Vec3::Ones());
  const double w = std::sqrt(probe.material.kn_over_d * 2 * R / sphere_mass(probe, R));
  const double T = 3.0 * 2 * pi / w;
  const double dt = 0.1 / w;
  const double e1 = wall_oscillator_error(dt, T), e2 = wall_oscillator_error(dt / 2, T),
               e3 = wall_oscillator_error(dt / 4, T);
  CHECK(e1 / e2 == Approx(4.0).epsilon(0.1)); // ratio 4 within 10 %
  CHECK(e2 / e3 == Approx(4.0).epsilon(0.1));
}

TEST_CASE("Coulomb slider: sliding starts exactly when |f_t| reaches f_n tan(phi)", "[dem]") {
  // sphere b pressed on a fixed sphere a (overlap delta), then dragged sideways at
  // constant velocity: elastic |f_t| = K_t u until K_t u >= f_n tan(phi), then sliding.
  // the "wall" is a fixed sphere of radius 1 m (flat at this scale, same k_n/D)
  const double R = 1e-3, Ra = 1.0, kn = 250e6 * 2 * R, kt = 0.5 * kn, dt = 1e-7, u_dot = 1e-3;
  const double kna = 250e6 * 2 * Ra, kta = 0.5 * kna;
  const double delta = 1e-3 * R, tan_phi = std::tan(30.0 * pi / 180.0);
  const double Kn = kna * kn / (kna + kn), Kt = kta * kt / (kta + kt), fn = Kn * delta;
  Vec3 ft = Vec3::Zero(), np(0, 0, 1);
  const Vec3 xa(0, 0, 0), zero = Vec3::Zero(), vb(u_dot, 0, 0);
  Vec3 xb(0, 0, Ra + R - delta);
  std::int64_t onset = -1;
  const std::int64_t expected =
      static_cast<std::int64_t>(std::ceil(fn * tan_phi / (Kt * u_dot * dt)));
  for (std::int64_t s = 1; s <= 2 * expected; ++s) {
    xb += vb * dt; // positions after the move, velocity of the move (leapfrog)
    const dem::PairForce pf = dem::contact_law<true>(xa, xb, zero, vb, zero, zero, Ra, R, kna, kn,
                                                     kta, kt, dt, tan_phi, ft, np);
    const double elastic = Kt * u_dot * dt * double(s);
    if (elastic < pf.fn * tan_phi) {
      CHECK(ft.norm() == Approx(elastic).epsilon(1e-6)); // f_t = K_t u (to the small tilt of n)
    } else {
      if (onset < 0)
        onset = s;
      CHECK(ft.norm() == Approx(pf.fn * tan_phi).epsilon(1e-12)); // on the cone
    }
    CHECK(std::abs(ft.dot(np)) < 1e-12 * ft.norm() + 1e-300); // tangential
    CHECK(ft.x() > 0.0);                                      // drags a along b's motion
  }
  CHECK(std::abs(onset - expected) <= 1); // within the step where K_t u crosses the cone
}

TEST_CASE("rigid rotation of a touching pair creates no spurious force (objectivity)", "[dem]") {
  const double R = 1e-3, kn = 250e6 * 2 * R, kt = 0.5 * kn, delta = 1e-3 * R, dt = 1e-6;
  const double tan_phi = std::tan(35.0 * pi / 180.0);
  const double Omega = 50.0;                                                 // rad/s
  const int nsteps = static_cast<int>(std::lround(0.5 * pi / (Omega * dt))); // quarter turn
  SECTION("normal rotates (spin about an axis perpendicular to the normal)") {
    const Vec3 ft0(0, 0.3 * 0.5 * kn * delta * tan_phi, 0.2 * 0.5 * kn * delta * tan_phi);
    Vec3 ft = ft0, np(1, 0, 0);
    const Vec3 axis(0, 0, 1), w = Omega * axis;
    const double d = 2 * R - delta;
    dem::PairForce pf;
    for (int s = 1; s <= nsteps; ++s) {
      const double th = Omega * dt * s;
      const Vec3 xa(-0.5 * d * std::cos(th), -0.5 * d * std::sin(th), 0), xb = -xa;
      pf = dem::contact_law<true>(xa, xb, w.cross(xa), w.cross(xb), w, w, R, R, kn, kn, kt, kt, dt,
                                  tan_phi, ft, np);
    }
    const double th = Omega * dt * nsteps;
    const Eigen::AngleAxisd rot(th, axis);
    const Vec3 expect = rot * ft0;
    CHECK((ft - expect).norm() < 1e-4 * ft0.norm());        // rotated with the frame
    CHECK(ft.norm() == Approx(ft0.norm()).epsilon(1e-9));   // no spurious growth
    CHECK(pf.fn == Approx(0.5 * kn * delta).epsilon(1e-9)); // normal force unchanged
  }
  SECTION("twist (both spheres spin about the normal)") {
    const Vec3 ft0(0, 0.4 * 0.5 * kn * delta * tan_phi, 0);
    Vec3 ft = ft0, np(1, 0, 0);
    const Vec3 xa(-R + 0.5 * delta, 0, 0), xb = -xa, w(Omega, 0, 0);
    for (int s = 1; s <= nsteps; ++s)
      dem::contact_law<true>(xa, xb, w.cross(xa), w.cross(xb), w, w, R, R, kn, kn, kt, kt, dt,
                             tan_phi, ft, np);
    const Vec3 expect = Eigen::AngleAxisd(Omega * dt * nsteps, Vec3(1, 0, 0)) * ft0;
    CHECK((ft - expect).norm() < 1e-4 * ft0.norm());
    CHECK(ft.norm() == Approx(ft0.norm()).epsilon(1e-9));
  }
}

TEST_CASE("critical time step of a two-sphere system is sqrt(m/K) (METHODS 2.2)", "[dem]") {
  const double R = 1e-3, delta = 1e-4 * R;
  State s = empty_state(Vec3::Constant(-0.01), Vec3::Constant(0.01));
  add_particle(s, Vec3(-R + 0.5 * delta, 0, 0), R);
  add_particle(s, Vec3(R - 0.5 * delta, 0, 0), R);
  const double m = sphere_mass(s, R), kn = s.material.kn_over_d * 2 * R, Kn = 0.5 * kn;
  SECTION("frictionless: translational normal dof only") {
    dem::Simulation sim(s);
    CHECK(sim.critical_dt() == Approx(std::sqrt(m / Kn)).epsilon(1e-12));
    CHECK(sim.dt() == Approx(s.material.dt_safety * std::sqrt(m / Kn)).epsilon(1e-12));
    CHECK(sim.dt_rule() == dem::DtRule::contacts);
  }
  SECTION("frictional: rotational dof I/(K_t l^2) also counts") {
    s.material.friction_deg = 35;
    dem::Simulation sim(s);
    const double Kt = s.material.kt_over_kn * Kn, l = R - 0.5 * delta, I = 0.4 * m * R * R;
    const double expected = std::min(std::sqrt(m / Kn), std::sqrt(I / (Kt * l * l)));
    CHECK(sim.critical_dt() == Approx(expected).epsilon(1e-12));
  }
  SECTION("frictional, radii grown after the last pair pass: its lever arms, the new masses") {
    // the lever arm of a contact is the one its pair pass made (r - delta / 2 with that pass's
    // r and delta), as the law's record says, while m, I and the stiffnesses follow set_radii
    const double delta0 = 1e-2 * R; // approaching at 1 m/s: still touching after one step
    s.pos[0].x() = -R + 0.5 * delta0;
    s.pos[1].x() = R - 0.5 * delta0;
    s.vel[0].x() = 1.0;
    s.vel[1].x() = -1.0;
    s.material.friction_deg = 35;
    dem::Simulation sim(s);
    sim.step(1); // a pair pass at the positions after one step
    const std::vector<Vec3> x = sim.state().pos;
    const double delta1 = 2 * R - (x[1] - x[0]).norm();
    REQUIRE(delta1 > 0.0);
    const double R2 = 1.01 * R;
    sim.set_radii({R2, R2});
    const double m2 = sphere_mass(s, R2), I2 = 0.4 * m2 * R2 * R2;
    const double Kn2 = 0.5 * s.material.kn_over_d * 2 * R2, Kt2 = s.material.kt_over_kn * Kn2;
    const double l = R - 0.5 * delta1;
    const double expected = std::min(std::sqrt(m2 / Kn2), std::sqrt(I2 / (Kt2 * l * l)));
    CHECK(sim.critical_dt() == Approx(expected).epsilon(1e-12));
  }
  SECTION("no contact: P-wave estimate sqrt(m/k_n)") {
    s.pos[1].x() += 0.1 * R;
    dem::Simulation sim(s);
    CHECK(sim.critical_dt() == Approx(std::sqrt(m / kn)).epsilon(1e-12));
    CHECK(sim.dt_rule() == dem::DtRule::pwave);
  }
}

TEST_CASE("the rule's time step is stable: leapfrog's limit 2/omega is a factor 2 above it",
          "[dem]") {
  // a sphere pressed between two fixed walls, frictionless and undamped: a mass on two
  // springs K_w = k_n/2 (the wall counts as a sphere of the same stiffness in series),
  // omega = sqrt(k_n/m). Leapfrog is stable for dt < 2/omega = 2 sqrt(m/k_n); the rule
  // (METHODS 2.2) gives sqrt(m / sum K) = sqrt(m/k_n), half of it.
  const double R = 1e-3, delta = 1e-3 * R;
  State s = empty_state(Vec3(-R + delta, -0.01, -0.01), Vec3(R - delta, 0.01, 0.01));
  add_particle(s, Vec3::Zero(), R, Vec3(1e-4, 0, 0)); // amplitude << delta: always in contact
  s.material.damping = 0.0;
  s.material.friction_deg = 0.0;
  const double m = sphere_mass(s, R), kn = s.material.kn_over_d * 2 * R;
  const double limit = 2.0 * std::sqrt(m / kn);
  CHECK(dem::Simulation(s).critical_dt() == Approx(0.5 * limit).epsilon(1e-12));
  const double a0 = 1e-4 / std::sqrt(kn / m); // the amplitude v0/omega of the exact motion
  // largest |x| over 2000 steps at dt = f * limit, as a multiple of a0 (inf: blew up)
  auto amplitude = [&](double f) {
    dem::Options o;
    o.fixed_dt = f * limit;
    dem::Simulation sim(s, o);
    double worst = 0.0;
    try {
      for (int k = 0; k < 2000; ++k) {
        sim.step(1);
        worst = std::max(worst, std::abs(sim.positions()[0].x()) / a0);
      }
    } catch (const NumericalError&) {
      return std::numeric_limits<double>::infinity();
    }
    return worst;
  };
  REQUIRE(s.material.dt_safety == 0.8);
  const double rule = amplitude(0.4), below = amplitude(0.97), above = amplitude(1.03);
  INFO("max |x|/a0: rule dt " << rule << ", 0.97 limit " << below << ", 1.03 limit " << above);
  // leapfrog keeps a modified energy: its amplitude is a0 / sqrt(1 - (omega dt / 2)^2),
  // omega dt / 2 = f (measured to 4 digits: 1.0911, 4.1135)
  auto leapfrog = [](double f) { return 1.0 / std::sqrt(1.0 - f * f); };
  CHECK(rule == Approx(leapfrog(0.4)).epsilon(0.01));   // the rule's step (alpha 0.8)
  CHECK(below == Approx(leapfrog(0.97)).epsilon(0.01)); // bounded just below the limit
  CHECK(above > 1e3);                                   // and unstable just above it
}

TEST_CASE("energy: conserved without damping over 1e5 steps, decays with damping", "[dem]") {
  // small frictionless packing, compressed by a servo, then walls fixed and random
  // velocities of up to 0.2 m/s: the kinetic energy is a fifth of the total, so that
  // the check measures the integration of collisions, not only the stored elastic energy
  State s0 = random_cloud(4, 0.8e-3, 1.0e-3, 2.0e-3, 11);
  s0.material.damping = 0.3;
  dem::Options fast; // preparation only: close the cloud fast (no quasi-static cap)
  fast.servo_max_inertia = 0;
  dem::Simulation prep(s0, fast);
  for (int k = 0; k < 3; ++k)
    prep.set_stress_target(k, 50e3);
  prep.step(5000);
  State s = prep.state();
  for (int k = 0; k < 3; ++k)
    s.box.control[k] = AxisControl::fixed;
  s.material.damping = 0.0;
  Rng rng(3);
  for (auto& v : s.vel)
    v = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * 0.2;
  auto energy = [](const dem::Simulation& sim) {
    return sim.kinetic_energy_synchronized() + sim.elastic_energy();
  };
  // largest |E - E0| over 1e5 steps (every 1000), as a fraction of the initial kinetic energy
  auto drift = [&](double alpha) {
    State t = s;
    t.material.dt_safety = alpha;
    dem::Simulation sim(t);
    const double e0 = energy(sim), ke0 = sim.kinetic_energy_synchronized();
    REQUIRE(sim.contact_count() + sim.wall_contact_count() > 60);
    REQUIRE(ke0 > 0.1 * e0);
    double worst = 0.0;
    for (int k = 0; k < 100; ++k) {
      sim.step(1000);
      worst = std::max(worst, std::abs(energy(sim) - e0) / ke0);
    }
    CHECK(sim.steps_done() - prep.steps_done() == 100000);
    return worst;
  };
  // Leapfrog gains energy at each contact onset (the linear spring's kink), an error that
  // falls steeply with dt. Measured here over 1e5 steps, as a fraction of E0 = KE0 +
  // elastic: alpha 0.5 +24 %, 0.25 0.75 %, 0.125 0.11 %; with velocities of 2 mm/s
  // (near-static) 0.07 % at 0.5, 1.8 % at 0.8. Collisional scenes need small alpha or
  // damping; METHODS 7 reports this knob.
  const double d_fine = drift(0.125), d_coarse = drift(0.25);
  INFO("energy drift / KE0: alpha 0.125 " << d_fine << ", alpha 0.25 " << d_coarse);
  CHECK(d_fine < 0.01);           // conserved within 1 % of the kinetic energy
  CHECK(d_coarse > 2.0 * d_fine); // and the drift is integration error: it falls with dt
  // with damping: the total never grows and the kinetic energy decays
  s.material.damping = 0.3;
  s.material.dt_safety = 0.5;
  dem::Simulation damped(s);
  const double e0 = energy(damped), ke0 = damped.kinetic_energy_synchronized();
  double last = e0;
  for (int k = 0; k < 20; ++k) {
    damped.step(1000);
    CHECK(energy(damped) <= last + 1e-6 * e0); // never grows (checked every 1000 steps)
    last = energy(damped);
  }
  CHECK(last < e0);
  INFO("KE " << damped.kinetic_energy_synchronized() << " from " << ke0);
  CHECK(damped.kinetic_energy_synchronized() < 1e-2 * ke0);
}

TEST_CASE("simple cubic lattice follows its analytic isotropic stress-strain relation", "[dem]") {
  // n^3 spheres of radius R touching each other and the walls; every contact
  // (particle or wall) has stiffness k_n/2, so a chain of n spheres has n+1 springs:
  // sigma = (k_n/D) n eps / (2 (n + 1) (1 - eps)^2)
  const int n = 4;
  const double R = 1e-3;
  State s = empty_state(Vec3::Zero(), Vec3::Constant(2 * n * R));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        add_particle(s, Vec3((2 * i + 1) * R, (2 * j + 1) * R, (2 * k + 1) * R), R);
  s.material.friction_deg = 35;
  s.material.damping = 0.3;
  dem::Simulation sim(s);
  const double rate = 0.5;
  double eps_target = 0.0;
  for (double eps : {2e-4, 5e-4, 1e-3}) {
    for (int k = 0; k < 3; ++k)
      sim.set_strain_rate(k, rate);
    const auto steps =
        static_cast<std::int64_t>(std::llround((eps - eps_target) / (rate * sim.dt())));
    sim.step(steps);
    eps_target = eps;
    for (int k = 0; k < 3; ++k)
      sim.fix_axis(k);
    stage::EquilibriumCriteria c;
    c.unbalanced_tol = 1e-4;
    const auto rep = stage::run_until_equilibrium(sim, c, 200000);
    REQUIRE(rep.converged);
    const Vec3 e = sim.strain(), sig = sim.wall_stress();
    for (int k = 0; k < 3; ++k) {
      const double analytic =
          s.material.kn_over_d * n * e[k] / (2.0 * (n + 1) * std::pow(1 - e[k], 2));
      CHECK(sig[k] == Approx(analytic).epsilon(0.01)); // within 1 %
    }
  }
}

TEST_CASE("stress servo reaches 100 kPa and homogenised stress equals wall stress (1 %)", "[dem]") {
  State s = random_cloud(6, 0.8e-3, 1.2e-3, 3.0e-3, 5, 0.3, 0.4e-3);
  s.material.friction_deg = 20;
  s.material.damping = 0.3;
  dem::Simulation sim(s);
  REQUIRE(compact_small(sim).converged);
  CHECK(sim.friction() == 35.0);
  const Vec3 sw = sim.wall_stress();
  const Mat3 sh = measure::homogenised_stress(sim.state()).total; // METHODS 4
  for (int k = 0; k < 3; ++k) {
    CHECK(sw[k] == Approx(100e3).epsilon(0.01));
    CHECK(sh(k, k) == Approx(sw[k]).epsilon(0.01));
  }
  CHECK(sim.unbalanced_force_ratio() < 0.01);
}

TEST_CASE("stiff case kappa = 1e6 stays stable and equilibrates", "[dem]") {
  const int n = 4;
  const double R = 1e-3;
  State s = empty_state(Vec3::Zero(), Vec3::Constant(2 * n * R * 1.001));
  Rng rng(9);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        add_particle(s,
                     Vec3((2 * i + 1) * R, (2 * j + 1) * R, (2 * k + 1) * R) * 1.001 +
                         Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * 1e-6,
                     R * rng.uniform(0.98, 1.0));
  s.material.kn_over_d = 1e11; // kappa = (k_n/D)/p = 1e6 at 100 kPa
  s.material.friction_deg = 35;
  s.material.damping = 0.3;
  dem::Simulation sim(s);
  for (int k = 0; k < 3; ++k)
    sim.set_stress_target(k, 100e3);
  const auto rep = stage::run_until_equilibrium(sim, {}, 400000);
  CHECK(rep.converged);
  for (int k = 0; k < 3; ++k)
    CHECK(sim.wall_stress()[k] == Approx(100e3).epsilon(0.01));
}

TEST_CASE("health checks name the particle and the step", "[dem]") {
  State s = empty_state(Vec3::Constant(-0.01), Vec3::Constant(0.01));
  add_particle(s, Vec3(-0.85e-3, 0, 0), 1e-3);
  add_particle(s, Vec3(0.85e-3, 0, 0), 1e-3); // 30 % overlap
  s.id = {41, 42};
  dem::Simulation sim(s);
  REQUIRE_THROWS_AS(sim.step(1), NumericalError);
  try {
    dem::Simulation again(s);
    again.step(1);
    FAIL("no health-check error");
  } catch (const NumericalError& e) {
    // e.g. "dem: step 0: particle id 41 (index 0, ...): kinetic energy blow-up: ..."
    const std::string m = e.what();
    INFO(m);
    CHECK((m.find("particle id 41 (") != std::string::npos ||
           m.find("particle id 42 (") != std::string::npos));
    CHECK(m.find("step 0:") != std::string::npos);
  }
  State t = empty_state(Vec3::Constant(-0.01), Vec3::Constant(0.01));
  add_particle(t, Vec3(0, 0, 0), 1e-3, Vec3(std::nan(""), 0, 0));
  CHECK_THROWS_AS(dem::Simulation(t), InputError);
  // the overlap check itself (no blow-up: a tiny time step), and the reported overlap
  State u = empty_state(Vec3::Constant(-0.01), Vec3::Constant(0.01));
  add_particle(u, Vec3(-0.85e-3, 0, 0), 1e-3);
  add_particle(u, Vec3(0.85e-3, 0, 0), 1e-3); // overlap 0.3 of the radius
  dem::Options o;
  o.fixed_dt = 1e-10;
  dem::Simulation ok(u, o); // under the default limit (0.9)
  CHECK(ok.max_relative_overlap() == Approx(0.3).epsilon(1e-9));
  ok.step(1);
  // a pinched fine at 0.6 of its radius (the old limit 0.5 stopped quasi-static shears) runs;
  // 0.95, nearly the interpenetration the state reader refuses (1.0), stops
  for (const auto& [gap, stops] : {std::pair{0.7e-3, false}, std::pair{0.525e-3, true}}) {
    State v = empty_state(Vec3::Constant(-0.01), Vec3::Constant(0.01));
    add_particle(v, Vec3(-gap, 0, 0), 1e-3);
    add_particle(v, Vec3(gap, 0, 0), 1e-3);
    dem::Simulation sv(v, o);
    CHECK(sv.max_relative_overlap() == Approx(2.0 - 2.0 * gap / 1e-3).epsilon(1e-9));
    if (stops)
      CHECK_THROWS_AS(sv.step(1), NumericalError);
    else
      CHECK_NOTHROW(sv.step(1));
  }
  CHECK(dem::overlap_warning(0.5).empty());
  CHECK(dem::overlap_warning(0.6).find("0.60 of the smaller radius") != std::string::npos);
  o.max_overlap = 0.2;
  dem::Simulation strict(u, o);
  try {
    strict.step(1);
    FAIL("no overlap error");
  } catch (const NumericalError& e) {
    CHECK(std::string(e.what()).find("overlap 0.3") != std::string::npos);
  }
  add_particle(t, Vec3(0.005, 0, 0), 1e-3);
  t.vel[0] = Vec3(1e3, 0, 0); // moves far more than 0.1 R in one step
  dem::Simulation fast(t);
  CHECK_THROWS_AS(fast.step(1), NumericalError);
}

TEST_CASE("servo walls without contact advance at the quasi-static speed cap (METHODS 2.3, "
          "2.4)",
          "[dem]") {
  // two spheres of radius R and 3R far from the walls; the servo on axis 0 sees no force
  // and advances: each wall moves min(servo_max_step R_min, L/2 eps_dot(I_max) dt) per step
  const double R = 1e-3;
  State s = empty_state(Vec3(-0.05, -0.02, -0.02), Vec3(0.05, 0.02, 0.02));
  add_particle(s, Vec3(-0.004, 0, 0), R);
  add_particle(s, Vec3(0.004, 0, 0), 3 * R);
  const double m_mean = 0.5 * (sphere_mass(s, R) + sphere_mass(s, 3 * R));
  const double d_mean = 0.5 * (2 * R + 6 * R);
  for (double imax : {1e-3, 1e-4, 0.0}) {
    dem::Options o;
    o.servo_max_inertia = imax;
    o.fixed_dt = 1e-6;
    dem::Simulation sim(s, o);
    sim.set_stress_target(0, 100e3);
    const double L = sim.box().size()[0], lo = sim.box().lo[0];
    sim.step(1);
    const double moved = sim.box().lo[0] - lo; // lower wall (rounding ~1e-17 m)
    const double by_step = o.servo_max_step * R;
    const double by_inertia =
        0.5 * L * 1e-6 * dem::strain_rate_for_inertia(imax, m_mean, d_mean, 100e3);
    const double expected = imax > 0 ? std::min(by_step, by_inertia) : by_step;
    CHECK(moved == Approx(expected).epsilon(1e-4)); // the alternatives differ 10-1000x
  }
  // with a strain-controlled axis faster than that, the servo may follow at twice its rate
  {
    dem::Options o;
    o.fixed_dt = 1e-6;
    dem::Simulation sim(s, o);
    const double fast = 5.0 * dem::strain_rate_for_inertia(1e-3, m_mean, d_mean, 100e3);
    sim.set_strain_rate(1, fast);
    sim.set_stress_target(0, 100e3);
    const double L = sim.box().size()[0], lo = sim.box().lo[0];
    sim.step(1);
    const double expected = std::min(o.servo_max_step * R, 0.5 * L * 1e-6 * 2.0 * fast);
    CHECK(sim.box().lo[0] - lo == Approx(expected).epsilon(1e-4));
  }
}

TEST_CASE("density scaling: fines get the time step of F r_min, larger particles unchanged, "
          "statics unchanged (METHODS 2.2)",
          "[dem]") {
  const double R = 1e-3;
  // two equal smallest spheres in contact: scaled by F^2, so dt_crit grows by exactly F
  State s = empty_state(Vec3::Constant(-0.02), Vec3::Constant(0.02));
  add_particle(s, Vec3(-0.999 * R, 0, 0), R);
  add_particle(s, Vec3(0.999 * R, 0, 0), R);
  dem::Options o1, o3;
  o3.density_scaling = 3.0;
  const double d1 = dem::Simulation(s, o1).critical_dt(), d3 = dem::Simulation(s, o3).critical_dt();
  CHECK(d3 / d1 == Approx(3.0).epsilon(1e-12));
  // the simulated masses: (F r_min / r)^2 below F r_min, unchanged from it up
  {
    State m = empty_state(Vec3::Constant(-0.05), Vec3::Constant(0.05));
    for (double k : {1.0, 2.0, 3.0, 4.0})
      add_particle(m, Vec3(0.01 * k - 0.025, 0, 0), k * R);
    const dem::Simulation sm(m, o3);
    const auto& ms = sm.simulated_masses();
    for (int i = 0; i < 4; ++i) {
      const double k = i + 1.0, scale = k < 3.0 ? (3.0 / k) * (3.0 / k) : 1.0;
      CHECK(ms[i] == Approx(sphere_mass(m, k * R) * scale).epsilon(1e-12));
    }
  }
  // a pair of spheres of radius 4R >= F r_min collides exactly as without scaling
  State t = empty_state(Vec3::Constant(-0.05), Vec3::Constant(0.05));
  add_particle(t, Vec3(0, 0.03, 0), R); // the smallest, far away
  add_particle(t, Vec3(-4.002 * R, 0, 0), 4 * R, Vec3(0.05, 0, 0));
  add_particle(t, Vec3(4.002 * R, 0, 0), 4 * R, Vec3(-0.05, 0, 0));
  o1.fixed_dt = o3.fixed_dt = 1e-7;
  dem::Simulation a(t, o1), b(t, o3);
  a.step(3000);
  b.step(3000);
  CHECK(a.positions()[1] == b.positions()[1]); // bit-identical
  CHECK(a.velocities()[2] == b.velocities()[2]);
  // statics: the forces of an equilibrated packing do not depend on the masses, and it
  // stays in equilibrium at F = 4
  State u = random_cloud(6, 0.8e-3, 1.2e-3, 3.0e-3, 5, 0.3, 0.4e-3);
  u.material.friction_deg = 20;
  u.material.damping = 0.3;
  dem::Simulation prep(u);
  REQUIRE(compact_small(prep).converged);
  const State eq = prep.state();
  dem::Options o4;
  o4.density_scaling = 4.0;
  dem::Simulation plain(eq), scaled(eq, o4);
  CHECK(scaled.dt() > 1.5 * plain.dt()); // the fines set the time step
  scaled.step(2000);
  for (int k = 0; k < 3; ++k)
    CHECK(scaled.wall_stress()[k] == Approx(100e3).epsilon(0.01));
  CHECK(scaled.unbalanced_force_ratio() < 0.01);
  // the servo holds the wall stress, and near equilibrium the total homogenised stress
  // equals it: check the inside instead. The particle-particle part of the homogenised
  // stress (METHODS 4; the wall contacts left out) after 2000 scaled steps equals that of
  // the same 2000 steps without scaling, every component within 1 % of p, and stays within
  // 2 % of the starting state, itself equilibrated to 1 % (measured 0.43 % and 1.06 %)
  plain.step(2000);
  const Mat3 h0 = measure::homogenised_stress(eq).interior();
  const Mat3 hs = measure::homogenised_stress(scaled.state()).interior();
  const Mat3 hp = measure::homogenised_stress(plain.state()).interior();
  const double p = h0.trace() / 3;
  REQUIRE(p > 0.5 * 100e3); // the particle contacts carry most of the stress
  INFO("interior sigma_h: equilibrium\n" << h0 << "\nscaled\n" << hs << "\nplain\n" << hp);
  CHECK((hs - h0).cwiseAbs().maxCoeff() < 0.02 * p);
  CHECK((hs - hp).cwiseAbs().maxCoeff() < 0.01 * p);
}

TEST_CASE("unbalanced force ratio: over particles with two or more contacts (rattlers and "
          "floating fines left out)",
          "[dem]") {
  // wall x_lo | A - B - C (a rattler: one contact), D floating. Counts: A 2 (wall, B),
  // B 2, C 1, D 0. Resultants along x: A fw - f1, B f1 - f2, C f2, D 0.
  const double R = 1e-3;
  State s = empty_state(Vec3(0, -0.01, -0.01), Vec3(0.02, 0.01, 0.01));
  s.material.friction_deg = 0;
  add_particle(s, Vec3(0.9990 * R, 0, 0), R);            // A: overlaps the wall by 1e-3 R
  add_particle(s, Vec3((0.9990 + 1.9970) * R, 0, 0), R); // B: A-B overlap 3e-3 R
  add_particle(s, Vec3((0.9990 + 3.9930) * R, 0, 0), R); // C: B-C overlap 4e-3 R
  add_particle(s, Vec3(0.015, 0.005, 0.005), 0.5 * R);   // D: floating
  dem::Simulation sim(s);
  const State st = sim.state();
  double fw = 0, f1 = 0, f2 = 0;
  for (const Contact& c : st.contacts) {
    if (c.b < 0)
      fw = c.fn;
    else if (std::min(c.a, c.b) == 0)
      f1 = c.fn;
    else
      f2 = c.fn;
  }
  REQUIRE(st.contacts.size() == 3);
  REQUIRE(fw > 0);
  REQUIRE(f2 > f1); // the overlaps differ: no particle is balanced
  const double mean_contact = (fw + f1 + f2) / 3;
  const double active = (std::abs(fw - f1) + std::abs(f1 - f2)) / 2 / mean_contact;
  const double all = (std::abs(fw - f1) + std::abs(f1 - f2) + f2) / 4 / mean_contact;
  CHECK(sim.unbalanced_force_ratio() == Approx(active).epsilon(1e-12));
  CHECK(sim.unbalanced_force_ratio_all() == Approx(all).epsilon(1e-12)); // METHODS 2.4 literal
  // adding floating fines dilutes the literal measure, not the equilibrium measure
  State s2 = s;
  for (int k = 0; k < 6; ++k)
    add_particle(s2, Vec3(0.012 + 0.0012 * k, -0.005, 0.0), 0.5 * R);
  dem::Simulation sim2(s2);
  CHECK(sim2.unbalanced_force_ratio() == Approx(active).epsilon(1e-12));
  CHECK(sim2.unbalanced_force_ratio_all() == Approx(all * 4 / 10).epsilon(1e-12));
}

TEST_CASE("rigidity check: kappa and the pinched-fine overlap of METHODS 1.3", "[dem]") {
  // the study's material: kappa = 2.5e8 / 1e5 = 2500, Gr 3 (d 1 mm, D 12 mm)
  const dem::RigidityCheck c = dem::check_rigidity(2.5e8, 1e5, 1e-3, 12e-3);
  CHECK(c.kappa == Approx(2500).epsilon(1e-12));
  CHECK(c.fine_overlap == Approx(2.0 * 144 / 2500).epsilon(1e-12));
  CHECK_FALSE(c.refuse);
  CHECK(c.message.empty());
  // the exact static overlap of a fine (d) pinched by the force p D^2 between two grains
  // (D): springs in series, k_n = (k_n/D) * diameter (METHODS 2.1); the estimate takes the
  // fine's spring alone, so the exact overlap is the estimate times (1 + d/D)
  const double kd = 2.5e8, d = 1e-3, D = 12e-3, p = 1e5;
  const double K = dem::series_stiffness(kd * d, kd * D);
  const double exact = (p * D * D / K) / (0.5 * d);
  CHECK(exact == Approx(c.fine_overlap * (1 + d / D)).epsilon(1e-12));
  // refused when the fine would overlap its radius, warned when soft or very stiff
  CHECK(dem::check_rigidity(2.5e7, 1e5, 1e-3, 12e-3).refuse);              // estimate 1.15
  const dem::RigidityCheck w = dem::check_rigidity(5e7, 1e5, 1e-3, 12e-3); // 0.58
  CHECK_FALSE(w.refuse);
  CHECK_FALSE(w.message.empty());
  CHECK_FALSE(dem::check_rigidity(2.5e11, 1e5, 1e-3, 12e-3).message.empty()); // 2.5e6
  // a monodisperse soft material is refused only when even its own grains would fail
  CHECK_FALSE(dem::check_rigidity(2.5e6, 1e5, 1e-3, 1e-3).refuse); // estimate 0.08
}

TEST_CASE("triaxial rows carry the homogenised vs wall mismatch", "[dem][shear]") {
  State s = random_cloud(5, 0.8e-3, 1.2e-3, 3.0e-3, 11, 0.3, 0.4e-3);
  s.material.friction_deg = 20;
  dem::Simulation sim(s);
  REQUIRE(compact_small(sim).converged);
  const State st = sim.state();
  const double want = measure::homogenised_vs_wall_mismatch(measure::homogenised_stress(st).total,
                                                            sim.wall_stress());
  REQUIRE(std::isfinite(want));
  Series rows;
  stage::record_row(rows, sim, st, Vec3::Zero(), 0.01);
  const auto at = [](const Series& x) {
    return static_cast<std::size_t>(
        std::find(x.names.begin(), x.names.end(), "homogenised_vs_wall_mismatch") -
        x.names.begin());
  };
  REQUIRE(at(rows) < rows.names.size());
  CHECK(rows.columns[at(rows)] == std::vector<double>{want});
}

TEST_CASE("PairArrays gathered carries every field of the source entry and zeroes new pairs",
          "[dem]") {
  dem::PairArrays p;
  std::size_t fields = 0;
  dem::PairArrays::each_member([&](auto) { ++fields; });
  CHECK(fields == 4); // a b rec (ft n fn delta) live
  for (int k = 0; k < 3; ++k) {
    p.a.push_back(k);
    p.b.push_back(10 + k);
    p.rec.push_back(dem::PairRec{Vec3(k, 1, 2), Vec3(0, k, 1), 1.5 * k, 0.25 * k});
    p.live.push_back(1);
  }
  const dem::PairArrays q = p.gathered({2, -1, 0});
  REQUIRE(q.size() == 3);
  dem::PairArrays::each_member([&](auto m) { CHECK((q.*m).size() == 3); });
  CHECK(q.a == std::vector<std::int32_t>{2, 0, 0});
  CHECK(q.b == std::vector<std::int32_t>{12, 0, 10});
  CHECK(q.rec[0].ft == Vec3(2, 1, 2));
  CHECK(q.rec[1].ft == Vec3::Zero());
  CHECK(q.rec[1].n == Vec3::Zero());
  CHECK(q.rec[2].n == Vec3(0, 0, 1));
  CHECK(q.live == std::vector<std::uint8_t>{1, 0, 1});
  for (int k = 0; k < 3; ++k) {
    CHECK(q.rec[k].fn == std::vector<double>{3.0, 0.0, 0.0}[k]);
    CHECK(q.rec[k].delta == std::vector<double>{0.5, 0.0, 0.0}[k]);
  }
  CHECK(p.gathered({}).size() == 0);
}
