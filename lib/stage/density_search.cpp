#include "stage/density_search.hpp"
#include <cmath>

namespace erodem::stage {

SearchStep search_next(const SearchSetup& s, const std::vector<SearchPoint>& pts) {
  SearchStep r;
  if (pts.empty()) {
    r.next_phi = s.phi_lo;
    return r;
  }
  if (pts.size() == 1) {
    r.next_phi = s.phi_hi;
    return r;
  }
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (std::abs(pts[i].value - s.target) <= s.tol) {
      r.done = r.converged = true;
      r.best = i;
      return r;
    }
  const double f0 = pts[0].value - s.target, f1 = pts[1].value - s.target;
  if (f0 * f1 > 0.0) {
    r.done = r.unreachable = true;
    r.best = std::abs(f0) < std::abs(f1) ? 0 : 1;
    return r;
  }
  if (static_cast<int>(pts.size()) >= s.max_evaluations) {
    r.done = true;
    r.best = pts.size() - 1;
    return r;
  }
  // replay the Illinois iteration over the points to recover the bracket
  double a = pts[0].phi, fa = f0, b = pts[1].phi, fb = f1;
  int side = 0;
  for (std::size_t i = 2; i < pts.size(); ++i) {
    const double c = pts[i].phi, fc = pts[i].value - s.target;
    if (fc * fb > 0.0) {
      b = c;
      fb = fc;
      if (side == -1)
        fa *= 0.5;
      side = -1;
    } else {
      a = c;
      fa = fc;
      if (side == 1)
        fb *= 0.5;
      side = 1;
    }
  }
  double c = (a * fb - b * fa) / (fb - fa);
  if (!(c > std::min(a, b) && c < std::max(a, b)))
    c = 0.5 * (a + b);
  r.next_phi = c;
  return r;
}

} // namespace erodem::stage
