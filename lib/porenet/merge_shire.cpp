// Criterion "shire" (Shire et al. 2016): tetrahedra whose void spheres overlap by more than
// gamma_th (METHODS 6.3) are united, without recomputing the spheres.
#include "porenet/network_detail.hpp"

namespace erodem::porenet::detail {

namespace {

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

} // namespace

void merge_shire(Network& net, const Options& opt) {
  const Triangulation& tri = net.tri;
  const int nt = static_cast<int>(tri.n_tets());
  UnionFind uf(nt);
  for (int t = 0; t < nt; ++t)
    for (int u : tri.nbr[t])
      if (u > t && gamma_overlap(net.tet_ball[t], net.tet_ball[u]) > opt.gamma_th)
        if (uf.unite(t, u))
          ++net.stats.merges_gamma;
  pores_from_groups(net, uf);
}

} // namespace erodem::porenet::detail
