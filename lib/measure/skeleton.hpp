#pragma once
// Strong/weak force networks and the solid skeleton / loose fraction (METHODS 4).
#include "core/state.hpp"
#include <cstdint>
#include <vector>

namespace erodem::measure {

/// Mean normal force of the particle-particle contacts (Radjai's threshold,
/// METHODS 4); 0 when there is none (N).
double mean_normal_force(const State& s);

/// METHODS 4 (Radjai): contact k is strong when fn > mean normal force of all
/// particle-particle contacts. Wall contacts are judged with the same threshold.
std::vector<std::uint8_t> strong_contacts(const State& s);

struct SkeletonOptions {
  /// Whether particle-wall contacts count in n_contacts / n_strong (default yes:
  /// a particle pressed against a wall is supported by it; data-schema/analysis.md).
  /// The strong threshold always uses the particle-particle mean only.
  bool count_wall_contacts = true;
};

/// Per-particle classification (METHODS 4), indexed by particle index.
struct SkeletonClass {
  double fn_mean = 0.0;                  ///< strong threshold: mean pp normal force (N)
  std::vector<std::int32_t> n_contacts;  ///< contacts of the particle
  std::vector<std::int32_t> n_strong;    ///< strong contacts of the particle
  std::vector<std::uint8_t> in_skeleton; ///< 1 when n_strong >= 2
  std::vector<std::uint8_t> loose;       ///< 1 when not in the skeleton (includes floating)
  std::vector<std::uint8_t> floating;    ///< 1 when n_contacts == 0 (a subset of loose)
};

SkeletonClass classify_skeleton(const State& s, const SkeletonOptions& opt = {});

} // namespace erodem::measure
