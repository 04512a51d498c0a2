#pragma once
// The renumbering of a removal of particles (METHODS 5): the one rule of which particles
// survive and where they go, for a state (erosion::remove_particles) and for the DEM's
// arrays (dem::Simulation::remove_particles).
#include "core/error.hpp"
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace erodem {

/// The survivors keep their order: new_index[i] is the index of particle i after the
/// removal, -1 for a removed particle; `kept` survivors.
struct Renumbering {
  std::vector<std::int64_t> new_index;
  std::size_t kept = 0;
  bool removed(std::size_t i) const { return new_index[i] < 0; }
  /// v[new_index[i]] = v[i] for the survivors, then v holds only them
  template <class V> void compact(V& v) const {
    for (std::size_t i = 0; i < new_index.size(); ++i)
      if (new_index[i] >= 0)
        v[std::size_t(new_index[i])] = v[i];
    v.resize(kept);
  }
};

/// The renumbering of n particles once `indices` are removed (an index given twice is
/// removed once); UsageError "<who>: index out of range" for an index >= n.
inline Renumbering renumbering_after_removal(std::size_t n, const std::vector<std::size_t>& indices,
                                             const std::string& who = "remove_particles") {
  Renumbering r;
  r.new_index.assign(n, 0);
  for (std::size_t i : indices) {
    if (i >= n)
      throw UsageError(who + ": index out of range");
    r.new_index[i] = -1;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (r.new_index[i] >= 0)
      r.new_index[i] = std::int64_t(r.kept++);
  return r;
}

} // namespace erodem
