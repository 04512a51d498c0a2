// METHODS 6.2: the inscribed void sphere of a tetrahedron (closed-form tangency, else the
// constrained maximal ball with every sphere it cuts as a constraint).
#include "porenet/network_detail.hpp"

namespace erodem::porenet::detail {

Ball feasible_max_ball(BallProblem& p, const Ball& seed, const SphereGrid& g, const Options& opt,
                       SolveStats& st) {
  Ball b = max_ball(p, seed, opt.optimizer, opt.tol, st);
  if (opt.optimizer == Optimizer::study) {
    // the study's best-fit sphere gives the centre; its radius is limited to the
    // clearance (walls and every particle), else it cuts solids and rule 1 merges
    // without end
    b.r = std::max(0.0, std::min(b.r, free_radius(p, b.c)));
    return g.shrink(b);
  }
  // add the deepest cutters a few at a time (a first ball bounded by few spheres may
  // cut thousands that a handful of them would exclude)
  thread_local std::vector<int> cut; // the grid's answer (scratch)
  for (int it = 0; it < 40; ++it) {
    g.deepest(b, opt.tol * b.r, 12, cut);
    if (cut.empty())
      return b;
    for (int q : cut)
      p.add(g.centre(q), g.radius(q));
    b = max_ball(p, b, opt.optimizer, opt.tol, st);
  }
  return g.shrink(b);
}

namespace {

bool inside_walls(const Ball& b, const Options& opt) {
  if (!opt.walls)
    return true;
  for (int a = 0; a < 3; ++a)
    if (std::min(b.c[a] - opt.wall_lo[a], opt.wall_hi[a] - b.c[a]) - b.r < -opt.tol * b.r)
      return false;
  return true;
}

} // namespace

Ball tet_inscribed(const Triangulation& tri, int t, const std::vector<Vec3>& pos,
                   const std::vector<double>& radius, const Options& opt, Stats& st,
                   const SphereGrid& grid, bool& half_free) {
  half_free = false;
  const auto& v = tri.vert[t];
  std::array<Vec3, 4> c;
  std::array<double, 4> r;
  for (int k = 0; k < 4; ++k) {
    c[k] = pos[v[k]];
    r[k] = radius[v[k]];
  }
  // closed-form tangency, accepted when it cuts no other sphere and no wall
  TangentBall tb = tangent_ball_4(c, r);
  // a root larger than the longest edge is a far-away solution (sliver at the hull)
  double edge = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      edge = std::max(edge, (c[i] - c[j]).norm());
  if (tb.found && tb.ball.r > edge)
    tb.found = false;
  thread_local std::vector<int> cut; // the grid's answer (scratch)
  cut.clear();
  if (tb.found) {
    // one grid query at half the tolerance: the spheres cut by more than tol R are those
    // of its answer that pass the test at tol R (SphereGrid::deepest's set)
    grid.cutting_into(tb.ball, 0.5 * opt.tol * tb.ball.r, cut);
    const bool none_half = cut.empty();
    grid.deepest_of(tb.ball, opt.tol * tb.ball.r, 12, cut);
    if (cut.empty() && inside_walls(tb.ball, opt)) {
      ++st.closed_form;
      half_free = none_half;
      return tb.ball;
    }
  }
  ++st.closed_form_rejected;
  // METHODS 6.2 fallback: maximal ball with the four spheres and every sphere the
  // tangent ball cuts as constraints (more are added while the result cuts any)
  thread_local BallProblem p; // scratch (its arrays' capacity is kept)
  p.clear();
  walls_into(p, opt);
  for (int k = 0; k < 4; ++k)
    p.add_own(c[k], r[k]);
  for (int j : cut)
    if (std::find(v.begin(), v.end(), j) == v.end())
      p.add(pos[j], radius[j]);
  // the constrained maximisation is the fallback for both optimizers (the study's cost
  // has its minimum 0 at the tangent ball, which was rejected here)
  Options o = opt;
  if (o.optimizer == Optimizer::study)
    o.optimizer = Optimizer::constrained;
  const Ball centroid{(c[0] + c[1] + c[2] + c[3]) / 4.0, 0.0};
  return feasible_max_ball(p, tb.found ? tb.ball : centroid, grid, o, st.solver);
}

} // namespace erodem::porenet::detail
