#pragma once
// Search of the compaction friction phi_c that gives a target void ratio
// (METHODS 3.2 modes --relative-density and --target-ec): regula falsi with the
// Illinois modification on a bracket [phi_lo, phi_hi] of a value v(phi_c) that
// grows with phi_c (phi_c = 35 deg loosest, 0 densest). Pure function of the
// evaluations so far, so an interrupted search resumes exactly.
#include <optional>
#include <vector>

namespace erodem::stage {

struct SearchPoint {
  double phi = 0.0;   ///< phi_c (deg)
  double value = 0.0; ///< e or e_c obtained with it
};

struct SearchSetup {
  double target = 0.0;
  double tol = 0.0; ///< stop when |value - target| <= tol
  double phi_lo = 0.0, phi_hi = 35.0;
  int max_evaluations = 12;
};

/// Relative density (METHODS 3.2): e = e_max - Dr (e_max - e_min).
inline double void_ratio_for_relative_density(double dr, double e_max, double e_min) {
  return e_max - dr * (e_max - e_min);
}

struct SearchStep {
  bool done = false;        ///< a point within tol exists (or the budget is spent)
  bool converged = false;   ///< done with a point within tol
  bool unreachable = false; ///< target outside [v(phi_lo), v(phi_hi)]
  std::size_t best = 0;     ///< index of the answer among the points (when done)
  double next_phi = 0.0;    ///< phi_c to evaluate next (when not done)
};

/// Given the points evaluated so far (the first two must be phi_lo and phi_hi, known
/// or evaluated), the next phi_c to evaluate, or the answer.
SearchStep search_next(const SearchSetup& s, const std::vector<SearchPoint>& pts);

} // namespace erodem::stage
