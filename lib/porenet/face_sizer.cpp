// METHODS 6.4: constriction sizes of the faces (see face_sizer.hpp).
#include "porenet/face_sizer.hpp"
#include <omp.h>

namespace erodem::porenet::detail {

void FaceSizer::compute(const std::vector<std::array<int, 2>>& list) {
  const long n = static_cast<long>(list.size());
  const int nth = static_cast<int>(pst.size());
#pragma omp parallel for num_threads(nth) schedule(dynamic, 256)
  for (long i = 0; i < n; ++i)
    size(list[i][0], list[i][1]);
}

double FaceSizer::size(int t, int k) {
  const std::size_t f = 4 * static_cast<std::size_t>(t) + k;
  if (r_sphere[f] >= 0)
    return r_sphere[f];
  SolveStats& sst = pst[omp_get_thread_num()];
  int v[3];
  for (int j = 0, n = 0; j < 4; ++j)
    if (j != k)
      v[n++] = tri.vert[t][j];
  std::array<Vec3, 3> c{pos[v[0]], pos[v[1]], pos[v[2]]};
  std::array<double, 3> r{rad[v[0]], rad[v[1]], rad[v[2]]};
  TangentBall tb = tangent_disk_3(c, r);
  const double edge = std::max({(c[0] - c[1]).norm(), (c[1] - c[2]).norm(), (c[2] - c[0]).norm()});
  if (tb.found && tb.ball.r > edge)
    tb.found = false;
  thread_local PlaneProblem ps, pd; // scratch (their arrays' capacity is kept)
  ps.s.clear();
  ps.t.clear();
  ps.h.clear();
  ps.r.clear();
  ps.origin = c[0];
  ps.e1 = (c[1] - c[0]).normalized();
  const Vec3 n = (c[1] - c[0]).cross(c[2] - c[0]).normalized();
  ps.e2 = n.cross(ps.e1);
  ps.tri = c;
  for (int j = 0; j < 3; ++j) {
    const Vec3 q = c[j] - c[0];
    ps.s.push_back(q.dot(ps.e1));
    ps.t.push_back(q.dot(ps.e2));
    ps.h.push_back(0.0);
    ps.r.push_back(r[j]);
  }
  pd = ps;
  // constraint spheres are added as they are found to cut a candidate ball (grid query)
  thread_local std::vector<int> have_s, have_d;
  have_s.clear();
  have_d.clear();
  auto add_s = [&](int j) {
    if (j == v[0] || j == v[1] || j == v[2] ||
        std::find(have_s.begin(), have_s.end(), j) != have_s.end())
      return false;
    have_s.push_back(j);
    const Vec3 q = pos[j] - c[0];
    ps.s.push_back(q.dot(ps.e1));
    ps.t.push_back(q.dot(ps.e2));
    ps.h.push_back(q.dot(n));
    ps.r.push_back(rad[j]);
    return true;
  };
  // Reboul 2010: the disk sphere j cuts from the plane, if it crosses it and meets disk b
  auto add_d = [&](int j, const Ball& b) {
    if (j == v[0] || j == v[1] || j == v[2] ||
        std::find(have_d.begin(), have_d.end(), j) != have_d.end())
      return false;
    const Vec3 q = pos[j] - c[0];
    const double h = q.dot(n), rj = rad[j];
    if (std::abs(h) >= rj)
      return false;
    const double sj = std::sqrt(rj * rj - h * h);
    if ((b.c - (pos[j] - h * n)).norm() - sj >= b.r * (1 - opt.tol))
      return false;
    have_d.push_back(j);
    pd.s.push_back(q.dot(ps.e1));
    pd.t.push_back(q.dot(ps.e2));
    pd.h.push_back(0.0);
    pd.r.push_back(sj);
    return true;
  };
  const Ball seed = tb.found ? tb.ball : Ball{(c[0] + c[1] + c[2]) / 3.0, 0.0};
  thread_local std::vector<int> cut; // the grid's answers (scratch)
  bool ok_s = tb.found && tb.inside, ok_d = ok_s;
  if (tb.found) {
    int ns = 0, nd = 0; // at most 12 of each are added here (more later if needed)
    grid.deepest(tb.ball, opt.tol * tb.ball.r, 1u << 30, cut);
    for (int j : cut) {
      ok_s = false;
      if (ns < 12 && add_s(j))
        ++ns;
      if (nd < 12 && add_d(j, tb.ball)) {
        ++nd;
        ok_d = false;
      }
      if (ns >= 12 && nd >= 12)
        break;
    }
  }
  Ball bs = tb.ball;
  if (!ok_s) {
    bs = max_plane_ball(ps, seed, opt.tol, sst, opt.optimizer);
    for (int it = 0; it < 40; ++it) {
      bool added = false;
      grid.deepest(bs, opt.tol * bs.r, 12, cut);
      for (int j : cut)
        added = add_s(j) || added;
      if (!added)
        break;
      bs = max_plane_ball(ps, bs, opt.tol, sst, opt.optimizer);
    }
    bs = grid.shrink(bs);
  }
  double rd = tb.ball.r;
  if (!ok_d) {
    Ball bd = max_plane_ball(pd, seed, opt.tol, sst, opt.optimizer);
    for (int it = 0; it < 40; ++it) {
      bool added = false;
      int tries = 0;
      grid.deepest(bd, 0.0, 1u << 30, cut);
      for (int j : cut) {
        if (add_d(j, bd))
          added = true;
        if (added && ++tries >= 12)
          break;
      }
      if (!added)
        break;
      bd = max_plane_ball(pd, bd, opt.tol, sst, opt.optimizer);
    }
    rd = bd.r;
  }
  const double a = face_void_area(c, r);
  // the twin face
  const int u = tri.nbr[t][k];
  std::size_t f2 = f;
  if (u >= 0)
    for (int j = 0; j < 4; ++j)
      if (tri.nbr[u][j] == t)
        f2 = 4 * static_cast<std::size_t>(u) + j;
  for (std::size_t g : {f, f2}) {
    r_sphere[g] = bs.r;
    r_disk[g] = std::max(rd, bs.r);
    centre[g] = bs.c;
    area[g] = a;
  }
  return bs.r;
}

} // namespace erodem::porenet::detail
