#include "porenet/network.hpp"
#include "core/error.hpp"
#include "porenet/face_sizer.hpp"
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
  throw UsageError("merging criterion '" + s + "': not one of new, shire, l1");
}
std::string to_string(Criterion c) {
  return c == Criterion::new_technique ? "new" : c == Criterion::shire ? "shire" : "l1";
}
Optimizer parse_optimizer(const std::string& s) {
  if (s == "constrained")
    return Optimizer::constrained;
  if (s == "study")
    return Optimizer::study;
  if (s == "slsqp")
    return Optimizer::slsqp;
  throw UsageError("inscribed-sphere optimizer '" + s + "': not one of constrained, study, slsqp");
}
std::string to_string(Optimizer o) {
  return o == Optimizer::constrained ? "constrained" : o == Optimizer::study ? "study" : "slsqp";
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
} // namespace

using namespace detail;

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
  std::vector<std::uint8_t> half_free(nt);
#pragma omp parallel for num_threads(nth) schedule(dynamic, 256)
  for (int t = 0; t < nt; ++t) {
    bool hf = false;
    net.tet_ball[t] = tet_inscribed(tri, t, pos, radius, opt, tst[omp_get_thread_num()], grid, hf);
    half_free[t] = hf;
  }
  for (const Stats& s : tst) {
    st.closed_form += s.closed_form;
    st.closed_form_rejected += s.closed_form_rejected;
    add_solve_stats(st.solver, s.solver);
  }
  net.time.inscribed = since(t0);

  t0 = Clock::now();
  FaceSizer fs(tri, pos, radius, opt, grid, nth);
  if (opt.criterion == Criterion::new_technique)
    merge_new(net, pos, radius, opt, grid, half_free);
  else if (opt.criterion == Criterion::shire)
    merge_shire(net, opt);
  else
    merge_l1(net, fs);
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
      st.zero_radius_tets += !(net.tet_ball[t].r > 0.0);
      Pore& P = net.pores[net.tet_pore[t]];
      P.volume += tvol[t];
      P.void_volume += tvoid[t];
      ++P.n_tets;
    }
  }
  for (const Pore& P : net.pores)
    st.zero_radius_pores += !(P.radius > 0.0);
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
