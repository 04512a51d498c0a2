#pragma once
// METHODS 6.1: weighted Delaunay (regular) triangulation of sphere centres,
// weights R^2, CGAL Regular_triangulation_3 with the exact-predicates /
// inexact-constructions kernel. The CGAL object is hidden behind a pimpl; the
// result is flat arrays (structure of arrays) indexed by tetrahedron.
#include "core/state.hpp"
#include <array>
#include <memory>
#include <vector>

namespace erodem::porenet {

class Triangulation {
public:
  /// Triangulates the spheres (pos[i], radius[i]) for which use[i] != 0 (use empty =
  /// all). Throws InputError: fewer than 4 spheres, all coplanar (dimension < 3),
  /// coincident centres or a sphere inside another.
  Triangulation(const std::vector<Vec3>& pos, const std::vector<double>& radius,
                const std::vector<std::uint8_t>& use);
  ~Triangulation();
  Triangulation(Triangulation&&) noexcept;
  Triangulation& operator=(Triangulation&&) noexcept;

  std::size_t n_tets() const { return vert.size(); }
  /// sphere (particle) indices of the four vertices of tetrahedron t, positively oriented
  std::vector<std::array<int, 4>> vert;
  /// tetrahedron across the face opposite vertex k; -1 = outside the convex hull
  std::vector<std::array<int, 4>> nbr;
  /// particles requested but not vertices (hidden by larger weights in the regular triangulation)
  std::vector<int> hidden;

  /// Tetrahedron containing p (walk from `hint`, or any when hint < 0). A point
  /// outside the convex hull gets the hull tetrahedron across the hull facet the
  /// walk ended on (and sets *inside false when given). Returns -1 only if the
  /// triangulation is empty.
  int locate(const Vec3& p, int hint = -1, bool* inside = nullptr) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace erodem::porenet
