#include "porenet/triangulation.hpp"
#include "core/error.hpp"
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_cell_base_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <sstream>

namespace erodem::porenet {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<int, K, Vb0>;
using Cb0 = CGAL::Regular_triangulation_cell_base_3<K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<int, K, Cb0>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using Rt = CGAL::Regular_triangulation_3<K, Tds>;
using WP = K::Weighted_point_3;
using P3 = K::Point_3;
} // namespace

struct Triangulation::Impl {
  Rt rt;
  std::vector<Rt::Cell_handle> cells;
};

Triangulation::~Triangulation() = default;
Triangulation::Triangulation(Triangulation&&) noexcept = default;
Triangulation& Triangulation::operator=(Triangulation&&) noexcept = default;

Triangulation::Triangulation(const std::vector<Vec3>& pos, const std::vector<double>& radius,
                             const std::vector<std::uint8_t>& use)
    : impl_(std::make_unique<Impl>()) {
  const std::size_t n = pos.size();
  std::vector<std::pair<WP, int>> pts;
  pts.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!use.empty() && !use[i])
      continue;
    pts.emplace_back(WP(P3(pos[i].x(), pos[i].y(), pos[i].z()), radius[i] * radius[i]),
                     static_cast<int>(i));
  }
  if (pts.size() < 4)
    throw InputError("pore network: " + std::to_string(pts.size()) +
                     " particles; a triangulation needs at least 4 (METHODS 6.1)");
  Rt& rt = impl_->rt;
  rt.insert(pts.begin(), pts.end());
  if (rt.dimension() < 3)
    throw InputError("pore network: the " + std::to_string(pts.size()) +
                     " particle centres are coplanar or collinear (triangulation dimension " +
                     std::to_string(rt.dimension()) + " < 3)");
  // hidden points: duplicates / spheres inside others are bad input; others are reported
  std::vector<std::uint8_t> present(n, 0);
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v)
    present[v->info()] = 1;
  for (const auto& [wp, i] : pts) {
    if (present[i])
      continue;
    const auto v = rt.nearest_power_vertex(wp.point());
    const int j = v->info();
    const double d = (pos[i] - pos[j]).norm();
    const double rmin = std::min(radius[i], radius[j]);
    if (d <= 1e-9 * rmin || d + rmin <= std::max(radius[i], radius[j])) {
      std::ostringstream s;
      s << "pore network: particles " << i << " and " << j
        << (d <= 1e-9 * rmin ? " have coincident centres" : ": one sphere lies inside the other")
        << " (distance " << d << " m, radii " << radius[i] << ", " << radius[j] << " m)";
      throw InputError(s.str());
    }
    hidden.push_back(i);
  }
  // cells
  int t = 0;
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    c->info() = t++;
    impl_->cells.push_back(c);
  }
  vert.resize(t);
  nbr.resize(t);
  for (int k = 0; k < t; ++k) {
    const auto c = impl_->cells[k];
    for (int j = 0; j < 4; ++j) {
      vert[k][j] = c->vertex(j)->info();
      const auto nb = c->neighbor(j);
      nbr[k][j] = rt.is_infinite(nb) ? -1 : nb->info();
    }
  }
}

int Triangulation::locate(const Vec3& p, int hint, bool* inside) const {
  const Rt& rt = impl_->rt;
  if (inside)
    *inside = false;
  if (impl_->cells.empty())
    return -1;
  const Rt::Cell_handle start = hint >= 0 && hint < static_cast<int>(impl_->cells.size())
                                    ? impl_->cells[hint]
                                    : Rt::Cell_handle();
  auto c = rt.locate(WP(P3(p.x(), p.y(), p.z()), 0.0), start);
  const bool in = !rt.is_infinite(c);
  if (!in)
    c = c->neighbor(c->index(rt.infinite_vertex()));
  if (inside)
    *inside = in;
  return c->info();
}

} // namespace erodem::porenet
