#pragma once
// The loaded cubic lattice, the one copy of the fixture of the stress and micro-structure tests:
// 3x3x3 spheres of radius R in simple cubic order, touching each other and the walls.
#include "core/state.hpp"
#include <algorithm>
#include <vector>

namespace erodem::test {

/// 3x3x3 simple cubic lattice of radius R in the box [0, 6R]^3, touching the walls; particle
/// p = 9 i + 3 j + k at ((2i+1)R, (2j+1)R, (2k+1)R) with id id0 + p, fine when p is in
/// `fines` (13: the centre one), coarse otherwise; every contact (particle-particle and
/// particle-wall) along axis a carries the normal force f[a], no tangential force. The
/// contacts are listed particle by particle, along x, y, z for each.
inline State cubic_lattice(double R, Vec3 f, const std::vector<int>& fines = {13},
                           std::int64_t id0 = 0) {
  State s;
  s.box.lo = Vec3::Zero();
  s.box.hi = Vec3::Constant(6.0 * R);
  s.box.reference_size = s.box.size();
  auto index = [](int i, int j, int k) { return 9 * i + 3 * j + k; };
  s.resize(27);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        const int p = index(i, j, k);
        s.id[p] = id0 + p;
        s.radius[p] = R;
        s.pos[p] = Vec3((2 * i + 1) * R, (2 * j + 1) * R, (2 * k + 1) * R);
        s.fraction[p] = std::find(fines.begin(), fines.end(), p) != fines.end() ? fine : coarse;
        const int ijk[3] = {i, j, k};
        for (int ax = 0; ax < 3; ++ax) {
          int q[3] = {i, j, k};
          q[ax] += 1;
          if (q[ax] < 3)
            s.contacts.push_back(Contact{p, index(q[0], q[1], q[2]), f[ax], Vec3::Zero()});
          if (ijk[ax] == 0)
            s.contacts.push_back(Contact{p, wall_code(2 * ax), f[ax], Vec3::Zero()});
          if (ijk[ax] == 2)
            s.contacts.push_back(Contact{p, wall_code(2 * ax + 1), f[ax], Vec3::Zero()});
        }
      }
  return s;
}

} // namespace erodem::test
