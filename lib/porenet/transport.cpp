#include "porenet/transport.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/solid_mass.hpp"
#include "core/sphere.hpp"
#include "erosion/select.hpp"
#include "porenet/flow.hpp"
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

std::vector<int> start_pores(const PoreGraph& g, const std::vector<Vec3>& pos,
                             const std::vector<std::uint8_t>& mask) {
  if (mask.size() != pos.size())
    throw UsageError("start_pores: one mask flag per particle");
  std::vector<int> out(pos.size(), -1);
  int hint = 0;
  for (std::size_t i = 0; i < pos.size(); ++i)
    if (mask[i]) {
      const int t = locate_walk(g, pos, pos[i], hint);
      if (t >= 0) {
        hint = t;
        out[i] = g.tet_pore[std::size_t(t)];
      }
    }
  return out;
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
  std::vector<double> flux_weight;
  std::vector<char> outlet_band; // Weight::flux: pores of the flow's outlet band
  std::vector<std::uint8_t> plugged(g.constrictions.size(), 0);
  // steady flow from the inlet wall to the outlet wall (data-schema/flow.md): downstream is
  // where the flux leaves a pore, and the weight is that flux; solved again as constrictions
  // plug (they lose their conductance)
  FlowOptions fo;
  fo.axis = opt.axis;
  fo.boundary = FlowBoundary::band;
  fo.band = opt.band;
  fo.p_inlet = opt.direction > 0 ? 1.0 : 0.0; // lower wall of the axis
  fo.p_outlet = opt.direction > 0 ? 0.0 : 1.0;
  auto solve_fluxes = [&](long processed, bool first) {
    for (auto& d : down)
      d.clear();
    FlowResult fr;
    try {
      fr = solve_flow(g, opt.box_lo, opt.box_hi, fo, plugged);
    } catch (const Error&) { // InputError (no open path), NumericalError (no convergence)
      if (first)
        throw;
      // clogged through: no open path is left, nothing moves downstream any more
      flux_weight.assign(g.constrictions.size(), 0.0);
      res.flow.push_back({processed, res.plugged_constrictions, 0.0});
      return;
    }
    res.flow.push_back({processed, res.plugged_constrictions, std::abs(fr.permeability)});
    outlet_band.assign(std::size_t(np), 0);
    for (int i = 0; i < np; ++i)
      outlet_band[std::size_t(i)] = fr.band_side[std::size_t(i)] == (opt.direction > 0 ? 1 : -1);
    flux_weight.assign(g.constrictions.size(), 0.0);
    for (int c = 0; c < static_cast<int>(g.constrictions.size()); ++c) {
      const Constriction& k = g.constrictions[c];
      const double q = fr.flux[std::size_t(c)];
      flux_weight[std::size_t(c)] = std::abs(q);
      if (q == 0.0 || fr.conductance[std::size_t(c)] <= 0.0 || k.pore_b < 0)
        continue;
      if (q > 0.0)
        down[k.pore_a].push_back({c, k.pore_b});
      else
        down[k.pore_b].push_back({c, k.pore_a});
    }
  };
  if (opt.weight == Weight::flux)
    solve_fluxes(0, true);
  for (int c = 0; c < static_cast<int>(g.constrictions.size()) && opt.weight != Weight::flux; ++c) {
    const Constriction& k = g.constrictions[c];
    if (k.pore_b < 0) {
      if (wall_of_code(k.pore_b) == outlet)
        down[k.pore_a].push_back({c, -1});
      continue;
    }
    // downstream: the other centre further along the flow by more than 1e-6 of their
    // distance (pores side by side stay lateral despite rounding)
    const Vec3 &ca = g.pores[k.pore_a].centre, &cb = g.pores[k.pore_b].centre;
    const double eps = 1e-6 * (ca - cb).norm();
    const double fa = flow(ca), fb = flow(cb);
    if (fb > fa + eps)
      down[k.pore_a].push_back({c, k.pore_b});
    if (fa > fb + eps)
      down[k.pore_b].push_back({c, k.pore_a});
  }
  auto weight = [&](int c) {
    const Constriction& k = g.constrictions[c];
    if (opt.weight == Weight::flux)
      return flux_weight[std::size_t(c)];
    return opt.weight == Weight::area ? k.area : 4.0 * k.radius * k.radius;
  };
  std::vector<double> filled(np, 0.0);
  std::vector<double> widest(np, 0.0); // per pore, its widest constriction's radius
  for (const Constriction& k : g.constrictions) {
    widest[std::size_t(k.pore_a)] = std::max(widest[std::size_t(k.pore_a)], k.radius);
    if (k.pore_b >= 0)
      widest[std::size_t(k.pore_b)] = std::max(widest[std::size_t(k.pore_b)], k.radius);
  }
  long plugs_since_flow = 0, processed = 0;

  std::vector<int> order;
  for (std::size_t i = 0; i < detachable.size(); ++i)
    if (detachable[i])
      order.push_back(static_cast<int>(i));
  if (opt.ids != nullptr)
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return (*opt.ids)[std::size_t(a)] < (*opt.ids)[std::size_t(b)];
    });
  Rng rng(opt.seed);
  rng.shuffle(order);

  const std::vector<int> start = start_pores(g, pos, detachable); // as detachment_gradient's
  std::vector<int> cand;
  std::vector<double> w;
  for (int i : order) {
    ParticleFate f;
    f.particle = i;
    int P = start[std::size_t(i)];
    if (P < 0)
      throw InputError("transport: particle " + std::to_string(i) + " lies in no tetrahedron");
    f.start_pore = P;
    const double d = 2 * radius[i];
    const double vol = sphere_volume(radius[i]);
    Vec3 here = pos[i];
    // starting in the outlet band: out if one of its pore's constrictions (the outlet wall's
    // included) lets it pass, else blocked there
    bool stuck = false;
    if (!outlet_band.empty() && outlet_band[std::size_t(P)]) {
      if (2 * widest[std::size_t(P)] > d)
        f.fate = eroded;
      else
        stuck = true; // blocked in its first pore (below)
    }
    while (f.fate != eroded) {
      cand.clear();
      w.clear();
      for (auto [c, Q] : down[P]) {
        if (plugged[c] || !(2 * g.constrictions[c].radius > d))
          continue;
        if (opt.clogging && Q >= 0 && filled[Q] + vol > g.pores[Q].void_volume)
          continue;
        cand.push_back(c);
        w.push_back(weight(c));
      }
      if (cand.empty() || stuck || f.moves >= opt.max_moves) {
        f.fate = blocked;
        if (opt.clogging) {
          // plug one downstream constriction it could not pass, drawn by weight
          cand.clear();
          w.clear();
          double s2 = 0;
          for (auto [c, Q] : down[P])
            if (!plugged[c]) {
              cand.push_back(c);
              w.push_back(weight(c));
              s2 += w.back();
            }
          if (s2 > 0) {
            plugged[cand[rng.discrete(w)]] = 1;
            ++res.plugged_constrictions;
            ++plugs_since_flow;
          }
          if (filled[P] <= g.pores[P].void_volume && filled[P] + vol > g.pores[P].void_volume)
            ++res.filled_pores;
          filled[P] += vol;
        }
        break;
      }
      const int c = cand[rng.discrete(w)];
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
      if (!outlet_band.empty() && outlet_band[std::size_t(P)]) {
        f.fate = eroded; // into the outlet band
        f.exit_constriction = c;
      }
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
    ++processed;
    if (opt.weight == Weight::flux && opt.reflow_every > 0 &&
        plugs_since_flow >= opt.reflow_every) {
      solve_fluxes(processed, false);
      plugs_since_flow = 0;
    }
  }
  if (opt.weight == Weight::flux && plugs_since_flow > 0)
    solve_fluxes(processed, false); // k of the clogged sample
  return res;
}

std::vector<std::uint8_t> place_blocked(const PoreGraph& g, const std::vector<Vec3>& pos,
                                        const std::vector<double>& radius,
                                        const TransportResult& res, const Vec3& wall_lo,
                                        const Vec3& wall_hi, std::vector<Vec3>& new_pos) {
  const std::size_t n = pos.size();
  new_pos = pos;
  std::vector<std::uint8_t> place(res.fates.size(), gone);
  std::vector<std::uint8_t> removed(n, 0);
  for (const auto& f : res.fates)
    if (f.fate == eroded)
      removed[f.particle] = 1;
  // uniform grid; a particle is listed in every cell its bounding box touches
  double rsum = 0;
  for (double r : radius)
    rsum += r;
  const double h = std::max(4.0 * rsum / std::max<std::size_t>(n, 1), 1e-12);
  long dim[3];
  for (int a = 0; a < 3; ++a)
    dim[a] = std::clamp(static_cast<long>((wall_hi[a] - wall_lo[a]) / h) + 1, 1L, 256L);
  auto cell_of = [&](double x, int a) {
    return std::clamp(static_cast<long>((x - wall_lo[a]) / (wall_hi[a] - wall_lo[a]) * dim[a]), 0L,
                      dim[a] - 1);
  };
  std::vector<std::vector<int>> cells(dim[0] * dim[1] * dim[2]);
  auto insert = [&](int i) {
    long c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
      c0[a] = cell_of(new_pos[i][a] - radius[i], a);
      c1[a] = cell_of(new_pos[i][a] + radius[i], a);
    }
    for (long x = c0[0]; x <= c1[0]; ++x)
      for (long y = c0[1]; y <= c1[1]; ++y)
        for (long z = c0[2]; z <= c1[2]; ++z)
          cells[(x * dim[1] + y) * dim[2] + z].push_back(i);
  };
  for (std::size_t i = 0; i < n; ++i)
    if (!removed[i])
      insert(static_cast<int>(i));
  for (std::size_t k = 0; k < res.fates.size(); ++k) {
    const ParticleFate& f = res.fates[k];
    if (f.fate == eroded)
      continue;
    if (f.moves == 0) {
      place[k] = in_place;
      continue;
    }
    const int i = f.particle;
    const Vec3 c = g.pores[f.final_pore].centre;
    const double r = radius[i];
    bool fits = true;
    for (int a = 0; a < 3 && fits; ++a)
      fits = c[a] - r >= wall_lo[a] && c[a] + r <= wall_hi[a];
    long c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
      c0[a] = cell_of(c[a] - r, a);
      c1[a] = cell_of(c[a] + r, a);
    }
    for (long x = c0[0]; x <= c1[0] && fits; ++x)
      for (long y = c0[1]; y <= c1[1] && fits; ++y)
        for (long z = c0[2]; z <= c1[2] && fits; ++z)
          for (int j : cells[(x * dim[1] + y) * dim[2] + z])
            if (j != i && !removed[j] && (new_pos[j] - c).norm() < r + radius[j]) {
              fits = false;
              break;
            }
    if (fits) {
      new_pos[i] = c;
      insert(i);
      place[k] = moved;
    } else {
      place[k] = flagged;
    }
  }
  return place;
}

std::vector<std::uint8_t> detachable_fines(const State& s, const std::vector<std::uint8_t>& loose) {
  std::vector<std::uint8_t> d(s.size(), 0);
  for (std::size_t i = 0; i < s.size(); ++i)
    d[i] = s.fraction[i] == fine && loose[i];
  return d;
}

ErodedSample erode(const State& s, const PoreGraph& g, const TransportResult& res) {
  ErodedSample e;
  std::vector<Vec3> new_pos;
  e.placement = place_blocked(g, s.pos, s.radius, res, s.box.lo, s.box.hi, new_pos);
  e.state = s;
  State& st = e.state;
  e.reference_mass = original_solid_mass(s); // METHODS 5: mu_e of the original sample
  st.original_solid_mass = e.reference_mass;
  std::vector<std::size_t> gone;
  std::vector<std::uint8_t> drop(s.size(), 0);
  for (std::size_t k = 0; k < res.fates.size(); ++k) {
    const int i = res.fates[k].particle;
    if (e.placement[k] == porenet::gone) {
      gone.push_back(static_cast<std::size_t>(i));
      e.removed_id.push_back(s.id[i]);
      e.eroded_mass += erosion::particle_mass(s, std::size_t(i));
    } else if (e.placement[k] == moved) {
      st.pos[i] = new_pos[i];
      st.vel[i] = Vec3::Zero();
      st.angvel[i] = Vec3::Zero();
      drop[i] = 1; // a moved particle has no contact history at its new place
      ++e.n_moved;
    } else if (e.placement[k] == flagged) {
      ++e.n_flagged;
    }
  }
  std::vector<Contact> kept;
  for (const Contact& c : st.contacts)
    if (!drop[c.a] && !(c.b >= 0 && drop[c.b]))
      kept.push_back(c);
  st.contacts.swap(kept);
  std::sort(gone.begin(), gone.end());
  erosion::remove_particles(st, gone);
  e.mu_e = e.eroded_mass / e.reference_mass;
  return e;
}

} // namespace erodem::porenet
