// METHODS 6.5: the level-3 erosion stage (was the body of tools/transport-fines.cpp).
#include "porenet/transport_stage.hpp"
#include "core/error.hpp"
#include "measure/skeleton.hpp"
#include "porenet/detach.hpp"
#include "porenet/flow.hpp"
#include <algorithm>
#include <chrono>
#include <string>

namespace erodem::porenet {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
} // namespace

TransportScene transport_scene(const State& s) {
  if (s.contacts.empty())
    throw InputError("no contacts: the skeleton and loose fraction (METHODS 4) cannot be "
                     "identified (run compact first)");
  const auto cls = measure::classify_skeleton(s);
  TransportScene sc;
  sc.in_skeleton = cls.in_skeleton;
  sc.detachable = detachable_fines(s, cls.loose);
  for (std::size_t i = 0; i < s.size(); ++i) {
    sc.n_detachable += sc.detachable[i];
    sc.n_skeleton += sc.in_skeleton[i];
  }
  if (sc.n_skeleton < 4)
    throw InputError("the skeleton has " + std::to_string(sc.n_skeleton) +
                     " particles; a pore network needs at least 4");
  return sc;
}

TransportStageResult run_transport_stage(const State& s, const TransportScene& scene,
                                         const TransportStageSettings& st,
                                         const PoreGraph* network) {
  TransportStageResult out;
  stage::Summary& sm = out.summary;
  const auto t0 = std::chrono::steady_clock::now();
  if (network) {
    out.graph = *network;
  } else {
    Options o = st.network;
    o.wall_lo = s.box.lo;
    o.wall_hi = s.box.hi;
    out.graph = graph_of(build_network(s.pos, s.radius, scene.in_skeleton, o));
  }
  const PoreGraph& g = out.graph;
  const double t_network = seconds_since(t0);

  TransportOptions to = st.transport;
  to.box_lo = s.box.lo;
  to.box_hi = s.box.hi;
  const bool band_given = to.band > 0.0;
  if (!band_given)
    for (std::size_t i = 0; i < s.size(); ++i)
      if (scene.in_skeleton[i])
        to.band = std::max(to.band, 2.0 * s.radius[i]); // one largest grain diameter
  if (to.weight == Weight::flux && !band_given &&
      !(s.box.hi[to.axis] - s.box.lo[to.axis] > 2.0 * to.band))
    throw InputError("the sample (" + std::to_string(s.box.hi[to.axis] - s.box.lo[to.axis]) +
                     " m along the flow axis) is too short for the default end bands of the "
                     "flow (the largest grain diameter, " +
                     std::to_string(to.band) + " m each): give a narrower band");
  if (!st.gradients.empty() && to.weight != Weight::flux)
    throw UsageError("hydraulic gradients need the flux weight");
  out.walk = to;
  to.ids = &s.id; // the walks' random order by id, not by storage order (not kept in out)

  const auto t1 = std::chrono::steady_clock::now();
  TransportResult& res = out.result;
  ErodedSample& es = out.eroded;
  const std::vector<std::uint8_t>& detach = scene.detachable;
  if (st.gradients.empty()) {
    res = transport_fines(g, s.pos, s.radius, detach, to);
    es = erode(s, g, res);
  } else {
    // the unit flow of the transport (mean gradient dp/L), the gradient each fine
    // detaches at, then one transport per i of the fines detached at i
    FlowOptions fo;
    fo.axis = to.axis;
    fo.band = to.band;
    fo.p_inlet = to.direction > 0 ? 1.0 : 0.0;
    fo.p_outlet = to.direction > 0 ? 0.0 : 1.0;
    const FlowResult unit = solve_flow(g, to.box_lo, to.box_hi, fo);
    const std::vector<double> icrit = detachment_gradient(g, unit, fo, to.box_lo, to.box_hi, s,
                                                          detach, start_pores(g, s.pos, detach));
    std::vector<double> is = st.gradients;
    std::sort(is.begin(), is.end());
    for (double gi : is) {
      std::vector<std::uint8_t> m(detach.size(), 0);
      GradientRow row;
      row.i = gi;
      for (std::size_t i = 0; i < m.size(); ++i) {
        m[i] = detach[i] && icrit[i] <= gi;
        row.n_detached += m[i];
      }
      res = transport_fines(g, s.pos, s.radius, m, to);
      es = erode(s, g, res);
      row.n_eroded = res.n_eroded;
      row.mu_e = es.mu_e;
      out.gradients.push_back(row);
    }
    sm.set("i_max", is.back());
    sm.set("n_detached", double(out.gradients.back().n_detached));
  }
  const double t_walk = seconds_since(t1);

  sm.set("mu_e", es.mu_e);
  sm.set("eroded_mass", es.eroded_mass);
  sm.set("reference_mass", es.reference_mass);
  sm.set("n_detachable", double(scene.n_detachable));
  sm.set("n_skeleton", double(scene.n_skeleton));
  sm.set("n_eroded", double(res.n_eroded));
  sm.set("n_blocked", double(res.n_blocked));
  sm.set("n_blocked_first_pore", double(res.n_blocked_first_pore));
  sm.set("n_moved", double(es.n_moved));
  sm.set("n_flagged", double(es.n_flagged));
  sm.set("plugged_constrictions", double(res.plugged_constrictions));
  sm.set("filled_pores", double(res.filled_pores));
  if (!res.flow.empty()) {
    sm.set("k_initial", res.flow.front().permeability);
    sm.set("k_final", res.flow.back().permeability);
  }
  sm.set("n_pores", double(g.pores.size()));
  sm.set("time_network_s", t_network);
  sm.set("time_transport_s", t_walk);
  sm.set("level", 3.0);
  return out;
}

} // namespace erodem::porenet
