// The exact maximal-ball solver (METHODS 6.2 and 6.4 by sequential linear programming,
// lib/porenet/ball_slp.hpp): the small LP against vertex enumeration, the ball against the
// closed-form tangency, analytic holes, and NLopt SLSQP on the same problems.
#include "porenet/ball_slp.hpp"
#include "porenet/geometry.hpp"
#include "porenet/inscribed.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <gsl/gsl_rng.h>
#include <memory>

using namespace erodem;
using namespace erodem::porenet;

namespace {
struct Rng {
  std::unique_ptr<gsl_rng, void (*)(gsl_rng*)> g{gsl_rng_alloc(gsl_rng_mt19937), gsl_rng_free};
  explicit Rng(unsigned long seed) { gsl_rng_set(g.get(), seed); }
  double u(double a, double b) { return a + (b - a) * gsl_rng_uniform(g.get()); }
};

// the best vertex of the LP in 4 unknowns: every 4 rows solved as equalities
double lp_by_vertices(const detail::SmallLp<4>& lp) {
  const int m = static_cast<int>(lp.h.size());
  double best = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < m; ++a)
    for (int b = a + 1; b < m; ++b)
      for (int c = b + 1; c < m; ++c)
        for (int d = c + 1; d < m; ++d) {
          Eigen::Matrix4d A;
          A.row(0) = lp.G[a].transpose();
          A.row(1) = lp.G[b].transpose();
          A.row(2) = lp.G[c].transpose();
          A.row(3) = lp.G[d].transpose();
          const Eigen::FullPivLU<Eigen::Matrix4d> lu(A);
          if (!lu.isInvertible())
            continue;
          const Eigen::Vector4d y = lu.solve(Eigen::Vector4d(lp.h[a], lp.h[b], lp.h[c], lp.h[d]));
          bool ok = true;
          for (int j = 0; j < m && ok; ++j)
            ok = lp.G[j].dot(y) - lp.h[j] >= -1e-9;
          if (ok)
            best = std::max(best, y[3]);
        }
  return best;
}

BallProblem four_sphere_problem(const std::array<Vec3, 4>& c, const std::array<double, 4>& r) {
  BallProblem p;
  for (int k = 0; k < 4; ++k)
    p.add_own(c[k], r[k]);
  return p;
}
} // namespace

TEST_CASE("exact ball: the small LP equals vertex enumeration on random bounded LPs",
          "[porenet][ball]") {
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    detail::SmallLp<4> lp;
    // bounds on x (|x_k| <= 1) and R <= a . x + b rows with a feasible start at x = 0
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector4d e = Eigen::Vector4d::Zero();
      e[k] = 1;
      lp.add(e, -1.0);
      lp.add(-e, -1.0);
    }
    const int rows = 1 + trial % 12;
    for (int j = 0; j < rows; ++j) {
      Eigen::Vector4d g(rng.u(-1, 1), rng.u(-1, 1), rng.u(-1, 1), -1.0);
      lp.add(g, rng.u(-1, 0)); // a . x - R >= h: at x = 0 the rows hold for R <= -h
    }
    double r0 = std::numeric_limits<double>::infinity();
    for (std::size_t j = 6; j < lp.h.size(); ++j)
      r0 = std::min(r0, -lp.h[j]);
    Eigen::Vector4d y(0, 0, 0, r0);
    REQUIRE(lp.solve(y, 200)); // optimal within the pivot cap
    const double ref = lp_by_vertices(lp);
    for (std::size_t j = 0; j < lp.h.size(); ++j)
      REQUIRE(lp.G[j].dot(y) - lp.h[j] >= -1e-12); // feasible
    INFO("trial " << trial);
    CHECK(y[3] == Approx(ref).margin(1e-12)); // optimal
  }
}

TEST_CASE("exact ball: regular tetrahedron hole and the closed-form tangency", "[porenet][ball]") {
  SolveStats st;
  // equal spheres of radius r on a regular tetrahedron of edge a: R = a sqrt(6) / 4 - r
  const double a = 1e-2, r = 3e-3;
  const std::array<Vec3, 4> c{Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a / 2, a * std::sqrt(3.0) / 2, 0),
                              Vec3(a / 2, a * std::sqrt(3.0) / 6, a * std::sqrt(2.0 / 3.0))};
  const BallProblem p = four_sphere_problem(c, {r, r, r, r});
  const Ball seed{(c[0] + c[1] + c[2] + c[3]) / 4.0 + Vec3(1e-3, -5e-4, 2e-4), 0.0};
  const Ball b = max_ball(p, seed, Optimizer::constrained, 1e-6, st);
  CHECK(b.r == Approx(a * std::sqrt(6.0) / 4 - r).epsilon(1e-13));
  CHECK((b.c - (c[0] + c[1] + c[2] + c[3]) / 4.0).norm() < 1e-14);
  CHECK(locked(p, b, 1e-12 * b.r));
  CHECK(st.failures == 0);
  CHECK(st.evaluations <= 10); // linear programs: Newton's convergence

  // random unequal spheres: where the tangent ball lies within the bounds and is the
  // maximum the climb reaches from near it, the exact solve is the tangency to rounding,
  // and SLSQP (xtol 1e-6) agrees to its tolerance
  Rng rng(11);
  int compared = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::array<Vec3, 4> q;
    std::array<double, 4> rr;
    for (int k = 0; k < 4; ++k) {
      q[k] = c[k] + Vec3(rng.u(-2e-3, 2e-3), rng.u(-2e-3, 2e-3), rng.u(-2e-3, 2e-3));
      rr[k] = rng.u(1.5e-3, 4e-3);
    }
    const TangentBall tb = tangent_ball_4(q, rr);
    const BallProblem pq = four_sphere_problem(q, rr);
    if (!tb.found || !tb.inside || clearance(pq, tb.ball) < -1e-12)
      continue;
    if (!locked(pq, tb.ball, 1e-9 * tb.ball.r)) {
      // a tangent ball that is not a local maximum (a saddle): both solvers leave it for
      // the same larger ball
      SolveStats s2;
      const Ball e = max_ball(pq, tb.ball, Optimizer::constrained, 1e-6, s2);
      const Ball n = max_ball(pq, tb.ball, Optimizer::slsqp, 1e-6, s2);
      CHECK(e.r > tb.ball.r);
      CHECK(e.r >= n.r * (1 - 1e-12));
      continue;
    }
    bool in_box = true;
    for (int k = 0; k < 3; ++k)
      in_box = in_box && tb.ball.c[k] > pq.lo[k] && tb.ball.c[k] < pq.hi[k];
    if (!in_box)
      continue;
    SolveStats s2;
    const Ball start{tb.ball.c + Vec3(1e-4, 1e-4, -1e-4), 0.0};
    const Ball e = max_ball(pq, start, Optimizer::constrained, 1e-6, s2);
    const Ball n = max_ball(pq, start, Optimizer::slsqp, 1e-6, s2);
    INFO("trial " << trial);
    CHECK(e.r >= tb.ball.r * (1 - 1e-12)); // the climb is monotone
    CHECK(e.r >= n.r * (1 - 1e-12));       // and here never below SLSQP's
    if ((e.c - tb.ball.c).norm() < 1e-6 * tb.ball.r) {
      // it stayed at the tangency: exact to rounding; SLSQP to its tolerance
      CHECK(e.r == Approx(tb.ball.r).epsilon(1e-12));
      CHECK((e.c - tb.ball.c).norm() < 1e-11 * tb.ball.r);
      CHECK(n.r == Approx(tb.ball.r).epsilon(1e-4));
      ++compared;
    } else {
      // the linear program saw a larger ball within the bounds: SLSQP finds it too
      CHECK(n.r == Approx(e.r).epsilon(1e-4));
    }
  }
  CHECK(compared > 50);
}

TEST_CASE("exact ball: walls, a seed inside a solid, the constriction disk", "[porenet][ball]") {
  SolveStats st;
  // one sphere of radius r at the centre of a cube of side L with wall constraints: the
  // largest ball sits in a corner, tangent to three walls and the sphere:
  // |(R, R, R) - (L/2, L/2, L/2)| = r + R  ->  sqrt(3) (L/2 - R) = r + R
  const double L = 1.0, r = 0.3;
  BallProblem p;
  p.add(Vec3(L / 2, L / 2, L / 2), r);
  p.n_own = 1;
  p.lo = Vec3(0, 0, 0);
  p.hi = Vec3(L, L, L);
  p.walls = true;
  p.wall_lo = p.lo;
  p.wall_hi = p.hi;
  const double want = (std::sqrt(3.0) * L / 2 - r) / (1 + std::sqrt(3.0));
  const Ball b = max_ball(p, Ball{Vec3(0.3, 0.2, 0.25), 0.0}, Optimizer::constrained, 1e-6, st);
  CHECK(b.r == Approx(want).epsilon(1e-13));
  CHECK(b.c.x() == Approx(want).epsilon(1e-13));
  // a seed inside the sphere climbs out of it to the same corner
  const Ball b2 = max_ball(p, Ball{Vec3(0.45, 0.4, 0.42), 0.0}, Optimizer::constrained, 1e-6, st);
  CHECK(b2.r == Approx(want).epsilon(1e-13));
  CHECK(st.failures == 0);

  // the plane problem: three spheres of radius r centred at height h above the corners of
  // an equilateral triangle of side a: rho = sqrt(a^2 / 3 + h^2) - r at the centroid
  const double a = 1e-2, h = 1e-3, rs = 4e-3;
  PlaneProblem pp;
  pp.tri = {Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a / 2, a * std::sqrt(3.0) / 2, 0)};
  for (const Vec3& v : pp.tri) {
    pp.s.push_back(v.x());
    pp.t.push_back(v.y());
    pp.h.push_back(h);
    pp.r.push_back(rs);
  }
  SolveStats sp;
  const Ball d = max_plane_ball(pp, Ball{Vec3(0.4 * a, 0.2 * a, 0), 0.0}, 1e-6, sp);
  CHECK(d.r == Approx(std::sqrt(a * a / 3 + h * h) - rs).epsilon(1e-13));
  CHECK((d.c - Vec3(a / 2, a * std::sqrt(3.0) / 6, 0)).norm() < 1e-15);
  const Ball ds =
      max_plane_ball(pp, Ball{Vec3(0.4 * a, 0.2 * a, 0), 0.0}, 1e-6, sp, Optimizer::slsqp);
  CHECK(ds.r == Approx(d.r).epsilon(1e-4)); // SLSQP at xtol 1e-6: 5e-5 low here
  CHECK(d.r >= ds.r);
}
