#pragma once
// Internals of build_network (METHODS 6.2-6.4), one concern per file:
//   sphere_grid.hpp    the hierarchical grid of the solid spheres ("cuts no other sphere")
//   maximal_ball.cpp   the inscribed void sphere of a tetrahedron and the feasible maximal ball
//   merge_new.cpp      METHODS 6.3 rules 1-3 with recomputation (criterion "new")
//   merge_shire.cpp    Shire et al. 2016 (criterion "shire")
//   merge_l1.cpp       Reboul 2008 / Seblany 2018 (criterion "l1")
//   face_sizer.cpp     constriction sizes of the faces (METHODS 6.4)
//   network.cpp        the pipeline: triangulation, balls, merging, pores, constrictions,
//                      distributions
// Not part of the library's interface: include only from lib/porenet/*.cpp.
#include "porenet/network.hpp"
#include "porenet/sphere_grid.hpp"
#include <algorithm>
#include <numeric>
#include <vector>

namespace erodem::porenet::detail {

struct UnionFind {
  std::vector<int> p;
  explicit UnionFind(int n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int find(int x) {
    while (p[x] != x)
      x = p[x] = p[p[x]];
    return x;
  }
  bool unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b)
      return false;
    if (a > b)
      std::swap(a, b);
    p[b] = a;
    return true;
  }
};

// METHODS 6.3 relative overlap of two void spheres: gamma = delta / min(d1, d2).
inline double gamma_overlap(const Ball& a, const Ball& b) {
  const double delta = a.r + b.r - (a.c - b.c).norm();
  return delta / (2.0 * std::min(a.r, b.r));
}

inline void walls_into(BallProblem& p, const Options& opt) {
  p.walls = opt.walls;
  p.wall_lo = opt.wall_lo;
  p.wall_hi = opt.wall_hi;
}

template <class IntVec> void sort_unique(IntVec& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

inline void add_solve_stats(SolveStats& a, const SolveStats& b) {
  a.calls += b.calls;
  a.evaluations += b.evaluations;
  a.failures += b.failures;
  a.max_constraints = std::max(a.max_constraints, b.max_constraints);
  a.max_evaluations = std::max(a.max_evaluations, b.max_evaluations);
}

/// Solves the maximal-ball problem, adding every sphere the result cuts (found with
/// the grid) to the constraints and solving again, until the ball cuts nothing.
Ball feasible_max_ball(BallProblem& p, const Ball& seed, const SphereGrid& g, const Options& opt,
                       SolveStats& st);

/// METHODS 6.2: the inscribed void sphere of tetrahedron t. half_free: set true when the
/// sphere cuts no other sphere by more than half the tolerance (tol R / 2: merge_new's
/// cutter list is then empty), false when that was not checked.
Ball tet_inscribed(const Triangulation& tri, int t, const std::vector<Vec3>& pos,
                   const std::vector<double>& radius, const Options& opt, Stats& st,
                   const SphereGrid& grid, bool& half_free);

/// METHODS 6.3 with the "new" criterion: fills net.pores and net.tet_pore. half_free: per
/// tetrahedron, tet_inscribed's flag (or empty).
void merge_new(Network& net, const std::vector<Vec3>& pos, const std::vector<double>& radius,
               const Options& opt, const SphereGrid& grid,
               const std::vector<std::uint8_t>& half_free);
/// Shire et al. 2016: union-find on gamma > gamma_th; fills net.pores and net.tet_pore.
void merge_shire(Network& net, const Options& opt);

struct FaceSizer;
/// Reboul 2008 / Seblany 2018: fills net.pores, net.tet_pore and net.tet_group0.
void merge_l1(Network& net, FaceSizer& fs);

} // namespace erodem::porenet::detail
