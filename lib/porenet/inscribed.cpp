#include "porenet/inscribed.hpp"
#include "porenet/ball_slp.hpp"
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.h>

namespace erodem::porenet {

double free_radius(const BallProblem& p, const Vec3& c) {
  return std::max(0.0, clearance(p, Ball{c, 0.0}));
}

double clearance(const BallProblem& p, const Ball& b) {
  double m = std::numeric_limits<double>::infinity();
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = b.c.x() - p.x[i], dy = b.c.y() - p.y[i], dz = b.c.z() - p.z[i];
    m = std::min(m, std::sqrt(dx * dx + dy * dy + dz * dz) - p.r[i] - b.r);
  }
  if (p.walls)
    for (int a = 0; a < 3; ++a)
      m = std::min(m, std::min(b.c[a] - p.wall_lo[a], p.wall_hi[a] - b.c[a]) - b.r);
  return m;
}

bool locked(const BallProblem& p, const Ball& b, double act_tol) {
  thread_local std::vector<Vec3> nrm; // scratch
  nrm.clear();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 d = b.c - Vec3(p.x[i], p.y[i], p.z[i]);
    const double dn = d.norm();
    if (dn - p.r[i] - b.r <= act_tol && dn > 0)
      nrm.push_back(d / dn);
  }
  if (p.walls)
    for (int a = 0; a < 3; ++a) {
      if (b.c[a] - p.wall_lo[a] - b.r <= act_tol)
        nrm.push_back(Vec3::Unit(a));
      if (p.wall_hi[a] - b.c[a] - b.r <= act_tol)
        nrm.push_back(-Vec3::Unit(a));
    }
  const int k = static_cast<int>(nrm.size());
  if (k < 4 || k > 10)
    return false;
  for (int i = 0; i < k; ++i)
    for (int j = i + 1; j < k; ++j)
      for (int l = j + 1; l < k; ++l)
        for (int m = l + 1; m < k; ++m) {
          Eigen::Matrix4d A;
          A.block<3, 1>(0, 0) = nrm[i];
          A.block<3, 1>(0, 1) = nrm[j];
          A.block<3, 1>(0, 2) = nrm[l];
          A.block<3, 1>(0, 3) = nrm[m];
          A.row(3).setOnes();
          const Eigen::FullPivLU<Eigen::Matrix4d> lu(A);
          if (!lu.isInvertible())
            continue;
          const Eigen::Vector4d lam = lu.solve(Eigen::Vector4d(0, 0, 0, 1));
          if (lam.minCoeff() > 1e-9)
            return true;
        }
  return false;
}

namespace {

// an NLopt object, destroyed on scope exit
struct Nlopt {
  nlopt_opt o;
  Nlopt(nlopt_algorithm a, unsigned n) : o(nlopt_create(a, n)) {}
  ~Nlopt() { nlopt_destroy(o); }
  Nlopt(const Nlopt&) = delete;
  Nlopt& operator=(const Nlopt&) = delete;
};

// METHODS 6.2 constraint |x - x_i| - R_i >= R written as R + R_i - |x - x_i| <= 0.
void ball_constraints(unsigned m, double* res, unsigned n, const double* v, double* grad,
                      void* data) {
  const auto& p = *static_cast<const BallProblem*>(data);
  const std::size_t ns = p.size();
  for (std::size_t i = 0; i < ns; ++i) {
    const double dx = v[0] - p.x[i], dy = v[1] - p.y[i], dz = v[2] - p.z[i];
    const double d = std::max(std::sqrt(dx * dx + dy * dy + dz * dz), 1e-300);
    res[i] = v[3] + p.r[i] - d;
    if (grad) {
      grad[i * n + 0] = -dx / d;
      grad[i * n + 1] = -dy / d;
      grad[i * n + 2] = -dz / d;
      grad[i * n + 3] = 1.0;
    }
  }
  if (p.walls) {
    std::size_t i = ns;
    for (int a = 0; a < 3; ++a) {
      for (int side = 0; side < 2; ++side, ++i) {
        const double sgn = side == 0 ? 1.0 : -1.0; // clearance = sgn (x_a - wall)
        const double wall = side == 0 ? p.wall_lo[a] : p.wall_hi[a];
        res[i] = v[3] - sgn * (v[a] - wall);
        if (grad) {
          for (unsigned k = 0; k < 4; ++k)
            grad[i * n + k] = 0.0;
          grad[i * n + a] = -sgn;
          grad[i * n + 3] = 1.0;
        }
      }
    }
  }
  (void)m;
}

double objective_radius(unsigned, const double* v, double* grad, void* data) {
  auto* evals = static_cast<long*>(data);
  ++*evals;
  if (grad) {
    grad[0] = grad[1] = grad[2] = 0.0;
    grad[3] = 1.0;
  }
  return v[3];
}

struct StudyData {
  const BallProblem* p = nullptr;
  long evals = 0;
};

// METHODS 6.2, the study's cost: f = sum_i | |x - x_i| - (R + R_i) | over the sub-domain's spheres.
double study_cost(unsigned, const double* v, double*, void* data) {
  auto& sd = *static_cast<StudyData*>(data);
  ++sd.evals;
  const BallProblem& p = *sd.p;
  double f = 0;
  for (int i = 0; i < p.n_own; ++i) {
    const double dx = v[0] - p.x[i], dy = v[1] - p.y[i], dz = v[2] - p.z[i];
    f += std::abs(std::sqrt(dx * dx + dy * dy + dz * dz) - (v[3] + p.r[i]));
  }
  return f;
}

} // namespace

Ball max_ball(const BallProblem& p, const Ball& seed, Optimizer which, double tol, SolveStats& st) {
  ++st.calls;
  Vec3 c0 = seed.c;
  for (int a = 0; a < 3; ++a)
    c0[a] = std::clamp(c0[a], p.lo[a], p.hi[a]);
  const double r0 = free_radius(p, c0);
  const double scale = (p.hi - p.lo).norm();
  double v[4] = {c0.x(), c0.y(), c0.z(), which == Optimizer::study ? seed.r : r0};
  const double lb[4] = {p.lo.x(), p.lo.y(), p.lo.z(), 0.0};
  const double ub[4] = {p.hi.x(), p.hi.y(), p.hi.z(), scale};
  v[3] = std::clamp(v[3], 0.0, scale);
  double f = 0;
  if (which == Optimizer::constrained) {
    // exact: sequential LP on the tangent planes (ball_slp.hpp)
    thread_local detail::SlpProblem<3> q;
    const std::size_t n = p.size();
    q.c.resize(n);
    q.h2.assign(n, 0.0);
    q.r.assign(p.r.begin(), p.r.end());
    for (std::size_t i = 0; i < n; ++i)
      q.c[i] = Vec3(p.x[i], p.y[i], p.z[i]);
    q.L.clear();
    q.b.clear();
    if (p.walls)
      for (int a = 0; a < 3; ++a) {
        Eigen::Vector4d row = Eigen::Vector4d::Zero();
        row[a] = 1.0;
        row[3] = -1.0;
        q.L.push_back(row); // x_a - R >= lo_a
        q.b.push_back(p.wall_lo[a]);
        row[a] = -1.0;
        q.L.push_back(row); // hi_a - x_a >= R
        q.b.push_back(-p.wall_hi[a]);
      }
    q.lo = p.lo;
    q.hi = p.hi;
    Vec3 x = c0;
    detail::SlpResult res;
    const double rx = detail::slp_max_ball(q, x, tol, res); // free_radius(p, x)
    Ball out{x, rx};
    st.evaluations += res.iterations;
    if (res.capped)
      ++st.failures;
    st.max_constraints = std::max<long>(st.max_constraints, static_cast<long>(n));
    st.max_evaluations = std::max<long>(st.max_evaluations, res.iterations);
    if (out.r < r0)
      out = Ball{c0, r0}; // never worse than the (feasible) seed
    if (!(out.r > 0.0)) {
      // the climb is monotone: from a seed inside a solid it can end trapped against the
      // bounds at a negative clearance (2 % of the solves on a loose 25k state, most of them
      // repeats of 76 problems in feasible_max_ball's loop). It is climbed again from the
      // centroid of the problem's own spheres and from the centre of the bounds, the
      // larger ball kept: on that state both gave a ball where SLSQP from the seed (the
      // fallback until 2026-12-18) gave none in 2,640 of 2,650 solves, and a larger one in
      // the other 10. SLSQP stays the last resort (a failure of the exact solve; its call and
      // evaluations are counted too)
      ++st.failures;
      // (a problem cut down to the spheres near the seeds may keep none of its own: then the
      // centroid of all its spheres)
      Vec3 starts[2] = {Vec3::Zero(), 0.5 * (p.lo + p.hi)};
      const int n_c = p.n_own > 0 ? p.n_own : static_cast<int>(n);
      for (int i = 0; i < n_c; ++i)
        starts[0] += Vec3(p.x[i], p.y[i], p.z[i]);
      starts[0] /= std::max(1, n_c);
      for (Vec3& xs : starts) {
        detail::SlpResult rs;
        const double r = detail::slp_max_ball(q, xs, tol, rs);
        st.evaluations += rs.iterations;
        if (r > out.r)
          out = Ball{xs, r};
      }
      if (!(out.r > 0.0)) {
        const Ball alt = max_ball(p, seed, Optimizer::slsqp, tol, st);
        if (alt.r > out.r)
          out = alt;
      }
    }
    return out;
  }
  if (which == Optimizer::slsqp) {
    // NLopt's C interface: the same solver as the C++ one without its copies
    Nlopt o(NLOPT_LD_SLSQP, 4);
    nlopt_set_lower_bounds(o.o, lb);
    nlopt_set_upper_bounds(o.o, ub);
    long evals = 0;
    nlopt_set_max_objective(o.o, objective_radius, &evals);
    const unsigned m = static_cast<unsigned>(p.size() + (p.walls ? 6 : 0));
    thread_local std::vector<double> ctol;
    ctol.assign(m, 1e-12 * scale);
    nlopt_add_inequality_mconstraint(o.o, m, ball_constraints, const_cast<BallProblem*>(&p),
                                     ctol.data());
    nlopt_set_xtol_rel(o.o, tol);
    nlopt_set_maxeval(o.o, 500);
    if (nlopt_optimize(o.o, v, &f) < 0)
      ++st.failures; // roundoff-limited etc.: v holds the last point, made feasible below
    st.evaluations += evals;
    st.max_constraints = std::max<long>(st.max_constraints, static_cast<long>(p.size()));
    st.max_evaluations = std::max(st.max_evaluations, evals);
    Ball out{Vec3(v[0], v[1], v[2]), 0.0};
    out.r = free_radius(p, out.c);
    if (out.r < r0)
      out = Ball{c0, r0}; // never worse than the (feasible) seed
    return out;
  }
  Nlopt o(NLOPT_LN_NELDERMEAD, 4);
  nlopt_set_lower_bounds(o.o, lb);
  nlopt_set_upper_bounds(o.o, ub);
  StudyData sd;
  sd.p = &p;
  nlopt_set_min_objective(o.o, study_cost, &sd);
  const double step = std::max(0.1 * std::max(seed.r, r0), 1e-6 * scale);
  const double steps[4] = {step, step, step, step};
  nlopt_set_initial_step(o.o, steps);
  nlopt_set_xtol_rel(o.o, tol);
  nlopt_set_maxeval(o.o, 2000);
  if (nlopt_optimize(o.o, v, &f) < 0)
    ++st.failures;
  st.evaluations += sd.evals;
  return Ball{Vec3(v[0], v[1], v[2]), v[3]};
}

namespace {
struct PlaneData {
  const PlaneProblem* p = nullptr;
  double ts[3]{}, tt[3]{};          // triangle in plane coordinates
  double ms[3]{}, mt[3]{}, mc[3]{}; // inward edge normals: ms*s + mt*t + mc >= 0 inside
  long evals = 0;
};

void plane_constraints(unsigned, double* res, unsigned n, const double* v, double* grad,
                       void* data) {
  const auto& d = *static_cast<PlaneData*>(data);
  const PlaneProblem& p = *d.p;
  const std::size_t ns = p.r.size();
  for (std::size_t i = 0; i < ns; ++i) {
    const double ds = v[0] - p.s[i], dt = v[1] - p.t[i];
    const double dist = std::max(std::sqrt(ds * ds + dt * dt + p.h[i] * p.h[i]), 1e-300);
    res[i] = v[2] + p.r[i] - dist;
    if (grad) {
      grad[i * n + 0] = -ds / dist;
      grad[i * n + 1] = -dt / dist;
      grad[i * n + 2] = 1.0;
    }
  }
  for (int e = 0; e < 3; ++e) {
    const std::size_t i = ns + e;
    res[i] = -(d.ms[e] * v[0] + d.mt[e] * v[1] + d.mc[e]);
    if (grad) {
      grad[i * n + 0] = -d.ms[e];
      grad[i * n + 1] = -d.mt[e];
      grad[i * n + 2] = 0.0;
    }
  }
}

double plane_objective(unsigned, const double* v, double* grad, void* data) {
  ++static_cast<PlaneData*>(data)->evals;
  if (grad) {
    grad[0] = grad[1] = 0.0;
    grad[2] = 1.0;
  }
  return v[2];
}
} // namespace

Ball max_plane_ball(const PlaneProblem& p, const Ball& seed, double tol, SolveStats& st,
                    Optimizer which) {
  ++st.calls;
  PlaneData d;
  d.p = &p;
  for (int k = 0; k < 3; ++k) {
    const Vec3 q = p.tri[k] - p.origin;
    d.ts[k] = q.dot(p.e1);
    d.tt[k] = q.dot(p.e2);
  }
  const double orient =
      (d.ts[1] - d.ts[0]) * (d.tt[2] - d.tt[0]) - (d.tt[1] - d.tt[0]) * (d.ts[2] - d.ts[0]);
  const double sg = orient > 0 ? 1.0 : -1.0;
  for (int e = 0; e < 3; ++e) {
    const int a = e, b = (e + 1) % 3;
    const double es = d.ts[b] - d.ts[a], et = d.tt[b] - d.tt[a];
    const double len = std::hypot(es, et);
    d.ms[e] = -sg * et / len;
    d.mt[e] = sg * es / len;
    d.mc[e] = -(d.ms[e] * d.ts[a] + d.mt[e] * d.tt[a]);
  }
  auto clear = [&](double s, double t) {
    double m = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < p.r.size(); ++i)
      m = std::min(m, std::sqrt((s - p.s[i]) * (s - p.s[i]) + (t - p.t[i]) * (t - p.t[i]) +
                                p.h[i] * p.h[i]) -
                          p.r[i]);
    return std::max(0.0, m);
  };
  // start: the seed projected, pulled to the centroid if it lies outside the triangle
  const Vec3 q = seed.c - p.origin;
  double s0 = q.dot(p.e1), t0 = q.dot(p.e2);
  const double sc = (d.ts[0] + d.ts[1] + d.ts[2]) / 3, tc = (d.tt[0] + d.tt[1] + d.tt[2]) / 3;
  for (int it = 0; it < 60; ++it) {
    bool in = true;
    for (int e = 0; e < 3; ++e)
      in = in && d.ms[e] * s0 + d.mt[e] * t0 + d.mc[e] >= 0;
    if (in)
      break;
    s0 = 0.5 * (s0 + sc);
    t0 = 0.5 * (t0 + tc);
  }
  double smin = std::min({d.ts[0], d.ts[1], d.ts[2]}), smax = std::max({d.ts[0], d.ts[1], d.ts[2]});
  double tmin = std::min({d.tt[0], d.tt[1], d.tt[2]}), tmax = std::max({d.tt[0], d.tt[1], d.tt[2]});
  const double scale = std::hypot(smax - smin, tmax - tmin);
  if (which != Optimizer::slsqp) {
    // exact: sequential LP on the tangent planes (ball_slp.hpp), the triangle's edges as
    // bounds of the centre
    thread_local detail::SlpProblem<2> q;
    const std::size_t n = p.r.size();
    q.c.resize(n);
    q.h2.resize(n);
    q.r.assign(p.r.begin(), p.r.end());
    for (std::size_t i = 0; i < n; ++i) {
      q.c[i] = Eigen::Vector2d(p.s[i], p.t[i]);
      q.h2[i] = p.h[i] * p.h[i];
    }
    q.L.resize(3);
    q.b.resize(3);
    for (int e = 0; e < 3; ++e) {
      q.L[e] = Eigen::Vector3d(d.ms[e], d.mt[e], 0.0); // inside the triangle
      q.b[e] = -d.mc[e];
    }
    q.lo = Eigen::Vector2d(smin, tmin);
    q.hi = Eigen::Vector2d(smax, tmax);
    Eigen::Vector2d x(s0, t0);
    detail::SlpResult res;
    const double r0 = clear(s0, t0);
    double rr = detail::slp_max_ball(q, x, tol, res); // clear(x): the edges bound x only
    st.evaluations += res.iterations;
    if (res.capped)
      ++st.failures;
    st.max_constraints = std::max<long>(st.max_constraints, static_cast<long>(n));
    st.max_evaluations = std::max<long>(st.max_evaluations, res.iterations);
    if (rr < r0) {
      x = Eigen::Vector2d(s0, t0);
      rr = r0;
    }
    return Ball{p.origin + x[0] * p.e1 + x[1] * p.e2, rr};
  }
  double v[3] = {s0, t0, clear(s0, t0)};
  Nlopt o(NLOPT_LD_SLSQP, 3);
  const double lb[3] = {smin, tmin, 0.0}, ub[3] = {smax, tmax, scale};
  nlopt_set_lower_bounds(o.o, lb);
  nlopt_set_upper_bounds(o.o, ub);
  nlopt_set_max_objective(o.o, plane_objective, &d);
  const unsigned m = static_cast<unsigned>(p.r.size() + 3);
  thread_local std::vector<double> ctol;
  ctol.assign(m, 1e-12 * scale);
  nlopt_add_inequality_mconstraint(o.o, m, plane_constraints, &d, ctol.data());
  nlopt_set_xtol_rel(o.o, tol);
  nlopt_set_maxeval(o.o, 500);
  double f = 0;
  const double r0 = v[2];
  if (nlopt_optimize(o.o, v, &f) < 0)
    ++st.failures;
  st.evaluations += d.evals;
  st.max_constraints = std::max<long>(st.max_constraints, static_cast<long>(p.r.size()));
  st.max_evaluations = std::max(st.max_evaluations, d.evals);
  double rr = clear(v[0], v[1]);
  if (rr < r0) {
    v[0] = s0;
    v[1] = t0;
    rr = r0;
  }
  return Ball{p.origin + v[0] * p.e1 + v[1] * p.e2, rr};
}

} // namespace erodem::porenet
