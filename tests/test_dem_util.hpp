#pragma once
// Scene builders shared by the DEM tests.
#include "core/rng.hpp"
#include "core/state.hpp"
#include "dem/simulation.hpp"
#include "stage/compaction.hpp"
#include <bit>
#include <cmath>
#include <cstdint>
#include <utility>

namespace erodem::test {

inline constexpr double pi = 3.14159265358979323846;

inline State empty_state(const Vec3& lo, const Vec3& hi) {
  State s;
  s.box.lo = lo;
  s.box.hi = hi;
  s.box.reference_size = hi - lo;
  s.material.friction_deg = 0.0;
  s.material.damping = 0.0;
  return s;
}

inline void add_particle(State& s, const Vec3& x, double r, const Vec3& v = Vec3::Zero(),
                         Fraction f = coarse) {
  s.id.push_back(static_cast<std::int64_t>(s.size()));
  s.radius.push_back(r);
  s.pos.push_back(x);
  s.vel.push_back(v);
  s.angvel.push_back(Vec3::Zero());
  s.fraction.push_back(f);
}

inline double sphere_mass(const State& s, double r) {
  return s.material.density * 4.0 / 3.0 * pi * r * r * r;
}

/// n^3 spheres of radii in [rmin, rmax] on a jittered cubic lattice of pitch `pitch`
/// (radii <= pitch/2: no overlap), box around it with a margin.
inline State random_cloud(int n, double rmin, double rmax, double pitch, std::uint64_t seed,
                          double fine_share = 0.0, double rfine = 0.0) {
  Rng rng(seed);
  const double edge = n * pitch;
  State s = empty_state(Vec3::Zero(), Vec3::Constant(edge));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const bool fine_p = rng.uniform() < fine_share;
        const double r = fine_p ? rfine : rng.uniform(rmin, rmax);
        const double play = 0.5 * pitch - r;
        Vec3 x((i + 0.5) * pitch + rng.uniform(-play, play),
               (j + 0.5) * pitch + rng.uniform(-play, play),
               (k + 0.5) * pitch + rng.uniform(-play, play));
        add_particle(s, x, r, Vec3::Zero(), fine_p ? fine : coarse);
      }
  return s;
}

/// The small-cloud compaction shared by the DEM, measure and analyze-micro tests: radii
/// grown by 1.2 with phi_c = 20 deg, then the default servo to 100 kPa and friction reset.
inline stage::CompactionReport compact_small(dem::Simulation& sim) {
  std::vector<double> r0 = sim.radii(), rt = r0;
  for (double& r : rt)
    r *= 1.2;
  stage::CompactionParams p;
  p.phi_c_deg = 20;
  p.growth_steps = 2000;
  p.max_steps = 200000;
  stage::CompactionProgress prog;
  return stage::compact_isotropic(sim, r0, rt, p, prog);
}

/// A contact's identity across states (particle indices change on removal): the ids of
/// its two particles, or the particle's id and the wall code.
inline std::pair<std::int64_t, std::int64_t> contact_key(const State& s, const Contact& c) {
  return {s.id[std::size_t(c.a)], c.b >= 0 ? s.id[std::size_t(c.b)] : c.b};
}

/// bit for bit (also -0 against +0 and NaN payloads)
inline bool bits_equal(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
inline bool bits_equal(const Vec3& a, const Vec3& b) {
  return bits_equal(a[0], b[0]) && bits_equal(a[1], b[1]) && bits_equal(a[2], b[2]);
}

/// positions, velocities, spins, contacts (pair, fn, ft), box, dt and step bit for bit
inline bool same_bits(const State& a, const State& b) {
  if (a.size() != b.size() || a.contacts.size() != b.contacts.size())
    return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!bits_equal(a.pos[i], b.pos[i]) || !bits_equal(a.vel[i], b.vel[i]) ||
        !bits_equal(a.angvel[i], b.angvel[i]))
      return false;
  for (std::size_t c = 0; c < a.contacts.size(); ++c)
    if (a.contacts[c].a != b.contacts[c].a || a.contacts[c].b != b.contacts[c].b ||
        !bits_equal(a.contacts[c].fn, b.contacts[c].fn) ||
        !bits_equal(a.contacts[c].ft, b.contacts[c].ft))
      return false;
  return a.box.lo == b.box.lo && a.box.hi == b.box.hi && bits_equal(a.dt, b.dt) && a.step == b.step;
}

/// A dense frictional packing ready for a drained shear: random_cloud(n, ...) with friction
/// 30 deg and damping 0.3, closed by servo walls at 50 kPa while its radii grow by 12 % (2,000
/// steps, then 3,000 more), then axis 1 strained at 0.5 /s, axes 2 and 3 held at 50 kPa.
inline State dense_sheared_packing(int n, std::uint64_t seed) {
  State s = random_cloud(n, 0.8e-3, 1.2e-3, 2.6e-3, seed, 0.3, 0.4e-3);
  s.material.friction_deg = 30;
  s.material.damping = 0.3;
  std::vector<double> rt = s.radius;
  for (double& r : rt)
    r *= 1.12;
  dem::Options fast; // preparation only: close the cloud fast (no quasi-static cap)
  fast.servo_max_inertia = 0;
  dem::Simulation sim(s, fast);
  for (int k = 0; k < 3; ++k)
    sim.set_stress_target(k, 50e3);
  for (int i = 1; i <= 2000; ++i) {
    sim.set_radii(stage::expansion_radii(s.radius, rt, i, 2000));
    sim.step(1);
  }
  sim.step(3000);
  State st = sim.state();
  st.box.control = {AxisControl::strain, AxisControl::stress, AxisControl::stress};
  st.box.strain_rate = Vec3(0.5, 0, 0);
  st.box.stress_target = Vec3(0, 50e3, 50e3);
  return st;
}

} // namespace erodem::test
