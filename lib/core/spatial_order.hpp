#pragma once
// The particles of a state in Morton (Z-order) order of their centres: neighbours in space
// become neighbours in memory, so the DEM's pair loops touch cached particles (README
// "Performance"). `generate` writes its cloud in this order, `compact` its compacted state
// (the compaction moves the particles away from the cloud's order).
#include "core/state.hpp"

namespace erodem {

/// Reorders the particles of s along a Morton curve of their centres in s.box (2^21 cells per
/// axis; ties keep their present order). renumber_ids: the ids become 0..N-1 in the new order
/// (a new cloud); else each particle keeps its id. Contacts follow their particles: a pair
/// gets a < b (its tangential force, the one on a, changes sign where a and b swap), and the
/// list is per particle as the DEM writes it (its pairs by ascending partner, then its wall
/// contacts in their present order).
void spatial_order(State& s, bool renumber_ids);

} // namespace erodem
