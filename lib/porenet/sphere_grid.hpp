#pragma once
// Hierarchical grid over the solid spheres (one uniform grid per radius level, cell =
// twice the level's largest radius; Ogarko & Luding 2012), for the "cuts no other
// sphere" queries of METHODS 6.2 and 6.4 at large size ratios. Internal to lib/porenet.
#include "porenet/inscribed.hpp"
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace erodem::porenet::detail {

class SphereGrid {
public:
  SphereGrid(const std::vector<Vec3>& pos, const std::vector<double>& rad,
             const std::vector<std::uint8_t>& use)
      : pos_(pos), rad_(rad) {
    double rmin = 1e300, rmax = 0;
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (std::size_t i = 0; i < pos.size(); ++i) {
      if (!use.empty() && !use[i])
        continue;
      rmin = std::min(rmin, rad[i]);
      rmax = std::max(rmax, rad[i]);
      lo = lo.cwiseMin(pos[i]);
      hi = hi.cwiseMax(pos[i]);
    }
    if (rmax <= 0)
      return;
    const int nl = std::max(1, static_cast<int>(std::ceil(std::log2(rmax / rmin) + 1e-12)));
    levels_.resize(nl);
    for (int l = 0; l < nl; ++l) {
      Level& L = levels_[l];
      L.rmax = l == nl - 1 ? rmax : rmin * std::pow(2.0, l + 1);
      L.lo = lo;
      for (int a = 0; a < 3; ++a) {
        L.dim[a] = std::clamp(static_cast<long>((hi[a] - lo[a]) / (2 * L.rmax)) + 1, 1L, 512L);
        L.h[a] = std::max((hi[a] - lo[a]) / L.dim[a], 1e-300) * (1 + 1e-12);
      }
      L.start.assign(L.dim[0] * L.dim[1] * L.dim[2] + 1, 0);
    }
    std::vector<int> lev(pos.size(), -1);
    std::vector<long> cell(pos.size(), -1);
    for (std::size_t i = 0; i < pos.size(); ++i) {
      if (!use.empty() && !use[i])
        continue;
      int l = 0;
      while (l < nl - 1 && rad[i] > levels_[l].rmax)
        ++l;
      lev[i] = l;
      cell[i] = levels_[l].index(pos[i]);
      ++levels_[l].start[cell[i] + 1];
    }
    for (Level& L : levels_) {
      for (std::size_t c = 1; c < L.start.size(); ++c)
        L.start[c] += L.start[c - 1];
      L.items.resize(L.start.back());
      L.fill.assign(L.start.begin(), L.start.end() - 1);
    }
    for (std::size_t i = 0; i < pos.size(); ++i)
      if (lev[i] >= 0) {
        Level& L = levels_[lev[i]];
        L.items[L.fill[cell[i]]++] = static_cast<int>(i);
      }
    // the spheres' data in cell order next to their indices (the queries read cells
    // contiguously instead of gathering pos_/rad_ through the index)
    for (Level& L : levels_) {
      L.sx.resize(L.items.size());
      L.sy.resize(L.items.size());
      L.sz.resize(L.items.size());
      L.sr.resize(L.items.size());
      for (std::size_t e = 0; e < L.items.size(); ++e) {
        const int p = L.items[e];
        L.sx[e] = pos[p].x();
        L.sy[e] = pos[p].y();
        L.sz[e] = pos[p].z();
        L.sr[e] = rad[p];
      }
    }
  }
  /// appends the spheres that the ball b cuts by more than tol (grid order, unsorted)
  void cutting_into(const Ball& b, double tol, std::vector<int>& out) const {
    for (const Level& L : levels_) {
      if (L.items.empty())
        continue; // a radius level without spheres (the gap of a gap-graded soil)
      const double reach = b.r + L.rmax;
      long c0[3], c1[3];
      for (int a = 0; a < 3; ++a) {
        c0[a] = std::clamp(static_cast<long>(std::floor((b.c[a] - reach - L.lo[a]) / L.h[a])), 0L,
                           L.dim[a] - 1);
        c1[a] = std::clamp(static_cast<long>(std::floor((b.c[a] + reach - L.lo[a]) / L.h[a])), 0L,
                           L.dim[a] - 1);
      }
      for (long i = c0[0]; i <= c1[0]; ++i)
        for (long j = c0[1]; j <= c1[1]; ++j)
          for (long k = c0[2]; k <= c1[2]; ++k) {
            const long c = (i * L.dim[1] + j) * L.dim[2] + k;
            for (long e = L.start[c]; e < L.start[c + 1]; ++e) {
              // a sphere farther than r_p + R - tol plus a margin far above the rounding
              // of the exact test cannot pass it: skipped without the square root
              const double dx = b.c.x() - L.sx[e], dy = b.c.y() - L.sy[e], dz = b.c.z() - L.sz[e];
              const double lim = L.sr[e] + b.r - tol + 1e-9 * (L.sr[e] + b.r);
              if (lim <= 0 || dx * dx + dy * dy + dz * dz > lim * lim)
                continue;
              const int p = L.items[e];
              if ((b.c - pos_[p]).norm() - rad_[p] - b.r < -tol)
                out.push_back(p);
            }
          }
    }
  }
  /// true when b cuts some sphere by more than tol
  bool cuts_any(const Ball& b, double tol) const {
    thread_local std::vector<int> c;
    c.clear();
    cutting_into(b, tol, c);
    return !c.empty();
  }
  const Vec3& centre(int i) const { return pos_[i]; }
  double radius(int i) const { return rad_[i]; }
  /// the (at most) k spheres b cuts deepest, deepest first (ties by index), into out
  void deepest(const Ball& b, double tol, std::size_t k, std::vector<int>& out) const {
    out.clear();
    cutting_into(b, tol, out);
    deepest_of(b, tol, k, out);
  }
  /// deepest() from a superset: `in_out` holds (in any order) every sphere that b cuts by
  /// more than tol, and perhaps others; replaced by deepest(b, tol, k)'s answer
  void deepest_of(const Ball& b, double tol, std::size_t k, std::vector<int>& in_out) const {
    thread_local std::vector<std::pair<double, int>> d;
    d.clear();
    for (int i : in_out) {
      const double depth = (b.c - pos_[i]).norm() - rad_[i];
      if (depth - b.r < -tol) // cutting_into's test (the same operations)
        d.emplace_back(depth, i);
    }
    // (depth, index) order: a stable sort by depth of the index-sorted list
    if (d.size() > k) {
      std::partial_sort(d.begin(), d.begin() + static_cast<long>(k), d.end());
      d.resize(k);
    } else {
      std::sort(d.begin(), d.end());
    }
    in_out.resize(d.size());
    for (std::size_t i = 0; i < d.size(); ++i)
      in_out[i] = d[i].second;
  }
  /// the ball shrunk (centre kept) until it cuts no sphere
  Ball shrink(Ball b) const {
    thread_local std::vector<int> c;
    c.clear();
    cutting_into(b, 0.0, c);
    for (int i : c)
      b.r = std::max(0.0, std::min(b.r, (b.c - pos_[i]).norm() - rad_[i]));
    return b;
  }

private:
  struct Level {
    double rmax = 0;
    Vec3 lo = Vec3::Zero();
    double h[3]{};
    long dim[3]{};
    std::vector<long> start, fill;
    std::vector<int> items;
    std::vector<double> sx, sy, sz, sr; // items' centres and radii, in items' order
    long index(const Vec3& x) const {
      long c[3];
      for (int a = 0; a < 3; ++a)
        c[a] = std::clamp(static_cast<long>((x[a] - lo[a]) / h[a]), 0L, dim[a] - 1);
      return (c[0] * dim[1] + c[1]) * dim[2] + c[2];
    }
  };
  const std::vector<Vec3>& pos_;
  const std::vector<double>& rad_;
  std::vector<Level> levels_;
};

} // namespace erodem::porenet::detail
