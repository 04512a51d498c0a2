#pragma once
// Which fines one erosion step removes (METHODS 5). Pure functions of a state:
// the extraction stage (stage/extraction.hpp, the remove-then-restabilise loop) calls them
// each step.
#include "core/rng.hpp"
#include "core/state.hpp"
#include <cstdint>
#include <vector>

namespace erodem::erosion {

enum class Criterion { random, forcechain, moment };
const char* criterion_name(Criterion c);

/// Solid mass of particle i (kg): rho * 4/3 pi r^3.
double particle_mass(const State& s, std::size_t i);

struct Selection {
  std::vector<std::size_t> indices; ///< particle indices to remove, in removal order
  double mass = 0.0;                ///< their total mass (kg)
  double mass_from_skeleton = 0.0;  ///< force-chain only: mass taken from skeleton fines (kg)
  std::size_t n_floating = 0;       ///< force-chain only: removed fines with 0 contacts
};

/// Takes particles from `ordered` until the removed mass reaches `target` (kg): the last
/// particle may overshoot by at most its own mass (METHODS 5).
Selection take_until(const State& s, const std::vector<std::size_t>& ordered, double target);

/// Random extraction: fines in a seeded random order (Fisher-Yates with erodem::Rng).
Selection select_random(const State& s, double target, Rng& rng);

/// Force-chain extraction: loose fines (not in the skeleton, METHODS 4), 0 contacts first,
/// then 1, 2, ... (ties broken by the seeded RNG); when they do not reach the target, skeleton
/// fines with the fewest strong contacts (ties by RNG). Records the mass from the skeleton.
Selection select_forcechain(const State& s, double target, Rng& rng);

/// Internal-moment extraction (Scholtes et al. 2010): fines by increasing mean internal
/// moment m^p = tr(M^p) (METHODS 4); ties by particle id.
Selection select_moment(const State& s, double target);

Selection select(Criterion c, const State& s, double target, Rng& rng);

/// Removes particles (by index) and every contact that involves them; the remaining
/// particles keep their order and ids, contacts are re-indexed.
void remove_particles(State& s, const std::vector<std::size_t>& indices);

/// Total mass of the fines (kg).
double fine_mass(const State& s);

} // namespace erodem::erosion
