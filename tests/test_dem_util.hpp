#pragma once
// Scene builders shared by the DEM tests.
#include "core/rng.hpp"
#include "core/state.hpp"
#include "dem/simulation.hpp"
#include "stage/compaction.hpp"
#include <cmath>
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

} // namespace erodem::test
