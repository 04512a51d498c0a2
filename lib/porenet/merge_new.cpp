// METHODS 6.3, criterion "new": rules 1-3 on sub-domains of tetrahedra, with the void
// sphere of every merged sub-domain recomputed (the study's technique).
#include "porenet/network_detail.hpp"
#include <boost/container/small_vector.hpp>
#include <limits>
#include <omp.h>
#include <queue>

namespace erodem::porenet::detail {

namespace {

// index lists with room for a tetrahedron's own (4 vertices, 4 neighbours, 4 extra
// vertices) inline: building the 10^5-10^6 single-tetrahedron sub-domains allocates nothing
using IdxVec = boost::container::small_vector<int, 4>;

struct Dom {
  IdxVec tets, verts, nbrs;
  IdxVec extra;         // sorted: vertices of the adjacent tetrahedra that are not in verts
  std::vector<int> cut; // spheres the ball may cut (grid superset for rule 1)
  Ball ball;
  int ctet = -1;         // tetrahedron containing the ball centre (nearest hull one if outside)
  bool c_inside = false; // the centre is inside the convex hull (in a tetrahedron)
  int ver = 0;
  bool alive = true;
};

class NewMerger {
public:
  NewMerger(Network& net, const std::vector<Vec3>& pos, const std::vector<double>& rad,
            const Options& opt, const SphereGrid& grid, const std::vector<std::uint8_t>& half_free)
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
      if (half_free.empty() || !half_free[t]) // else no sphere cuts it by tol R / 2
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

  // the sub-domain's spheres (first) and its neighbours' (METHODS 6.2), into p
  void problem(const Dom& d, BallProblem& p) const {
    p.clear();
    walls_into(p, opt_);
    for (int v : d.verts)
      p.add_own(pos_[v], rad_[v]);
    for (int v : d.extra)
      p.add(pos_[v], rad_[v]);
  }

  static constexpr std::size_t kNearAbove = 48; ///< above: solve near the seeds (constraints)

  // the constraints of p whose gap to a seed ball is below twice the larger seed radius
  // (in p's order)
  static void near_seeds(const BallProblem& p, const Ball (&seeds)[2], BallProblem& q) {
    q.clear();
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
  }

  // out = a u b (sorted), then swapped into a: out keeps a's old buffer, so the merges
  // reuse capacity instead of allocating
  static void union_into(IdxVec& a, const IdxVec& b, IdxVec& out) {
    out.clear();
    std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
    a.swap(out);
  }

  // the fast path of merge: a seed ball that cuts no sphere and no wall and is locked by
  // the sub-domain's spheres (its verts and extra: the problem() of S) is the merged
  // sub-domain's maximal ball. Only the spheres within 20 tol R of the ball can take part
  // in the tests (cut: gap < -tol R, locked: gap <= 10 tol R), so they come from the grid
  // and the problem of S is not built; they keep the problem's order (verts, then extra,
  // each ascending), so the tests see exactly the rows they would see in problem(S)
  bool keeps_seed(const Dom& S, const Ball& s) {
    const double cut_tol = opt_.tol * s.r, act_tol = 10 * opt_.tol * s.r;
    near_idx_.clear();
    // (the smallest normal double keeps a gap of exactly 0 in when R = 0)
    grid_.cutting_into(s, -(2 * act_tol + 1e-12 * s.r + std::numeric_limits<double>::min()),
                       near_idx_);
    near_key_.clear();
    for (int q : near_idx_) {
      if ((s.c - pos_[q]).norm() - rad_[q] - s.r < -cut_tol)
        return false; // the grid's cut test (SphereGrid::cuts_any)
      if (std::binary_search(S.verts.begin(), S.verts.end(), q))
        near_key_.emplace_back(0, q);
      else if (std::binary_search(S.extra.begin(), S.extra.end(), q))
        near_key_.emplace_back(1, q);
    }
    std::sort(near_key_.begin(), near_key_.end());
    BallProblem& p = prob_;
    p.clear();
    walls_into(p, opt_);
    for (const auto& [k, q] : near_key_)
      p.add(pos_[q], rad_[q]);
    return clearance(p, s) >= -cut_tol && locked(p, s, act_tol);
  }

  int merge(int a, int b) {
    if (d_[a].tets.size() < d_[b].tets.size())
      std::swap(a, b);
    Dom &S = d_[a], &O = d_[b];
    const bool seed0_is_s = S.ball.r >= O.ball.r; // the larger ball is tried first
    const Ball seeds[2] = {seed0_is_s ? S.ball : O.ball, seed0_is_s ? O.ball : S.ball};
    const int hint = seed0_is_s ? S.ctet : O.ctet;
    const bool seed0_in = seed0_is_s ? S.c_inside : O.c_inside; // where hint's centre lies
    int kept = -1; // the seed kept as the merged ball (fast path), if any
    for (int t : O.tets)
      dom_of_[t] = a;
    S.tets.insert(S.tets.end(), O.tets.begin(), O.tets.end());
    union_into(S.verts, O.verts, tmp_);
    // the vertices of the tetrahedra adjacent to S u O, not its own: (extra(S) u extra(O))
    // minus the merged vertices (the tetrahedra between S and O have only those)
    union_into(S.extra, O.extra, tmp_);
    tmp_.clear();
    std::set_difference(S.extra.begin(), S.extra.end(), S.verts.begin(), S.verts.end(),
                        std::back_inserter(tmp_));
    S.extra.swap(tmp_);
    union_into(S.nbrs, O.nbrs, tmp_);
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
    std::vector<int> o_cut = std::move(O.cut);
    O.cut = {};
    ++S.ver;
    // METHODS 6.2: recompute the merged sub-domain's inscribed sphere, seeded by the parts'
    Ball best;
    bool done = false;
    if (is_constrained(opt_.optimizer)) {
      for (int k = 0; k < 2; ++k) {
        if (keeps_seed(S, seeds[k])) {
          best = seeds[k];
          kept = k;
          done = true;
          ++net_.stats.fast_path;
          break;
        }
      }
    }
    if (!done) {
      BallProblem& p = prob_;
      problem(S, p);
      // a large sub-domain: the constrained solve starts from the spheres near the seeds
      // only (the others cannot bind near them, and any the result cuts is added by
      // feasible_max_ball from the grid), so its cost does not grow with the sub-domain
      if (is_constrained(opt_.optimizer) && p.size() > kNearAbove) {
        near_seeds(p, seeds, near_);
        std::swap(p, near_);
      }
      best = feasible_max_ball(p, seeds[0], grid_, opt_, net_.stats.solver);
      if (is_constrained(opt_.optimizer) && seeds[1].r > 0 &&
          (seeds[1].c - seeds[0].c).norm() > opt_.tol * seeds[0].r) {
        const Ball b2 = feasible_max_ball(p, seeds[1], grid_, opt_, net_.stats.solver);
        if (b2.r > best.r)
          best = b2;
      }
    }
    S.ball = best;
    // the cutters depend on the ball alone: a kept seed brings its part's
    if (kept >= 0 && (kept == 0) == seed0_is_s) {
      // S's own ball: S.cut holds its cutters already
    } else if (kept >= 0) {
      S.cut = std::move(o_cut);
    } else {
      find_cutters(S);
    }
    if (kept == 0 && seed0_in) {
      // the centre of the larger seed, in the hull: it lies in its own tetrahedron (the
      // hint), where locate's walk from the hint ends at once when the centre is strictly
      // inside (on a face, locate might name the neighbour across it; both contain the
      // centre). Not for the other seed or a centre outside the hull: there the walk from
      // the hint may end in another tetrahedron than the one stored with that seed.
      S.ctet = hint;
      S.c_inside = true;
    } else {
      S.ctet = tri_.locate(best.c, hint, &S.c_inside);
    }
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
  IdxVec tmp_;              // scratch of merge's set operations
  BallProblem prob_, near_; // scratch problems of merge (the queue is serial)
  std::vector<int> near_idx_;
  std::vector<std::pair<int, int>> near_key_;
};

} // namespace

void merge_new(Network& net, const std::vector<Vec3>& pos, const std::vector<double>& radius,
               const Options& opt, const SphereGrid& grid,
               const std::vector<std::uint8_t>& half_free) {
  NewMerger m(net, pos, radius, opt, grid, half_free);
  m.run();
}

} // namespace erodem::porenet::detail
