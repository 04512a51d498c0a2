// Criterion "l1" (Reboul 2008, Seblany 2018): an L'0 pre-pass unites coincident spheres and
// flat pairs, then the largest groups host their direct overlapping neighbours.
#include "porenet/face_sizer.hpp"

namespace erodem::porenet::detail {

void merge_l1(Network& net, FaceSizer& fs) {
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

} // namespace erodem::porenet::detail
