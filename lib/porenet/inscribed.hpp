#pragma once
// METHODS 6.2 (sub-domains) and 6.4 (constrictions): maximal void balls, found exactly by
// sequential linear programming (ball_slp.hpp), or by NLopt (SLSQP, the solver before
// issue 12, kept for comparison; Nelder-Mead for the study's cost). The constraint spheres
// are passed as structure-of-arrays.
#include "porenet/geometry.hpp"
#include <vector>

namespace erodem::porenet {

/// How the inscribed sphere of a merged sub-domain is found (METHODS 6.2).
enum class Optimizer {
  constrained, ///< default: maximise R s.t. |x - x_i| - R_i >= R (exact: sequential LP)
  study,       ///< the study's: minimise f = sum_i | |x - x_i| - (R + R_i) | (NLopt Nelder-Mead)
  slsqp,       ///< the constrained problem by NLopt SLSQP to xtol_rel (the solver before)
};

/// True for the optimizers of the constrained problem (constrained, slsqp).
inline bool is_constrained(Optimizer o) {
  return o != Optimizer::study;
}

/// Solid spheres constraining a void ball, plus optional wall planes.
struct BallProblem {
  std::vector<double> x, y, z, r; ///< constraint spheres (m)
  int n_own = 0;                  ///< the first n_own spheres belong to the sub-domain (study cost)
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero(); ///< bounds of the centre (m)
  bool walls = false;                        ///< also require the ball inside [wall_lo, wall_hi]
  Vec3 wall_lo = Vec3::Zero(), wall_hi = Vec3::Zero();
  void add(const Vec3& c, double rad) {
    x.push_back(c.x());
    y.push_back(c.y());
    z.push_back(c.z());
    r.push_back(rad);
  }
  /// a sphere of the sub-domain itself: counted in n_own, the centre's bounds [lo, hi] grown to
  /// its centre (set to it for the first); add all of them before any add()
  void add_own(const Vec3& c, double rad) {
    lo = n_own == 0 ? c : Vec3(lo.cwiseMin(c));
    hi = n_own == 0 ? c : Vec3(hi.cwiseMax(c));
    add(c, rad);
    ++n_own;
  }
  std::size_t size() const { return r.size(); }
  /// empties the problem, keeping the arrays' capacity (scratch problems reused in loops)
  void clear() {
    x.clear();
    y.clear();
    z.clear();
    r.clear();
    n_own = 0;
    lo = hi = wall_lo = wall_hi = Vec3::Zero();
    walls = false;
  }
};

/// min over constraints of (|x - c_i| - r_i - R) and the wall clearances (m):
/// >= 0 means the ball cuts no sphere and no wall.
double clearance(const BallProblem& p, const Ball& b);
/// The largest radius a ball centred at c may have (clearance with R = 0), >= 0.
double free_radius(const BallProblem& p, const Vec3& c);

/// True when the ball is locked by its active constraints (gap <= act_tol): 0 lies
/// strictly inside a simplex of four of their unit normals, so no move of the centre
/// lets it grow to first order (a strict local maximum of METHODS 6.2's problem).
bool locked(const BallProblem& p, const Ball& b, double act_tol);

struct SolveStats {
  /// solves; evaluations: linear programs (exact solver) or constraint evaluations (NLopt);
  /// failures: NLopt's error returns, or exact climbs stopped at a cap or ended inside a
  /// solid (then climbed again from the own spheres' centroid and the bounds' centre, SLSQP
  /// last)
  long calls = 0, evaluations = 0, failures = 0;
  long max_constraints = 0, max_evaluations = 0; ///< largest problem, most evaluations of one solve
};

/// Maximal ball of METHODS 6.2 from a seed, with the chosen optimizer; tol is the
/// relative tolerance on the variables (NLopt xtol_rel). The constrained result is
/// feasible (radius shrunk to the clearance if the optimizer stopped slightly outside).
Ball max_ball(const BallProblem& p, const Ball& seed, Optimizer opt, double tol, SolveStats& st);

/// A sphere or disk constraint in a plane (METHODS 6.4 constrictions).
struct PlaneProblem {
  Vec3 origin = Vec3::Zero(), e1 = Vec3::UnitX(), e2 = Vec3::UnitY(); ///< plane frame
  std::array<Vec3, 3> tri;        ///< the face triangle (centre restricted to it)
  std::vector<double> s, t, h, r; ///< constraint centres in plane coords, height, radius
};

/// Largest ball centred in the face triangle, within the plane, with clearance
/// |p - c_j| - r_j >= rho for every constraint (h = height above the plane:
/// sphere definition; pass h = 0 and the cut-disk radius for the disk definition).
/// which: slsqp for NLopt SLSQP, anything else for the exact solver.
Ball max_plane_ball(const PlaneProblem& p, const Ball& seed, double tol, SolveStats& st,
                    Optimizer which = Optimizer::constrained);

} // namespace erodem::porenet
