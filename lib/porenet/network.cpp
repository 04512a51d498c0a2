#include "porenet/network.hpp"
#include "core/error.hpp"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <omp.h>
#include <queue>

namespace erodem::porenet {

Criterion parse_criterion(const std::string& s) {
  if (s == "new")
    return Criterion::new_technique;
  if (s == "shire")
    return Criterion::shire;
  if (s == "l1")
    return Criterion::l1;
  throw UsageError("--criterion: '" + s + "' is not one of new, shire, l1");
}
std::string to_string(Criterion c) {
  return c == Criterion::new_technique ? "new" : c == Criterion::shire ? "shire" : "l1";
}
Optimizer parse_optimizer(const std::string& s) {
  if (s == "constrained")
    return Optimizer::constrained;
  if (s == "study")
    return Optimizer::study;
  throw UsageError("--optimizer: '" + s + "' is not one of constrained, study");
}
std::string to_string(Optimizer o) {
  return o == Optimizer::constrained ? "constrained" : "study";
}

double Pore::eq_diameter() const {
  return std::cbrt(6.0 * void_volume / M_PI);
}

double Distribution::quantile(double p) const {
  if (size.empty())
    return std::nan("");
  std::size_t i = 0;
  while (i < cum.size() && cum[i] < p)
    ++i;
  if (i == 0)
    return size[0];
  if (i >= cum.size())
    return size.back();
  const double c0 = cum[i - 1], c1 = cum[i];
  return c1 > c0 ? size[i - 1] + (size[i] - size[i - 1]) * (p - c0) / (c1 - c0) : size[i];
}

int Network::pore_of(const Vec3& p, int hint_tet) const {
  const int t = tri.locate(p, hint_tet);
  return t < 0 ? -1 : tet_pore[t];
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct UnionFind {
  std::vector<int> p;
  explicit UnionFind(int n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int find(int x) {
    while (p[x] != x)
      x = p[x] = p[p[x]];
    return x;
  }
  bool unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b)
      return false;
    if (a > b)
      std::swap(a, b);
    p[b] = a;
    return true;
  }
};

// METHODS 6.3 relative overlap of two void spheres: gamma = delta / min(d1, d2).
double gamma_overlap(const Ball& a, const Ball& b) {
  const double delta = a.r + b.r - (a.c - b.c).norm();
  return delta / (2.0 * std::min(a.r, b.r));
}

void walls_into(BallProblem& p, const Options& opt) {
  p.walls = opt.walls;
  p.wall_lo = opt.wall_lo;
  p.wall_hi = opt.wall_hi;
}

void sort_unique(std::vector<int>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

// Hierarchical grid over the solid spheres (one uniform grid per radius level, cell =
// twice the level's largest radius; Ogarko & Luding 2012), for the "cuts no other
// sphere" queries of METHODS 6.2 and 6.4 at large size ratios.
class SphereGrid {
public:
  SphereGrid(const std::vector<Vec3>& pos, const std::vector<double>& rad,
             const std::vector<std::uint8_t>& use)
      : pos_(pos), rad_(rad) {
    double rmin = 1e300, rmax = 0;
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (std::size_t i = 0; i < pos.size(); ++i) {
      if (!use.empty() && !use[i])
        continue;
      rmin = std::min(rmin, rad[i]);
      rmax = std::max(rmax, rad[i]);
      lo = lo.cwiseMin(pos[i]);
      hi = hi.cwiseMax(pos[i]);
    }
    if (rmax <= 0)
      return;
    const int nl = std::max(1, static_cast<int>(std::ceil(std::log2(rmax / rmin) + 1e-12)));
    levels_.resize(nl);
    for (int l = 0; l < nl; ++l) {
      Level& L = levels_[l];
      L.rmax = l == nl - 1 ? rmax : rmin * std::pow(2.0, l + 1);
      L.lo = lo;
      for (int a = 0; a < 3; ++a) {
        L.dim[a] = std::clamp(static_cast<long>((hi[a] - lo[a]) / (2 * L.rmax)) + 1, 1L, 512L);
        L.h[a] = std::max((hi[a] - lo[a]) / L.dim[a], 1e-300) * (1 + 1e-12);
      }
      L.start.assign(L.dim[0] * L.dim[1] * L.dim[2] + 1, 0);
    }
    std::vector<int> lev(pos.size(), -1);
    std::vector<long> cell(pos.size(), -1);
    for (std::size_t i = 0; i < pos.size(); ++i) {
      if (!use.empty() && !use[i])
        continue;
      int l = 0;
      while (l < nl - 1 && rad[i] > levels_[l].rmax)
        ++l;
      lev[i] = l;
      cell[i] = levels_[l].index(pos[i]);
      ++levels_[l].start[cell[i] + 1];
    }
    for (Level& L : levels_) {
      for (std::size_t c = 1; c < L.start.size(); ++c)
        L.start[c] += L.start[c - 1];
      L.items.resize(L.start.back());
      L.fill.assign(L.start.begin(), L.start.end() - 1);
    }
    for (std::size_t i = 0; i < pos.size(); ++i)
      if (lev[i] >= 0) {
        Level& L = levels_[lev[i]];
        L.items[L.fill[cell[i]]++] = static_cast<int>(i);
      }
  }
  /// appends the spheres that the ball b cuts by more than tol (grid order, unsorted)
  void cutting_into(const Ball& b, double tol, std::vector<int>& out) const {
    for (const Level& L : levels_) {
      const double reach = b.r + L.rmax;
      long c0[3], c1[3];
      for (int a = 0; a < 3; ++a) {
        c0[a] = std::clamp(static_cast<long>(std::floor((b.c[a] - reach - L.lo[a]) / L.h[a])), 0L,
                           L.dim[a] - 1);
        c1[a] = std::clamp(static_cast<long>(std::floor((b.c[a] + reach - L.lo[a]) / L.h[a])), 0L,
                           L.dim[a] - 1);
      }
      for (long i = c0[0]; i <= c1[0]; ++i)
        for (long j = c0[1]; j <= c1[1]; ++j)
          for (long k = c0[2]; k <= c1[2]; ++k) {
            const long c = (i * L.dim[1] + j) * L.dim[2] + k;
            for (long e = L.start[c]; e < L.start[c + 1]; ++e) {
              const int p = L.items[e];
              if ((b.c - pos_[p]).norm() - rad_[p] - b.r < -tol)
                out.push_back(p);
            }
          }
    }
  }
  /// true when b cuts some sphere by more than tol
  bool cuts_any(const Ball& b, double tol) const {
    thread_local std::vector<int> c;
    c.clear();
    cutting_into(b, tol, c);
    return !c.empty();
  }
  const Vec3& centre(int i) const { return pos_[i]; }
  double radius(int i) const { return rad_[i]; }
  /// the (at most) k spheres b cuts deepest, deepest first (ties by index)
  std::vector<int> deepest(const Ball& b, double tol, std::size_t k) const {
    thread_local std::vector<int> c;
    thread_local std::vector<std::pair<double, int>> d;
    c.clear();
    d.clear();
    cutting_into(b, tol, c);
    for (int i : c)
      d.emplace_back((b.c - pos_[i]).norm() - rad_[i], i);
    // (depth, index) order: a stable sort by depth of the index-sorted list
    if (d.size() > k) {
      std::partial_sort(d.begin(), d.begin() + static_cast<long>(k), d.end());
      d.resize(k);
    } else {
      std::sort(d.begin(), d.end());
    }
    std::vector<int> out(d.size());
    for (std::size_t i = 0; i < d.size(); ++i)
      out[i] = d[i].second;
    return out;
  }
  /// the ball shrunk (centre kept) until it cuts no sphere
  Ball shrink(Ball b) const {
    thread_local std::vector<int> c;
    c.clear();
    cutting_into(b, 0.0, c);
    for (int i : c)
      b.r = std::max(0.0, std::min(b.r, (b.c - pos_[i]).norm() - rad_[i]));
    return b;
  }

private:
  struct Level {
    double rmax = 0;
    Vec3 lo = Vec3::Zero();
    double h[3]{};
    long dim[3]{};
    std::vector<long> start, fill;
    std::vector<int> items;
    long index(const Vec3& x) const {
      long c[3];
      for (int a = 0; a < 3; ++a)
        c[a] = std::clamp(static_cast<long>((x[a] - lo[a]) / h[a]), 0L, dim[a] - 1);
      return (c[0] * dim[1] + c[1]) * dim[2] + c[2];
    }
  };
  const std::vector<Vec3>& pos_;
  const std::vector<double>& rad_;
  std::vector<Level> levels_;
};

/// Solves the maximal-ball problem, adding every sphere the result cuts (found with
/// the grid) to the constraints and solving again, until the ball cuts nothing.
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
  for (int it = 0; it < 40; ++it) {
    const std::vector<int> cut = g.deepest(b, opt.tol * b.r, 12);
    if (cut.empty())
      return b;
    for (int q : cut)
      p.add(g.centre(q), g.radius(q));
    b = max_ball(p, b, opt.optimizer, opt.tol, st);
  }
  return g.shrink(b);
}

} // namespace

namespace {

void add_solve_stats(SolveStats& a, const SolveStats& b) {
  a.calls += b.calls;
  a.evaluations += b.evaluations;
  a.failures += b.failures;
  a.max_constraints = std::max(a.max_constraints, b.max_constraints);
  a.max_evaluations = std::max(a.max_evaluations, b.max_evaluations);
}

bool inside_walls(const Ball& b, const Options& opt) {
  if (!opt.walls)
    return true;
  for (int a = 0; a < 3; ++a)
    if (std::min(b.c[a] - opt.wall_lo[a], opt.wall_hi[a] - b.c[a]) - b.r < -opt.tol * b.r)
      return false;
  return true;
}

// METHODS 6.2: the inscribed void sphere of one tetrahedron
Ball tet_inscribed(const Triangulation& tri, int t, const std::vector<Vec3>& pos,
                   const std::vector<double>& radius, const Options& opt, Stats& st,
                   const SphereGrid& grid) {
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
  std::vector<int> cut;
  if (tb.found) {
    cut = grid.deepest(tb.ball, opt.tol * tb.ball.r, 12);
    if (cut.empty() && inside_walls(tb.ball, opt)) {
      ++st.closed_form;
      return tb.ball;
    }
  }
  ++st.closed_form_rejected;
  // METHODS 6.2 fallback: maximal ball with the four spheres and every sphere the
  // tangent ball cuts as constraints (more are added while the result cuts any)
  BallProblem p;
  walls_into(p, opt);
  p.n_own = 4;
  p.lo = p.hi = c[0];
  for (int k = 0; k < 4; ++k) {
    p.add(c[k], r[k]);
    p.lo = p.lo.cwiseMin(c[k]);
    p.hi = p.hi.cwiseMax(c[k]);
  }
  for (int j : cut)
    if (std::find(v.begin(), v.end(), j) == v.end())
      p.add(pos[j], radius[j]);
  // the constrained maximisation is the fallback for both optimizers (the study's cost
  // has its minimum 0 at the tangent ball, which was rejected here)
  Options o = opt;
  o.optimizer = Optimizer::constrained;
  const Ball centroid{(c[0] + c[1] + c[2] + c[3]) / 4.0, 0.0};
  return feasible_max_ball(p, tb.found ? tb.ball : centroid, grid, o, st.solver);
}

} // namespace

namespace {

struct Dom {
  std::vector<int> tets, verts, nbrs;
  std::vector<int> extra; // sorted: vertices of the adjacent tetrahedra that are not in verts
  std::vector<int> cut;   // spheres the ball may cut (grid superset for rule 1)
  Ball ball;
  int ctet = -1;         // tetrahedron containing the ball centre (nearest hull one if outside)
  bool c_inside = false; // the centre is inside the convex hull (in a tetrahedron)
  int ver = 0;
  bool alive = true;
};

class NewMerger {
public:
  NewMerger(Network& net, const std::vector<Vec3>& pos, const std::vector<double>& rad,
            const Options& opt, const SphereGrid& grid)
      : net_(net), tri_(net.tri), pos_(pos), rad_(rad), opt_(opt), grid_(grid) {
    const int nt = static_cast<int>(tri_.n_tets());
    nth_ = opt.threads > 0 ? opt.threads : omp_get_max_threads();
    d_.resize(nt);
    dom_of_.resize(nt);
#pragma omp parallel for num_threads(nth_) schedule(dynamic, 1024)
    for (int t = 0; t < nt; ++t) {
      Dom& d = d_[t];
      d.tets = {t};
      d.verts.assign(tri_.vert[t].begin(), tri_.vert[t].end());
      sort_unique(d.verts);
      for (int u : tri_.nbr[t])
        if (u >= 0)
          d.nbrs.push_back(u);
      sort_unique(d.nbrs);
      for (int u : d.nbrs)
        for (int v : tri_.vert[u])
          if (!std::binary_search(d.verts.begin(), d.verts.end(), v))
            d.extra.push_back(v);
      sort_unique(d.extra);
      d.ball = net.tet_ball[t];
      find_cutters(d);
      d.ctet = tri_.locate(d.ball.c, t, &d.c_inside);
      dom_of_[t] = t;
    }
  }

  void run() {
    long m3 = 0;
    do {
      net_.stats.merges_primary += step(true);
      m3 = step(false);
      net_.stats.merges_gamma += m3;
      ++net_.stats.merge_rounds;
    } while (m3 > 0 && net_.stats.merge_rounds < 100);
    // pores
    const int nt = static_cast<int>(tri_.n_tets());
    std::vector<int> pore_id(nt, -1);
    net_.tet_pore.assign(nt, -1);
    for (int a = 0; a < nt; ++a) {
      if (!d_[a].alive)
        continue;
      pore_id[a] = static_cast<int>(net_.pores.size());
      Pore p;
      p.centre = d_[a].ball.c;
      p.radius = d_[a].ball.r;
      p.host_tet = d_[a].ctet;
      if (dom_of_[d_[a].ctet] != a)
        ++net_.stats.centre_outside;
      net_.pores.push_back(p);
      for (int t : d_[a].tets)
        net_.tet_pore[t] = pore_id[a];
    }
  }

private:
  struct Item {
    double key;
    int a, b, va, vb;
    bool operator<(const Item& o) const {
      return key < o.key || (key == o.key && (a > o.a || (a == o.a && b > o.b)));
    }
  };

  // METHODS 6.3 rule 1: xi = delta / d of the void sphere of `a` against the solid
  // spheres of `b` that are not its own; returns the largest (or -1 when none cut it)
  double rule1_xi(const Dom& a, const Dom& b) const {
    // only the spheres of a.cut can cut a's ball (a superset; the max does not depend on
    // the order)
    double best = -1;
    const double tolr = opt_.tol * a.ball.r;
    for (int p : a.cut) {
      if (!std::binary_search(b.verts.begin(), b.verts.end(), p) ||
          std::binary_search(a.verts.begin(), a.verts.end(), p))
        continue;
      const double delta = a.ball.r + rad_[p] - (a.ball.c - pos_[p]).norm();
      if (delta > tolr)
        best = std::max(best, delta / (2.0 * a.ball.r));
    }
    return best;
  }

  // the spheres that cut d's ball by more than half rule 1's tolerance (a superset of those
  // rule 1 counts: the rounding of the two tests is far below the tolerance)
  void find_cutters(Dom& d) const {
    d.cut.clear();
    grid_.cutting_into(d.ball, 0.5 * opt_.tol * d.ball.r, d.cut);
  }

  // violation key of the pair (a, b) for the primary (rules 1-2) or gamma (rule 3) step;
  // negative: no violation
  double evaluate(int a, int b, bool primary) const {
    const Dom &A = d_[a], &B = d_[b];
    if (primary) {
      const double xi = std::max(rule1_xi(A, B), rule1_xi(B, A));
      // rule 2: a centre in the void between the hull and a wall is in no sub-domain,
      // so it asks no merge (data-schema/porenet.md "Boundary handling"); counting the
      // hull tetrahedron nearest it chained wall pores into sheets along the walls
      const bool centre =
          (A.c_inside && dom_of_[A.ctet] == b) || (B.c_inside && dom_of_[B.ctet] == a);
      if (xi > 0)
        return xi;
      return centre ? 0.0 : -1.0;
    }
    const double g = gamma_overlap(A.ball, B.ball); // rule 3
    return g > opt_.gamma_th + opt_.tol ? g : -1.0;
  }

  long step(bool primary) {
    std::priority_queue<Item> q;
    const int nt = static_cast<int>(d_.size());
    // the first keys in parallel (read-only); the static schedule gives thread i the i-th
    // block of domains, so the concatenation is in domain order
    std::vector<std::vector<Item>> first(nth_);
#pragma omp parallel num_threads(nth_)
    {
      std::vector<Item>& mine = first[omp_get_thread_num()];
#pragma omp for schedule(static)
      for (int a = 0; a < nt; ++a) {
        if (!d_[a].alive)
          continue;
        for (int b : d_[a].nbrs) {
          if (b <= a)
            continue;
          const double k = evaluate(a, b, primary);
          if (k >= 0)
            mine.push_back(Item{k, a, b, d_[a].ver, d_[b].ver});
        }
      }
    }
    std::vector<Item> all;
    for (const auto& v : first)
      all.insert(all.end(), v.begin(), v.end());
    first = {};
    q = std::priority_queue<Item>(std::less<Item>(), std::move(all));
    long merges = 0;
    while (!q.empty()) {
      const Item it = q.top();
      q.pop();
      if (!d_[it.a].alive || !d_[it.b].alive || d_[it.a].ver != it.va || d_[it.b].ver != it.vb)
        continue;
      const int s = merge(it.a, it.b);
      ++merges;
      for (int n : d_[s].nbrs) {
        const double k = evaluate(s, n, primary);
        if (k >= 0)
          q.push(Item{k, std::min(s, n), std::max(s, n), d_[std::min(s, n)].ver,
                      d_[std::max(s, n)].ver});
      }
    }
    return merges;
  }

  // the sub-domain's spheres (first) and its neighbours' (METHODS 6.2)
  BallProblem problem(const Dom& d) const {
    BallProblem p;
    walls_into(p, opt_);
    const std::size_t m = d.verts.size() + d.extra.size();
    p.x.reserve(m);
    p.y.reserve(m);
    p.z.reserve(m);
    p.r.reserve(m);
    p.lo = p.hi = pos_[d.verts[0]];
    for (int v : d.verts) {
      p.add(pos_[v], rad_[v]);
      p.lo = p.lo.cwiseMin(pos_[v]);
      p.hi = p.hi.cwiseMax(pos_[v]);
    }
    p.n_own = static_cast<int>(d.verts.size());
    for (int v : d.extra)
      p.add(pos_[v], rad_[v]);
    return p;
  }

  static constexpr std::size_t kNearAbove = 48; ///< above: solve near the seeds (constraints)

  // the constraints of p whose gap to a seed ball is below twice the larger seed radius
  // (in p's order)
  static BallProblem near_seeds(const BallProblem& p, const Ball (&seeds)[2]) {
    BallProblem q;
    q.lo = p.lo;
    q.hi = p.hi;
    q.walls = p.walls;
    q.wall_lo = p.wall_lo;
    q.wall_hi = p.wall_hi;
    const double reach = 2.0 * std::max(seeds[0].r, seeds[1].r);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 x(p.x[i], p.y[i], p.z[i]);
      bool keep = false;
      for (const Ball& s : seeds)
        keep = keep || (x - s.c).norm() - p.r[i] - s.r < reach;
      if (keep) {
        q.add(x, p.r[i]);
        if (static_cast<int>(i) < p.n_own)
          ++q.n_own;
      }
    }
    return q;
  }

  int merge(int a, int b) {
    if (d_[a].tets.size() < d_[b].tets.size())
      std::swap(a, b);
    Dom &S = d_[a], &O = d_[b];
    const Ball seeds[2] = {S.ball.r >= O.ball.r ? S.ball : O.ball,
                           S.ball.r >= O.ball.r ? O.ball : S.ball};
    const int hint = S.ball.r >= O.ball.r ? S.ctet : O.ctet;
    for (int t : O.tets)
      dom_of_[t] = a;
    S.tets.insert(S.tets.end(), O.tets.begin(), O.tets.end());
    std::vector<int> verts;
    std::set_union(S.verts.begin(), S.verts.end(), O.verts.begin(), O.verts.end(),
                   std::back_inserter(verts));
    S.verts.swap(verts);
    // the vertices of the tetrahedra adjacent to S u O, not its own: (extra(S) u extra(O))
    // minus the merged vertices (the tetrahedra between S and O have only those)
    std::vector<int> ex, ex2;
    std::set_union(S.extra.begin(), S.extra.end(), O.extra.begin(), O.extra.end(),
                   std::back_inserter(ex));
    std::set_difference(ex.begin(), ex.end(), S.verts.begin(), S.verts.end(),
                        std::back_inserter(ex2));
    S.extra.swap(ex2);
    std::vector<int> nb;
    std::set_union(S.nbrs.begin(), S.nbrs.end(), O.nbrs.begin(), O.nbrs.end(),
                   std::back_inserter(nb));
    S.nbrs.swap(nb);
    S.nbrs.erase(
        std::remove_if(S.nbrs.begin(), S.nbrs.end(), [&](int x) { return x == a || x == b; }),
        S.nbrs.end());
    for (int n : O.nbrs) {
      if (n == a)
        continue;
      auto& nn = d_[n].nbrs;
      for (int& x : nn)
        if (x == b)
          x = a;
      sort_unique(nn);
    }
    O.alive = false;
    O.tets.clear();
    O.tets.shrink_to_fit();
    O.verts.clear();
    O.verts.shrink_to_fit();
    O.nbrs.clear();
    O.extra = {};
    O.cut = {};
    ++S.ver;
    // METHODS 6.2: recompute the merged sub-domain's inscribed sphere, seeded by the parts'
    BallProblem p = problem(S);
    Ball best;
    bool done = false;
    if (opt_.optimizer == Optimizer::constrained) {
      for (const Ball& s : seeds) {
        if (clearance(p, s) >= -opt_.tol * s.r && !grid_.cuts_any(s, opt_.tol * s.r) &&
            locked(p, s, 10 * opt_.tol * s.r)) {
          best = s;
          done = true;
          ++net_.stats.fast_path;
          break;
        }
      }
    }
    if (!done) {
      // a large sub-domain: the constrained solve starts from the spheres near the seeds
      // only (the others cannot bind near them, and any the result cuts is added by
      // feasible_max_ball from the grid), so its cost does not grow with the sub-domain
      if (opt_.optimizer == Optimizer::constrained && p.size() > kNearAbove)
        p = near_seeds(p, seeds);
      best = feasible_max_ball(p, seeds[0], grid_, opt_, net_.stats.solver);
      if (opt_.optimizer == Optimizer::constrained && seeds[1].r > 0 &&
          (seeds[1].c - seeds[0].c).norm() > opt_.tol * seeds[0].r) {
        const Ball b2 = feasible_max_ball(p, seeds[1], grid_, opt_, net_.stats.solver);
        if (b2.r > best.r)
          best = b2;
      }
    }
    S.ball = best;
    find_cutters(S);
    S.ctet = tri_.locate(best.c, hint, &S.c_inside);
    return a;
  }

  Network& net_;
  const Triangulation& tri_;
  const std::vector<Vec3>& pos_;
  const std::vector<double>& rad_;
  const Options& opt_;
  const SphereGrid& grid_;
  std::vector<Dom> d_;
  std::vector<int> dom_of_;
  int nth_ = 1;
};

// groups (union-find roots) -> pores numbered in order of first tetrahedron
void pores_from_groups(Network& net, UnionFind& uf) {
  const int nt = static_cast<int>(net.tri.n_tets());
  std::vector<int> id(nt, -1);
  net.tet_pore.assign(nt, -1);
  for (int t = 0; t < nt; ++t) {
    const int g = uf.find(t);
    if (id[g] < 0) {
      id[g] = static_cast<int>(net.pores.size());
      net.pores.emplace_back();
    }
    const int p = id[g];
    net.tet_pore[t] = p;
    Pore& P = net.pores[p];
    if (P.host_tet < 0 || net.tet_ball[t].r > P.radius) {
      P.host_tet = t;
      P.radius = net.tet_ball[t].r;
      P.centre = net.tet_ball[t].c;
    }
  }
}

struct FaceSizer {
  const Triangulation& tri;
  const std::vector<Vec3>& pos;
  const std::vector<double>& rad;
  const Options& opt;
  const SphereGrid& grid;
  std::vector<SolveStats> pst; ///< plane-solver counters per thread
  std::vector<double> r_sphere, r_disk;
  std::vector<Vec3> centre;
  std::vector<double> area;

  FaceSizer(const Triangulation& t, const std::vector<Vec3>& p, const std::vector<double>& r,
            const Options& o, const SphereGrid& g, int nth)
      : tri(t), pos(p), rad(r), opt(o), grid(g), pst(nth), r_sphere(4 * t.n_tets(), -1.0),
        r_disk(4 * t.n_tets(), -1.0), centre(4 * t.n_tets()), area(4 * t.n_tets(), 0.0) {}

  /// sizes of the faces (t, k) of the list not yet computed, in parallel (each face is
  /// independent and writes only its own and its twin's slots: the same for any thread count)
  void compute(const std::vector<std::array<int, 2>>& list) {
    const long n = static_cast<long>(list.size());
    const int nth = static_cast<int>(pst.size());
#pragma omp parallel for num_threads(nth) schedule(dynamic, 256)
    for (long i = 0; i < n; ++i)
      size(list[i][0], list[i][1]);
  }
  SolveStats stats() const {
    SolveStats s;
    for (const SolveStats& x : pst)
      add_solve_stats(s, x);
    return s;
  }

  // METHODS 6.4: sizes of face k of tetrahedron t (cached; the twin face gets the same)
  double size(int t, int k) {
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
    const double edge =
        std::max({(c[0] - c[1]).norm(), (c[1] - c[2]).norm(), (c[2] - c[0]).norm()});
    if (tb.found && tb.ball.r > edge)
      tb.found = false;
    PlaneProblem ps, pd;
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
    std::vector<int> have_s, have_d;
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
    bool ok_s = tb.found && tb.inside, ok_d = ok_s;
    if (tb.found) {
      int ns = 0, nd = 0; // at most 12 of each are added here (more later if needed)
      for (int j : grid.deepest(tb.ball, opt.tol * tb.ball.r, 1u << 30)) {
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
      bs = max_plane_ball(ps, seed, opt.tol, sst);
      for (int it = 0; it < 40; ++it) {
        bool added = false;
        for (int j : grid.deepest(bs, opt.tol * bs.r, 12))
          added = add_s(j) || added;
        if (!added)
          break;
        bs = max_plane_ball(ps, bs, opt.tol, sst);
      }
      bs = grid.shrink(bs);
    }
    double rd = tb.ball.r;
    if (!ok_d) {
      Ball bd = max_plane_ball(pd, seed, opt.tol, sst);
      for (int it = 0; it < 40; ++it) {
        bool added = false;
        int tries = 0;
        for (int j : grid.deepest(bd, 0.0, 1u << 30)) {
          if (add_d(j, bd))
            added = true;
          if (added && ++tries >= 12)
            break;
        }
        if (!added)
          break;
        bd = max_plane_ball(pd, bd, opt.tol, sst);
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
};

void l1_merge(Network& net, FaceSizer& fs) {
  const int nt = static_cast<int>(net.tri.n_tets());
  // L'0 pre-pass: coincident spheres (overlap > 99.9999 %) or a shared constriction
  // larger than either pore (than both spheres: a degenerate, flat pair)
  UnionFind uf(nt);
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 4; ++k) {
      const int u = net.tri.nbr[t][k];
      if (u <= t)
        continue;
      const Ball &a = net.tet_ball[t], &b = net.tet_ball[u];
      const bool same = gamma_overlap(a, b) > 0.999999;
      if (same || fs.size(t, k) > std::max(a.r, b.r))
        if (uf.unite(t, u))
          ++net.stats.merges_l0;
    }
  net.tet_group0.resize(nt);
  std::vector<int> gid(nt, -1);
  std::vector<Ball> gball;
  std::vector<int> ghost;
  for (int t = 0; t < nt; ++t) {
    const int g = uf.find(t);
    if (gid[g] < 0) {
      gid[g] = static_cast<int>(gball.size());
      gball.push_back(net.tet_ball[t]);
      ghost.push_back(t);
    }
    const int G = gid[g];
    net.tet_group0[t] = G;
    if (net.tet_ball[t].r > gball[G].r) {
      gball[G] = net.tet_ball[t];
      ghost[G] = t;
    }
  }
  const int ng = static_cast<int>(gball.size());
  std::vector<std::vector<int>> gadj(ng);
  for (int t = 0; t < nt; ++t)
    for (int u : net.tri.nbr[t])
      if (u >= 0 && net.tet_group0[u] != net.tet_group0[t])
        gadj[net.tet_group0[t]].push_back(net.tet_group0[u]);
  for (auto& a : gadj)
    sort_unique(a);
  std::vector<int> order(ng);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return gball[a].r > gball[b].r; });
  std::vector<int> gpore(ng, -1);
  for (int g : order) {
    if (gpore[g] >= 0)
      continue;
    const int p = static_cast<int>(net.pores.size());
    Pore P;
    P.centre = gball[g].c;
    P.radius = gball[g].r;
    P.host_tet = ghost[g];
    net.pores.push_back(P);
    gpore[g] = p;
    // the host absorbs its direct neighbours whose spheres overlap it
    for (int h : gadj[g])
      if (gpore[h] < 0 && (gball[g].c - gball[h].c).norm() < gball[g].r + gball[h].r)
        gpore[h] = p;
  }
  net.tet_pore.resize(nt);
  for (int t = 0; t < nt; ++t)
    net.tet_pore[t] = gpore[net.tet_group0[t]];
}

} // namespace

Network build_network(const std::vector<Vec3>& pos, const std::vector<double>& radius,
                      const std::vector<std::uint8_t>& use, const Options& opt) {
  const auto t_all = Clock::now();
  auto t0 = Clock::now();
  Network net(Triangulation(pos, radius, use));
  Stats& st = net.stats;
  const Triangulation& tri = net.tri;
  const int nt = static_cast<int>(tri.n_tets());
  st.tets = nt;
  st.hidden = static_cast<long>(tri.hidden.size());
  st.particles_used = use.empty() ? static_cast<long>(pos.size())
                                  : std::count_if(use.begin(), use.end(), [](auto x) { return x; });
  net.time.triangulation = since(t0);

  t0 = Clock::now();
  const int nth = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  const SphereGrid grid(pos, radius, use);
  net.tet_ball.resize(nt);
  // independent per tetrahedron: any thread count gives the same balls; the counters are
  // summed (and maxima taken) per thread
  std::vector<Stats> tst(nth);
#pragma omp parallel for num_threads(nth) schedule(dynamic, 256)
  for (int t = 0; t < nt; ++t)
    net.tet_ball[t] = tet_inscribed(tri, t, pos, radius, opt, tst[omp_get_thread_num()], grid);
  for (const Stats& s : tst) {
    st.closed_form += s.closed_form;
    st.closed_form_rejected += s.closed_form_rejected;
    add_solve_stats(st.solver, s.solver);
  }
  net.time.inscribed = since(t0);

  t0 = Clock::now();
  FaceSizer fs(tri, pos, radius, opt, grid, nth);
  if (opt.criterion == Criterion::new_technique) {
    NewMerger m(net, pos, radius, opt, grid);
    m.run();
  } else if (opt.criterion == Criterion::shire) {
    UnionFind uf(nt);
    for (int t = 0; t < nt; ++t)
      for (int u : tri.nbr[t])
        if (u > t && gamma_overlap(net.tet_ball[t], net.tet_ball[u]) > opt.gamma_th)
          if (uf.unite(t, u))
            ++st.merges_gamma;
    pores_from_groups(net, uf);
  } else {
    l1_merge(net, fs);
  }
  net.time.merging = since(t0);

  // METHODS 6.4 pores: volumes, void volumes (tet volume minus spherical sectors)
  t0 = Clock::now();
  {
    // per tetrahedron in parallel, summed per pore in tetrahedron order (the same sums)
    std::vector<double> tvol(nt), tvoid(nt);
    std::vector<std::uint8_t> tover(nt);
#pragma omp parallel for num_threads(nth) schedule(dynamic, 1024)
    for (int t = 0; t < nt; ++t) {
      const auto& v = tri.vert[t];
      const std::array<Vec3, 4> c{pos[v[0]], pos[v[1]], pos[v[2]], pos[v[3]]};
      const double vol = std::abs(tet_signed_volume(c[0], c[1], c[2], c[3]));
      double sectors = 0;
      bool overlap = false;
      for (int i = 0; i < 4; ++i) {
        const Vec3 &a = c[(i + 1) % 4], &b = c[(i + 2) % 4], &d = c[(i + 3) % 4];
        const double ri = radius[v[i]];
        // Omega_i R_i^3 / 3, corrected where the sphere crosses the opposite face
        sectors += sphere_in_tet(c[i], ri, a, b, d);
        for (int j = i + 1; j < 4; ++j)
          if ((c[i] - c[j]).norm() < (ri + radius[v[j]]) * (1 - 1e-9))
            overlap = true;
      }
      tvol[t] = vol;
      tvoid[t] = std::max(0.0, vol - sectors);
      tover[t] = overlap;
    }
    for (int t = 0; t < nt; ++t) {
      if (tover[t])
        ++st.overlap_tets;
      Pore& P = net.pores[net.tet_pore[t]];
      P.volume += tvol[t];
      P.void_volume += tvoid[t];
      ++P.n_tets;
    }
  }
  net.time.pores = since(t0);

  // METHODS 6.4 constrictions: shared faces of two pores, grouped by shared edges
  t0 = Clock::now();
  struct Face {
    int a, b, t, k;
  };
  std::vector<Face> faces;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 4; ++k) {
      const int u = tri.nbr[t][k];
      const int pa = net.tet_pore[t];
      if (u >= 0) {
        const int pb = net.tet_pore[u];
        if (u > t && pa != pb)
          faces.push_back({std::min(pa, pb), std::max(pa, pb), t, k});
        continue;
      }
      // hull face: the wall whose outward normal is nearest the face's outward normal
      const auto& v = tri.vert[t];
      const Vec3 &a = pos[v[(k + 1) % 4]], &b = pos[v[(k + 2) % 4]], &d = pos[v[(k + 3) % 4]];
      Vec3 n = (b - a).cross(d - a);
      if (n.dot(a - pos[v[k]]) < 0)
        n = -n;
      int ax = 0;
      for (int i = 1; i < 3; ++i)
        if (std::abs(n[i]) > std::abs(n[ax]))
          ax = i;
      const int w = 2 * ax + (n[ax] > 0 ? 1 : 0);
      net.pores[pa].walls |= static_cast<std::uint8_t>(1u << w);
      faces.push_back({pa, static_cast<int>(wall_code(w)), t, k});
    }
  std::sort(faces.begin(), faces.end(), [](const Face& x, const Face& y) {
    return x.a != y.a ? x.a < y.a : x.b != y.b ? x.b < y.b : x.t != y.t ? x.t < y.t : x.k < y.k;
  });
  {
    std::vector<std::array<int, 2>> need(faces.size());
    for (std::size_t i = 0; i < faces.size(); ++i)
      need[i] = {faces[i].t, faces[i].k};
    fs.compute(need);
  }
  for (std::size_t i0 = 0; i0 < faces.size();) {
    std::size_t i1 = i0;
    while (i1 < faces.size() && faces[i1].a == faces[i0].a && faces[i1].b == faces[i0].b)
      ++i1;
    const int m = static_cast<int>(i1 - i0);
    UnionFind uf(m);
    std::vector<std::pair<std::pair<int, int>, int>> edges;
    for (int f = 0; f < m; ++f) {
      const Face& F = faces[i0 + f];
      int v[3];
      for (int j = 0, n = 0; j < 4; ++j)
        if (j != F.k)
          v[n++] = tri.vert[F.t][j];
      for (int e = 0; e < 3; ++e) {
        const int x = v[e], y = v[(e + 1) % 3];
        edges.push_back({{std::min(x, y), std::max(x, y)}, f});
      }
    }
    std::sort(edges.begin(), edges.end());
    for (std::size_t e = 1; e < edges.size(); ++e)
      if (edges[e].first == edges[e - 1].first)
        uf.unite(edges[e].second, edges[e - 1].second);
    std::vector<int> cid(m, -1);
    const std::size_t first = net.constrictions.size();
    for (int f = 0; f < m; ++f) {
      const int g = uf.find(f);
      if (cid[g] < 0) {
        cid[g] = static_cast<int>(net.constrictions.size());
        Constriction c;
        c.pore_a = faces[i0].a;
        c.pore_b = faces[i0].b;
        net.constrictions.push_back(c);
      }
      const Face& F = faces[i0 + f];
      fs.size(F.t, F.k);
      const std::size_t fi = 4 * static_cast<std::size_t>(F.t) + F.k;
      Constriction& C = net.constrictions[cid[g]];
      if (fs.r_sphere[fi] > C.radius) {
        C.radius = fs.r_sphere[fi];
        C.centre = fs.centre[fi];
      }
      C.radius_disk = std::max(C.radius_disk, fs.r_disk[fi]);
      C.area += fs.area[fi];
      ++C.n_faces;
    }
    (void)first;
    i0 = i1;
  }
  net.face_radius = fs.r_sphere;
  st.plane_solver = fs.stats();
  net.time.constrictions = since(t0);

  // METHODS 6.4 distributions (interior pores and constrictions; all if none)
  t0 = Clock::now();
  for (const Pore& p : net.pores)
    if (p.walls)
      ++st.boundary_pores;
  for (const Constriction& c : net.constrictions)
    if (c.pore_b < 0 || net.pores[c.pore_a].walls || net.pores[c.pore_b].walls)
      ++st.boundary_constrictions;
  {
    std::vector<std::pair<double, double>> pd; // diameter, void volume
    for (const Pore& p : net.pores)
      if (!p.walls)
        pd.emplace_back(2 * p.radius, p.void_volume);
    if (pd.empty())
      for (const Pore& p : net.pores)
        pd.emplace_back(2 * p.radius, p.void_volume);
    std::sort(pd.begin(), pd.end());
    double vtot = 0;
    for (auto& x : pd)
      vtot += x.second;
    double acc = 0;
    for (std::size_t i = 0; i < pd.size(); ++i) {
      net.psd_number.size.push_back(pd[i].first);
      net.psd_number.cum.push_back(double(i + 1) / pd.size());
      acc += pd[i].second;
      net.psd_volume.size.push_back(pd[i].first);
      net.psd_volume.cum.push_back(vtot > 0 ? acc / vtot : double(i + 1) / pd.size());
    }
    std::vector<double> cd;
    for (const Constriction& c : net.constrictions)
      if (c.pore_b >= 0 && !net.pores[c.pore_a].walls && !net.pores[c.pore_b].walls)
        cd.push_back(2 * c.radius);
    if (cd.empty())
      for (const Constriction& c : net.constrictions)
        cd.push_back(2 * c.radius);
    std::sort(cd.begin(), cd.end());
    for (std::size_t i = 0; i < cd.size(); ++i) {
      net.csd_number.size.push_back(cd[i]);
      net.csd_number.cum.push_back(double(i + 1) / cd.size());
    }
  }
  net.time.distributions = since(t0);
  net.time.total = since(t_all);
  return net;
}

} // namespace erodem::porenet
