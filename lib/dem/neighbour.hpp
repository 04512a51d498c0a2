#pragma once
// Neighbour search for polydisperse spheres (DESIGN "Performance shape"): a
// hierarchical grid (Ogarko & Luding 2012). Particles are grouped into levels by
// size (extent 2r + skin, at most a factor 2 within a level); each level has its own
// uniform grid with cells as large as its largest extent. A particle looks for
// partners in its own level (27 neighbouring cells) and in every level of smaller
// particles (the cells its enlarged box covers), so a 12 mm sphere among 1 mm
// spheres scans only the fine cells around it. The result is a Verlet list: every
// pair closer than r_i + r_j + skin, sorted by (a, b) with a < b.
#include "core/state.hpp"
#include <cstdint>
#include <vector>

namespace erodem::dem {

struct PairList {
  std::vector<std::int32_t> a, b; ///< a < b, sorted by a then b
};

/// All pairs with |x_i - x_j| < r_i + r_j + skin. Deterministic (independent of the
/// thread count). `threads` <= 0 uses the OpenMP default.
PairList find_pairs(const std::vector<Vec3>& x, const std::vector<double>& r, double skin,
                    int threads);

/// Reference O(N^2) search (tests only).
PairList find_pairs_brute(const std::vector<Vec3>& x, const std::vector<double>& r, double skin);

} // namespace erodem::dem
