#include "dem/neighbour.hpp"
#include <algorithm>
#include <cmath>
#include <omp.h>

namespace erodem::dem {

namespace {

struct Level {
  double cell = 0.0; // cell edge (m)
  Vec3 origin{0, 0, 0};
  std::array<std::int64_t, 3> dims{1, 1, 1};
  std::vector<std::int32_t> start; // CSR over cells (size ncell + 1)
  std::vector<std::int32_t> items; // particle indices, by cell then index
  std::int64_t cell_of(const Vec3& p, int k) const {
    auto c = static_cast<std::int64_t>(std::floor((p[k] - origin[k]) / cell));
    return std::clamp<std::int64_t>(c, 0, dims[k] - 1);
  }
};

constexpr std::int64_t max_cells_per_level = std::int64_t(1) << 24;

} // namespace

PairList find_pairs(const std::vector<Vec3>& x, const std::vector<double>& r, double skin,
                    int threads) {
  const std::size_t n = r.size();
  PairList out;
  if (n < 2)
    return out;
  const int nt = threads > 0 ? threads : omp_get_max_threads();

  // ---- levels: sorted extents grouped greedily, each group spans at most x2 ----
  std::vector<double> ext(n);
  for (std::size_t i = 0; i < n; ++i)
    ext[i] = 2.0 * r[i] + skin;
  std::vector<double> sorted = ext;
  std::sort(sorted.begin(), sorted.end());
  std::vector<double> level_cell; // upper extent of each level, ascending
  for (std::size_t i = 0; i < n;) {
    const double first = sorted[i];
    std::size_t j = i;
    while (j < n && sorted[j] <= 2.0 * first)
      ++j;
    level_cell.push_back(sorted[j - 1]);
    i = j;
  }
  const int nl = static_cast<int>(level_cell.size());
  std::vector<std::int8_t> lev(n);
  for (std::size_t i = 0; i < n; ++i)
    lev[i] = static_cast<std::int8_t>(
        std::lower_bound(level_cell.begin(), level_cell.end(), ext[i]) - level_cell.begin());

  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  std::vector<Level> levels(nl);
  for (int l = 0; l < nl; ++l) {
    Level& L = levels[l];
    L.cell = level_cell[l];
    // coarser cells when the box would need too many (still correct, only slower)
    for (;;) {
      std::int64_t tot = 1;
      for (int k = 0; k < 3; ++k) {
        L.dims[k] = static_cast<std::int64_t>(std::floor((hi[k] - lo[k]) / L.cell)) + 1;
        tot *= L.dims[k];
      }
      if (tot <= max_cells_per_level)
        break;
      L.cell *= 1.5;
    }
    L.origin = lo;
    const std::int64_t nc = L.dims[0] * L.dims[1] * L.dims[2];
    L.start.assign(nc + 1, 0);
  }
  std::vector<std::int64_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    Level& L = levels[lev[i]];
    cell[i] =
        (L.cell_of(x[i], 0) * L.dims[1] + L.cell_of(x[i], 1)) * L.dims[2] + L.cell_of(x[i], 2);
    ++L.start[cell[i] + 1];
  }
  for (Level& L : levels) {
    for (std::size_t c = 1; c < L.start.size(); ++c)
      L.start[c] += L.start[c - 1];
    L.items.resize(L.start.back());
  }
  {
    std::vector<std::vector<std::int32_t>> fill(nl);
    for (int l = 0; l < nl; ++l)
      fill[l].assign(levels[l].start.begin(), levels[l].start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) // ascending i: items sorted by index within a cell
      levels[lev[i]].items[fill[lev[i]][cell[i]]++] = static_cast<std::int32_t>(i);
  }

  // ---- search: per particle, partners recorded as (min, max) -----------------
  std::vector<std::vector<std::int64_t>> found(nt); // packed (a << 32 | b)
#pragma omp parallel num_threads(nt)
  {
    auto& mine = found[omp_get_thread_num()];
#pragma omp for schedule(static)
    for (std::int64_t ii = 0; ii < static_cast<std::int64_t>(n); ++ii) {
      const auto i = static_cast<std::size_t>(ii);
      const Vec3 xi = x[i];
      const double ri = r[i] + skin;
      auto test = [&](std::int32_t j) {
        const double rr = ri + r[j];
        if ((x[j] - xi).squaredNorm() < rr * rr) {
          const std::int64_t a = std::min<std::int64_t>(ii, j), b = std::max<std::int64_t>(ii, j);
          mine.push_back((a << 32) | b);
        }
      };
      for (int l = 0; l <= lev[i]; ++l) {
        const Level& L = levels[l];
        std::int64_t c0[3], c1[3];
        if (l == lev[i]) {
          for (int k = 0; k < 3; ++k) {
            const std::int64_t c = L.cell_of(xi, k);
            c0[k] = std::max<std::int64_t>(c - 1, 0);
            c1[k] = std::min<std::int64_t>(c + 1, L.dims[k] - 1);
          }
        } else {
          // centres of level-l partners lie within r_i + skin/2 + cell/2 (per axis)
          const double reach = r[i] + 0.5 * skin + 0.5 * L.cell;
          for (int k = 0; k < 3; ++k) {
            c0[k] = L.cell_of(xi - Vec3::Constant(reach), k);
            c1[k] = L.cell_of(xi + Vec3::Constant(reach), k);
          }
        }
        for (std::int64_t cx = c0[0]; cx <= c1[0]; ++cx)
          for (std::int64_t cy = c0[1]; cy <= c1[1]; ++cy)
            for (std::int64_t cz = c0[2]; cz <= c1[2]; ++cz) {
              const std::int64_t c = (cx * L.dims[1] + cy) * L.dims[2] + cz;
              for (std::int32_t q = L.start[c]; q < L.start[c + 1]; ++q) {
                const std::int32_t j = L.items[q];
                if (l == lev[i] && j <= static_cast<std::int32_t>(i))
                  continue;
                test(j);
              }
            }
      }
    }
  }
  // ---- counting sort by a, then each bucket by b (deterministic) --------------
  std::vector<std::int32_t> start(n + 1, 0);
  std::size_t total = 0;
  for (const auto& v : found) {
    total += v.size();
    for (std::int64_t p : v)
      ++start[(p >> 32) + 1];
  }
  for (std::size_t i = 1; i <= n; ++i)
    start[i] += start[i - 1];
  std::vector<std::int64_t> packed(total);
  {
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (const auto& v : found)
      for (std::int64_t p : v)
        packed[fill[p >> 32]++] = p;
  }
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i)
    std::sort(packed.begin() + start[i], packed.begin() + start[i + 1]);
  out.a.resize(total);
  out.b.resize(total);
  for (std::size_t k = 0; k < total; ++k) {
    out.a[k] = static_cast<std::int32_t>(packed[k] >> 32);
    out.b[k] = static_cast<std::int32_t>(packed[k] & 0xffffffff);
  }
  return out;
}

PairList find_pairs_brute(const std::vector<Vec3>& x, const std::vector<double>& r, double skin) {
  PairList out;
  for (std::size_t i = 0; i < r.size(); ++i)
    for (std::size_t j = i + 1; j < r.size(); ++j) {
      const double rr = r[i] + r[j] + skin;
      if ((x[j] - x[i]).squaredNorm() < rr * rr) {
        out.a.push_back(static_cast<std::int32_t>(i));
        out.b.push_back(static_cast<std::int32_t>(j));
      }
    }
  return out;
}

} // namespace erodem::dem
