#pragma once
// Packings with exact pore geometry (METHODS 6.4 analytic checks) and a random
// sequential addition packing, shared by the pore-network tests.
#include "core/rng.hpp"
#include "core/state.hpp"
#include <vector>

namespace porenet_fixtures {

using erodem::Vec3;

struct Packing {
  std::vector<Vec3> pos;
  std::vector<double> radius;
  Vec3 lo, hi; // box walls touching the outer spheres
};

inline void close_box(Packing& p) {
  p.lo = p.pos[0];
  p.hi = p.pos[0];
  for (std::size_t i = 0; i < p.pos.size(); ++i) {
    p.lo = p.lo.cwiseMin(p.pos[i] - Vec3::Constant(p.radius[i]));
    p.hi = p.hi.cwiseMax(p.pos[i] + Vec3::Constant(p.radius[i]));
  }
}

/// four mutually touching spheres of radius R (regular tetrahedron of edge 2R)
inline Packing four_touching(double R) {
  Packing p;
  const double a = 2 * R;
  p.pos = {Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a / 2, a * std::sqrt(3.0) / 2, 0),
           Vec3(a / 2, a * std::sqrt(3.0) / 6, a * std::sqrt(2.0 / 3.0))};
  p.radius.assign(4, R);
  close_box(p);
  return p;
}

/// face-centred cubic block of n x n x n unit cells of touching spheres (a = 2 sqrt(2) R)
inline Packing fcc(int n, double R) {
  Packing p;
  const double a = 2 * std::sqrt(2.0) * R;
  for (int i = 0; i <= 2 * n; ++i)
    for (int j = 0; j <= 2 * n; ++j)
      for (int k = 0; k <= 2 * n; ++k)
        if ((i + j + k) % 2 == 0)
          p.pos.emplace_back(i * a / 2, j * a / 2, k * a / 2);
  p.radius.assign(p.pos.size(), R);
  close_box(p);
  return p;
}

/// simple cubic block of n x n x n cubes of touching spheres (spacing 2R)
inline Packing simple_cubic(int n, double R) {
  Packing p;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k)
        p.pos.emplace_back(2 * R * i, 2 * R * j, 2 * R * k);
  p.radius.assign(p.pos.size(), R);
  close_box(p);
  return p;
}

/// random sequential addition of n non-overlapping spheres, radii uniform in
/// [rmin, rmax], in a cube of edge L (a loose random packing), seeded; the first `n_wall`
/// spheres touch the wall z = 0 (a flat wall layer, as a compacted sample has on each wall)
inline Packing rsa(int n, double rmin, double rmax, double L, std::uint64_t seed, int n_wall = 0) {
  erodem::Rng rng(seed);
  Packing p;
  while (static_cast<int>(p.pos.size()) < n) {
    const double r = rng.uniform(rmin, rmax);
    const bool wall = static_cast<int>(p.pos.size()) < n_wall;
    const Vec3 x(rng.uniform(r, L - r), rng.uniform(r, L - r), wall ? r : rng.uniform(r, L - r));
    bool ok = true;
    for (std::size_t i = 0; i < p.pos.size() && ok; ++i)
      ok = (x - p.pos[i]).norm() >= r + p.radius[i];
    if (ok) {
      p.pos.push_back(x);
      p.radius.push_back(r);
    }
  }
  p.lo = Vec3::Zero();
  p.hi = Vec3::Constant(L);
  return p;
}

} // namespace porenet_fixtures
