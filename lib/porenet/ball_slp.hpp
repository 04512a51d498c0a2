#pragma once
// METHODS 6.2 / 6.4: the constrained maximal ball solved exactly by sequential linear
// programming. The problem is
//     maximise R  subject to  g_i(x) >= R  (every solid),  linear rows,  lo <= x <= hi,
// with g_i(x) = sqrt(|x - c_i|^2 + h_i^2) - r_i (h_i = 0 for a sphere in space; the height
// above the plane for a sphere seen from a face plane). Each g_i is convex, so its tangent
// plane at the current centre x0 is below it everywhere: the linear program with the
// tangent planes is an inner approximation, its solution is feasible for the true problem
// and never smaller than the current radius (the iteration climbs monotonically). At a
// ball locked by D + 1 solids the step is Newton's on g_i(x) = R for the active ones, so the
// convergence is quadratic and the answer exact to rounding, in a few linear programs of
// D + 1 unknowns solved by a primal active-set method (Bland's rule against cycling).
// Not part of the library's interface: include only from lib/porenet/*.cpp.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace erodem::porenet::detail {

/// Maximise y[N-1] subject to rows G_j . y >= h_j, from a feasible y (N <= 4 unknowns).
/// Exact for a bounded problem; false when it stopped at max_pivots (y is feasible then).
template <int N> class SmallLp {
public:
  using VecN = Eigen::Matrix<double, N, 1>;
  std::vector<VecN> G;
  std::vector<double> h;

  void clear() {
    G.clear();
    h.clear();
    gnorm_.clear();
  }
  void add(const VecN& g, double rhs) {
    G.push_back(g);
    h.push_back(rhs);
    gnorm_.push_back(-1.0);
  }
  /// |G_j|, computed on first use (the ratio test needs it only for rows the move descends;
  /// so solve() writes this cache; rows only through add())
  double gnorm(int j) {
    if (gnorm_[j] < 0.0)
      gnorm_[j] = G[j].norm();
    return gnorm_[j];
  }

  bool solve(VecN& y, int max_pivots = 64) {
    const int m = static_cast<int>(G.size());
    int work[N];
    int nw = 0;
    VecN c = VecN::Zero();
    c[N - 1] = 1.0;
    int pivots = 0;
    for (; pivots < max_pivots; ++pivots) {
      // direction: c projected onto the null space of the working rows
      // orthonormal basis Q of the working rows and G_W = Q T, T upper triangular
      // (modified Gram-Schmidt)
      Eigen::Matrix<double, N, N> Q, T;
      for (int k = 0; k < nw; ++k) {
        VecN q = G[work[k]];
        for (int l = 0; l < k; ++l) {
          T(l, k) = Q.col(l).dot(q);
          q -= T(l, k) * Q.col(l);
        }
        T(k, k) = q.norm();
        Q.col(k) = q / T(k, k);
      }
      VecN p = c;
      for (int l = 0; l < nw; ++l)
        p -= Q.col(l).dot(p) * Q.col(l);
      if (p.norm() > 1e-12) {
        // ratio test: the first row the move along p meets (smallest index on ties)
        double step = std::numeric_limits<double>::infinity();
        int block = -1;
        const double pn = 1e-14 * p.norm();
        for (int j = 0; j < m; ++j) {
          const double gp = G[j].dot(p);
          // gp >= -pn |G_j| (the test without |G_j| where it cannot fail: pn |G_j| >= 0)
          if (gp >= 0.0 || gp >= -pn * gnorm(j))
            continue;
          bool in = false;
          for (int k = 0; k < nw; ++k)
            in = in || work[k] == j;
          if (in)
            continue;
          const double s = std::max(0.0, G[j].dot(y) - h[j]) / -gp;
          if (s < step) {
            step = s;
            block = j;
          }
        }
        if (block < 0)
          return true; // unbounded: cannot happen with bounds on x and one solid
        y += step * p;
        if (nw == N) // cannot happen: p is 0 with N independent rows
          return true;
        work[nw++] = block;
        continue;
      }
      // c lies in the span of the working rows: c = sum nu_k G_k; optimal when every
      // nu_k <= 0, else leave the row of smallest index with nu_k > 0 (Bland)
      // c = G_W nu = Q T nu: nu = T^-1 Q^T c (back substitution)
      double nu[N];
      for (int k = nw - 1; k >= 0; --k) {
        double v = Q.col(k).dot(c);
        for (int l = k + 1; l < nw; ++l)
          v -= T(k, l) * nu[l];
        nu[k] = v / T(k, k);
      }
      int leave = -1;
      for (int k = 0; k < nw; ++k)
        if (nu[k] > 1e-12 && (leave < 0 || work[k] < work[leave]))
          leave = k;
      if (leave < 0)
        return true;
      work[leave] = work[--nw];
    }
    return false;
  }

private:
  std::vector<double> gnorm_; // |G_j|, or -1 before its first use
};

/// The solids and linear rows of a maximal-ball problem in D dimensions (D = 3: a ball in
/// space; D = 2: a disk centre in a face plane).
template <int D> struct SlpProblem {
  using VecD = Eigen::Matrix<double, D, 1>;
  using VecN = Eigen::Matrix<double, D + 1, 1>;
  // solids: g_i(x) = sqrt(|x - c_i|^2 + h2_i) - r_i
  std::vector<VecD> c;
  std::vector<double> h2, r;
  // linear rows L_j . (x, R) >= b_j (walls, triangle edges)
  std::vector<VecN> L;
  std::vector<double> b;
  VecD lo = VecD::Zero(), hi = VecD::Zero(); ///< bounds of the centre

  double clearance(const VecD& x) const {
    double m = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < r.size(); ++i)
      m = std::min(m, std::sqrt((x - c[i]).squaredNorm() + h2[i]) - r[i]);
    for (std::size_t j = 0; j < b.size(); ++j)
      if (L[j][D] != 0.0) // a wall (R coefficient -1); the others bound the centre only
        m = std::min(m, L[j].template head<D>().dot(x) - b[j]);
    return m;
  }
};

struct SlpResult {
  int iterations = 0;  ///< linear programs solved
  bool capped = false; ///< stopped at an iteration or pivot cap (the ball is feasible)
};

/// Climbs from the centre x (clamped into [lo, hi]) to the maximal ball's centre; x is
/// replaced, the radius returned (>= the start's clearance, >= 0). Linear rows must have
/// an R coefficient of -1 (a wall) or 0 (a bound on the centre only): see clearance().
/// tol: the relative step (of the bounds' diagonal) at which the climb stops.
template <int D>
double slp_max_ball(const SlpProblem<D>& p, Eigen::Matrix<double, D, 1>& x, double tol,
                    SlpResult& res) {
  using VecD = Eigen::Matrix<double, D, 1>;
  using VecN = Eigen::Matrix<double, D + 1, 1>;
  x = x.cwiseMax(p.lo).cwiseMin(p.hi);
  const double scale = (p.hi - p.lo).norm();
  const double stop = std::max(tol, 1e-12) * scale;
  // R may start negative (a seed inside a solid): (x, clearance) is feasible for the linear
  // programs all the same, and the climb leaves the solid
  double R = p.clearance(x);
  thread_local SmallLp<D + 1> lp;
  constexpr int kMaxIterations = 100;
  for (res.iterations = 0;;) {
    if (res.iterations == kMaxIterations) {
      res.capped = true;
      break;
    }
    ++res.iterations;
    lp.clear();
    for (std::size_t i = 0; i < p.r.size(); ++i) {
      // tangent plane of g_i at x: g_i(x) + a . (z - x) >= R'
      const VecD d = x - p.c[i];
      const double dist = std::sqrt(d.squaredNorm() + p.h2[i]);
      if (!(dist > 0.0))
        continue; // the centre on a sphere's centre: R = 0 there, the row gives no direction
      VecN row;
      row.template head<D>() = d / dist;
      row[D] = -1.0;
      lp.add(row, row.template head<D>().dot(x) - (dist - p.r[i]));
    }
    for (std::size_t j = 0; j < p.b.size(); ++j)
      lp.add(p.L[j], p.b[j]);
    for (int a = 0; a < D; ++a) {
      VecN e = VecN::Zero();
      e[a] = 1.0;
      lp.add(e, p.lo[a]);
      lp.add(-e, -p.hi[a]);
    }
    VecN y;
    y.template head<D>() = x;
    y[D] = R;
    res.capped = !lp.solve(y) || res.capped;
    VecD xn = y.template head<D>().cwiseMax(p.lo).cwiseMin(p.hi);
    const double Rn = p.clearance(xn);
    if (!(Rn >= R))
      break; // rounding at the optimum: keep the last point
    const double moved = (xn - x).norm();
    x = xn;
    const double gain = Rn - R;
    R = Rn;
    if (moved <= stop || gain <= 1e-15 * scale)
      break;
  }
  return std::max(0.0, R);
}

} // namespace erodem::porenet::detail
