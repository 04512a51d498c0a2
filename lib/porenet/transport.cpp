#include "porenet/transport.hpp"
#include "core/rng.hpp"
#include <algorithm>
#include <cmath>

namespace erodem::porenet {

PoreGraph graph_of(const Network& n) {
  PoreGraph g;
  g.tet_vert = n.tri.vert;
  g.tet_nbr = n.tri.nbr;
  g.tet_pore = n.tet_pore;
  g.pores = n.pores;
  g.constrictions = n.constrictions;
  return g;
}

int locate_walk(const PoreGraph& g, const std::vector<Vec3>& pos, const Vec3& p, int start) {
  const int nt = static_cast<int>(g.tet_vert.size());
  if (nt == 0)
    return -1;
  int t = std::clamp(start, 0, nt - 1);
  for (int step = 0; step < 4 * nt + 16; ++step) {
    const auto& v = g.tet_vert[t];
    const double vol = tet_signed_volume(pos[v[0]], pos[v[1]], pos[v[2]], pos[v[3]]);
    int exit = -1;
    double worst = 0;
    for (int k = 0; k < 4; ++k) {
      std::array<Vec3, 4> q{pos[v[0]], pos[v[1]], pos[v[2]], pos[v[3]]};
      q[k] = p;
      const double b = tet_signed_volume(q[0], q[1], q[2], q[3]) / vol; // barycentric k
      if (b < worst - 1e-12) {
        worst = b;
        exit = k;
      }
    }
    if (exit < 0)
      return t;
    const int u = g.tet_nbr[t][exit];
    if (u < 0)
      return t; // outside the hull: the hull tetrahedron
    t = u;
  }
  // the walk did not end (degenerate geometry): the tetrahedron p is most inside
  int best = 0;
  double bmin = -1e300;
  for (int s = 0; s < nt; ++s) {
    const auto& v = g.tet_vert[s];
    const auto l = barycentric({pos[v[0]], pos[v[1]], pos[v[2]], pos[v[3]]}, p);
    const double m = std::min({l[0], l[1], l[2], l[3]});
    if (m > bmin) {
      bmin = m;
      best = s;
    }
  }
  return best;
}

TransportResult transport_fines(const PoreGraph& g, const std::vector<Vec3>& pos,
                                const std::vector<double>& radius,
                                const std::vector<std::uint8_t>& detachable,
                                const TransportOptions& opt) {
  TransportResult res;
  const int np = static_cast<int>(g.pores.size());
  const int outlet = 2 * opt.axis + (opt.direction > 0 ? 1 : 0);
  // per pore: its downstream constrictions (METHODS 6.5)
  std::vector<std::vector<std::pair<int, int>>> down(np); // (constriction, next pore or -1 = out)
  auto flow = [&](const Vec3& x) { return opt.direction * x[opt.axis]; };
  for (int c = 0; c < static_cast<int>(g.constrictions.size()); ++c) {
    const Constriction& k = g.constrictions[c];
    if (k.pore_b < 0) {
      if (wall_of_code(k.pore_b) == outlet)
        down[k.pore_a].push_back({c, -1});
      continue;
    }
    const double fa = flow(g.pores[k.pore_a].centre), fb = flow(g.pores[k.pore_b].centre);
    if (fb > fa)
      down[k.pore_a].push_back({c, k.pore_b});
    if (fa > fb)
      down[k.pore_b].push_back({c, k.pore_a});
  }
  auto weight = [&](int c) {
    const Constriction& k = g.constrictions[c];
    return opt.weight == Weight::area ? k.area : 4.0 * k.radius * k.radius;
  };
  std::vector<std::uint8_t> plugged(g.constrictions.size(), 0);
  std::vector<double> filled(np, 0.0);

  std::vector<int> order;
  for (std::size_t i = 0; i < detachable.size(); ++i)
    if (detachable[i])
      order.push_back(static_cast<int>(i));
  Rng rng(opt.seed);
  for (std::size_t i = order.size(); i > 1; --i) // Fisher-Yates, portable
    std::swap(order[i - 1], order[rng.index(i)]);

  int hint = 0;
  std::vector<int> cand;
  std::vector<double> w;
  for (int i : order) {
    ParticleFate f;
    f.particle = i;
    const int t = locate_walk(g, pos, pos[i], hint);
    hint = t;
    int P = g.tet_pore[t];
    f.start_pore = P;
    const double d = 2 * radius[i];
    const double vol = 4.0 / 3.0 * M_PI * radius[i] * radius[i] * radius[i];
    Vec3 here = pos[i];
    for (;;) {
      cand.clear();
      w.clear();
      double sum = 0;
      for (auto [c, Q] : down[P]) {
        if (plugged[c] || !(2 * g.constrictions[c].radius > d))
          continue;
        if (opt.clogging && Q >= 0 && filled[Q] + vol > g.pores[Q].void_volume)
          continue;
        cand.push_back(c);
        w.push_back(weight(c));
        sum += w.back();
      }
      if (cand.empty() || f.moves >= opt.max_moves) {
        f.fate = blocked;
        if (opt.clogging) {
          // plug one downstream constriction it could not pass, drawn by weight
          double s2 = 0;
          for (auto [c, Q] : down[P])
            if (!plugged[c])
              s2 += weight(c);
          if (s2 > 0) {
            double u = rng.uniform() * s2;
            for (auto [c, Q] : down[P]) {
              if (plugged[c])
                continue;
              u -= weight(c);
              if (u <= 0) {
                plugged[c] = 1;
                ++res.plugged_constrictions;
                break;
              }
            }
          }
          if (filled[P] <= g.pores[P].void_volume && filled[P] + vol > g.pores[P].void_volume)
            ++res.filled_pores;
          filled[P] += vol;
        }
        break;
      }
      int pick = static_cast<int>(cand.size()) - 1;
      double u = rng.uniform() * sum;
      for (std::size_t k = 0; k < cand.size(); ++k) {
        u -= w[k];
        if (u < 0) {
          pick = static_cast<int>(k);
          break;
        }
      }
      const int c = cand[pick];
      const Constriction& k = g.constrictions[c];
      ++f.moves;
      if (k.pore_b < 0) { // the outlet
        f.path_length += (k.centre - here).norm();
        f.fate = eroded;
        f.exit_constriction = c;
        break;
      }
      const int Q = k.pore_a == P ? k.pore_b : k.pore_a;
      f.path_length += (g.pores[Q].centre - here).norm();
      here = g.pores[Q].centre;
      P = Q;
    }
    f.final_pore = P;
    if (f.fate == eroded) {
      ++res.n_eroded;
      res.eroded_mass += vol;
    } else {
      ++res.n_blocked;
      if (f.moves == 0)
        ++res.n_blocked_first_pore;
    }
    res.fates.push_back(f);
  }
  return res;
}

} // namespace erodem::porenet
