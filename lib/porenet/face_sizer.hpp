#pragma once
// METHODS 6.4: the constriction sizes of the faces of the triangulation (the largest sphere
// through a face's three spheres, and the disk), cached per face. Internal to lib/porenet.
#include "porenet/network_detail.hpp"
#include <array>
#include <vector>

namespace erodem::porenet::detail {

struct FaceSizer {
  const Triangulation& tri;
  const std::vector<Vec3>& pos;
  const std::vector<double>& rad;
  const Options& opt;
  const SphereGrid& grid;
  std::vector<SolveStats> pst; ///< plane-solver counters per thread
  std::vector<double> r_sphere, r_disk;
  std::vector<Vec3> centre;
  std::vector<double> area;

  FaceSizer(const Triangulation& t, const std::vector<Vec3>& p, const std::vector<double>& r,
            const Options& o, const SphereGrid& g, int nth)
      : tri(t), pos(p), rad(r), opt(o), grid(g), pst(nth), r_sphere(4 * t.n_tets(), -1.0),
        r_disk(4 * t.n_tets(), -1.0), centre(4 * t.n_tets()), area(4 * t.n_tets(), 0.0) {}

  /// sizes of the faces (t, k) of the list not yet computed, in parallel (each face is
  /// independent and writes only its own and its twin's slots: the same for any thread count)
  void compute(const std::vector<std::array<int, 2>>& list);
  SolveStats stats() const {
    SolveStats s;
    for (const SolveStats& x : pst)
      add_solve_stats(s, x);
    return s;
  }

  // METHODS 6.4: sizes of face k of tetrahedron t (cached; the twin face gets the same)
  double size(int t, int k);
};

} // namespace erodem::porenet::detail
