#include "io/porenet_io.hpp"
#include "core/error.hpp"
#include "core/version.hpp"
#include "io/h5.hpp"
#include <cmath>

namespace erodem::io {

namespace {

using porenet::Network;

std::vector<double> flat3(const std::vector<Vec3>& v) {
  std::vector<double> out(3 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k)
      out[3 * i + k] = v[i][k];
  return out;
}

template <class A> std::vector<std::int64_t> flat4(const std::vector<A>& v) {
  std::vector<std::int64_t> out(4 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 4; ++k)
      out[4 * i + k] = v[i][k];
  return out;
}

void write_dist(h5::File& f, const std::string& g, const porenet::Distribution& d) {
  f.group(g);
  f.write(g + "/diameter", d.size);
  f.write(g + "/cumulative", d.cum);
  f.attr(g + "/diameter", "unit", "m");
}

} // namespace

void write_porenet_file(const std::string& path, const Network& net, const PorenetMeta& meta) {
  h5::AtomicOutput out(path);
  {
    h5::File f = h5::File::create(out.temp_path());
    f.attr("/", "schema", porenet_schema);
    f.attr("/", "schema_version", std::int64_t(porenet_schema_version));
    f.attr("/", "boundary", "hull-flag");
    f.attr("/", "units", std::int64_t(1)); // datasets carry H5MD `unit` attributes

    f.group("/parameters");
    f.attr("/parameters", "criterion", meta.criterion);
    f.attr("/parameters", "optimizer", meta.optimizer);
    f.attr("/parameters", "gamma_th", meta.gamma_th);
    f.attr("/parameters", "tol", meta.tol);
    f.attr("/parameters", "skeleton_only", std::int64_t(meta.skeleton_only));
    f.attr("/parameters", "box_lo",
           std::vector<double>{meta.box_lo.x(), meta.box_lo.y(), meta.box_lo.z()});
    f.attr("/parameters", "box_hi",
           std::vector<double>{meta.box_hi.x(), meta.box_hi.y(), meta.box_hi.z()});
    f.attr("/parameters", "max_radius", meta.max_radius);

    const hsize_t N = meta.used.size();
    f.group("/particles");
    f.write("/particles/id", meta.particle_id, {N});
    f.write("/particles/used", meta.used, {N});

    const hsize_t T = net.tri.n_tets();
    f.group("/tetrahedra");
    f.write("/tetrahedra/vertices", flat4(net.tri.vert), {T, 4});
    f.write("/tetrahedra/neighbours", flat4(net.tri.nbr), {T, 4});
    std::vector<std::int64_t> tp(net.tet_pore.begin(), net.tet_pore.end());
    f.write("/tetrahedra/pore", tp, {T});
    std::vector<Vec3> tc(T);
    std::vector<double> tr(T);
    for (std::size_t t = 0; t < T; ++t) {
      tc[t] = net.tet_ball[t].c;
      tr[t] = net.tet_ball[t].r;
    }
    f.write("/tetrahedra/inscribed_centre", flat3(tc), {T, 3});
    f.write("/tetrahedra/inscribed_radius", tr, {T});
    f.attr("/tetrahedra/inscribed_centre", "unit", "m");
    f.attr("/tetrahedra/inscribed_radius", "unit", "m");

    const hsize_t P = net.pores.size();
    f.group("/pores");
    std::vector<Vec3> pc(P);
    std::vector<double> pr(P), pdi(P), peq(P), pv(P), pvol(P);
    std::vector<std::int64_t> pn(P), ph(P);
    std::vector<std::uint8_t> pw(P);
    for (std::size_t i = 0; i < P; ++i) {
      const auto& p = net.pores[i];
      pc[i] = p.centre;
      pr[i] = p.radius;
      pdi[i] = 2 * p.radius;
      peq[i] = p.eq_diameter();
      pv[i] = p.void_volume;
      pvol[i] = p.volume;
      pn[i] = p.n_tets;
      ph[i] = p.host_tet;
      pw[i] = p.walls;
    }
    f.write("/pores/centre", flat3(pc), {P, 3});
    f.write("/pores/inscribed_radius", pr, {P});
    f.write("/pores/inscribed_diameter", pdi, {P});
    f.write("/pores/equivalent_diameter", peq, {P});
    f.write("/pores/void_volume", pv, {P});
    f.write("/pores/volume", pvol, {P});
    for (const char* q :
         {"centre", "inscribed_radius", "inscribed_diameter", "equivalent_diameter"})
      f.attr(std::string("/pores/") + q, "unit", "m");
    f.attr("/pores/void_volume", "unit", "m3");
    f.attr("/pores/volume", "unit", "m3");
    f.write("/pores/n_tets", pn, {P});
    f.write("/pores/host_tet", ph, {P});
    f.write("/pores/walls", pw, {P});

    const hsize_t C = net.constrictions.size();
    f.group("/constrictions");
    std::vector<std::int64_t> cp(2 * C), cn(C);
    std::vector<Vec3> cc(C);
    std::vector<double> cr(C), cd(C), crd(C), ca(C);
    for (std::size_t i = 0; i < C; ++i) {
      const auto& k = net.constrictions[i];
      cp[2 * i] = k.pore_a;
      cp[2 * i + 1] = k.pore_b;
      cc[i] = k.centre;
      cr[i] = k.radius;
      cd[i] = 2 * k.radius;
      crd[i] = k.radius_disk;
      ca[i] = k.area;
      cn[i] = k.n_faces;
    }
    f.write("/constrictions/pores", cp, {C, 2});
    f.write("/constrictions/centre", flat3(cc), {C, 3});
    f.write("/constrictions/radius", cr, {C});
    f.write("/constrictions/diameter", cd, {C});
    f.write("/constrictions/radius_disk", crd, {C});
    f.write("/constrictions/area", ca, {C});
    for (const char* q : {"centre", "radius", "diameter", "radius_disk"})
      f.attr(std::string("/constrictions/") + q, "unit", "m");
    f.attr("/constrictions/area", "unit", "m2");
    f.write("/constrictions/n_faces", cn, {C});

    f.group("/distributions");
    write_dist(f, "/distributions/psd_number", net.psd_number);
    write_dist(f, "/distributions/psd_volume", net.psd_volume);
    write_dist(f, "/distributions/csd_number", net.csd_number);
    for (int q : {10, 15, 35, 50, 60, 85, 90}) {
      const double p = q / 100.0;
      const std::string s = std::to_string(q);
      f.attr("/distributions", "psd_number_D" + s, net.psd_number.quantile(p));
      f.attr("/distributions", "psd_volume_D" + s, net.psd_volume.quantile(p));
      f.attr("/distributions", "csd_Dc" + s, net.csd_number.quantile(p));
    }

    const auto& st = net.stats;
    f.group("/summary");
    int big = 0;
    for (const auto& p : net.pores)
      big = std::max(big, p.n_tets);
    auto S = [&](const char* k, double v) { f.attr("/summary", k, v); };
    S("n_particles_used", double(st.particles_used));
    S("n_hidden", double(st.hidden));
    S("n_tets", double(st.tets));
    S("n_pores", double(P));
    S("n_constrictions", double(C));
    S("largest_pore_tets", double(big));
    S("n_boundary_pores", double(st.boundary_pores));
    S("n_boundary_constrictions", double(st.boundary_constrictions));
    S("closed_form_tets", double(st.closed_form));
    S("closed_form_rejected", double(st.closed_form_rejected));
    S("merges_primary", double(st.merges_primary));
    S("merges_gamma", double(st.merges_gamma));
    S("merges_l0", double(st.merges_l0));
    S("merge_rounds", double(st.merge_rounds));
    S("fast_path", double(st.fast_path));
    S("solver_calls", double(st.solver.calls));
    S("solver_evaluations", double(st.solver.evaluations));
    S("solver_failures", double(st.solver.failures));
    S("plane_solver_calls", double(st.plane_solver.calls));
    S("plane_solver_failures", double(st.plane_solver.failures));
    S("overlap_tets", double(st.overlap_tets));
    S("zero_radius_tets", double(st.zero_radius_tets));
    S("zero_radius_pores", double(st.zero_radius_pores));
    S("centre_outside", double(st.centre_outside));

    f.group("/timings");
    auto T_ = [&](const char* k, double v) { f.attr("/timings", k, v); };
    T_("triangulation", net.time.triangulation);
    T_("inscribed", net.time.inscribed);
    T_("merging", net.time.merging);
    T_("pores", net.time.pores);
    T_("constrictions", net.time.constrictions);
    T_("distributions", net.time.distributions);
    T_("total", net.time.total);

    write_provenance(f, meta.provenance);
  }
  out.commit();
}

void check_skeleton_network(const PorenetMeta& meta, const std::string& network_name,
                            const State& s, const std::vector<std::uint8_t>& in_skeleton,
                            const std::string& state_name) {
  if (!meta.skeleton_only)
    throw InputError(network_name + ": not a skeleton network (build it with --skeleton-only)");
  if (meta.particle_id != s.id)
    throw InputError(network_name + ": built from another state (particle ids differ from " +
                     state_name + ")");
  for (std::size_t i = 0; i < s.size(); ++i)
    if (meta.used[i] && !in_skeleton[i])
      throw InputError(network_name + ": its particles are not this state's skeleton");
}

PorenetFile read_porenet_file(const std::string& path, bool tetrahedra) {
  h5::File f = h5::File::open_read(path);
  if (!f.has_attr("/", "schema") || f.attr_string("/", "schema") != porenet_schema)
    f.fail("/", std::string("not a pore-network file (root attribute schema != ") + porenet_schema +
                    ")");
  if (f.attr_int("/", "schema_version") > porenet_schema_version)
    f.fail("/", "schema_version " + std::to_string(f.attr_int("/", "schema_version")) +
                    " is newer than this build reads (" + std::to_string(porenet_schema_version) +
                    ")");
  PorenetFile out;
  PorenetMeta& m = out.meta;
  m.criterion = f.attr_string("/parameters", "criterion");
  m.optimizer = f.attr_string("/parameters", "optimizer");
  m.gamma_th = f.attr_double("/parameters", "gamma_th");
  m.tol = f.attr_double("/parameters", "tol");
  m.skeleton_only = f.attr_int("/parameters", "skeleton_only") != 0;
  const auto lo = f.attr_doubles("/parameters", "box_lo"),
             hi = f.attr_doubles("/parameters", "box_hi");
  if (lo.size() != 3 || hi.size() != 3)
    f.fail("/parameters", "box_lo/box_hi need 3 values");
  m.box_lo = Vec3(lo[0], lo[1], lo[2]);
  m.box_hi = Vec3(hi[0], hi[1], hi[2]);
  // written since 2026-12-16 (flow's default end band); NaN in older files
  if (f.has_attr("/parameters", "max_radius")) {
    m.max_radius = f.attr_double("/parameters", "max_radius");
    if (!(m.max_radius > 0.0) || !std::isfinite(m.max_radius))
      f.fail("/parameters", "max_radius must be a finite length > 0");
  }
  m.particle_id = f.read_int64("/particles/id");
  m.used = f.read_uint8("/particles/used", {m.particle_id.size()});
  const std::int64_t N = static_cast<std::int64_t>(m.used.size());

  porenet::PoreGraph& g = out.graph;
  const auto tv =
      tetrahedra ? f.read_int64("/tetrahedra/vertices", {0, 4}) : std::vector<std::int64_t>{};
  const std::size_t T = tv.size() / 4;
  const auto tn = tetrahedra ? f.read_int64("/tetrahedra/neighbours", {T, 4}) : tv;
  const auto tp = tetrahedra ? f.read_int64("/tetrahedra/pore", {T}) : tv;
  const auto pc = f.read_double("/pores/centre", {0, 3});
  const std::size_t P = pc.size() / 3;
  const auto pr = f.read_double("/pores/inscribed_radius", {P});
  const auto pv = f.read_double("/pores/void_volume", {P});
  const auto pvol = f.read_double("/pores/volume", {P});
  const auto pn = f.read_int64("/pores/n_tets", {P});
  const auto ph = f.read_int64("/pores/host_tet", {P});
  const auto pw = f.read_uint8("/pores/walls", {P});
  const auto cp = f.read_int64("/constrictions/pores", {0, 2});
  const std::size_t C = cp.size() / 2;
  const auto cc = f.read_double("/constrictions/centre", {C, 3});
  const auto cr = f.read_double("/constrictions/radius", {C});
  const auto crd = f.read_double("/constrictions/radius_disk", {C});
  const auto ca = f.read_double("/constrictions/area", {C});
  const auto cn = f.read_int64("/constrictions/n_faces", {C});
  g.tet_vert.resize(T);
  g.tet_nbr.resize(T);
  g.tet_pore.resize(T);
  for (std::size_t t = 0; t < T; ++t) {
    for (int k = 0; k < 4; ++k) {
      const auto v = tv[4 * t + k], u = tn[4 * t + k];
      if (v < 0 || v >= N)
        f.fail("/tetrahedra/vertices", "particle index out of range");
      if (u < -1 || u >= static_cast<std::int64_t>(T))
        f.fail("/tetrahedra/neighbours", "tetrahedron index out of range");
      g.tet_vert[t][k] = static_cast<int>(v);
      g.tet_nbr[t][k] = static_cast<int>(u);
    }
    if (tp[t] < 0 || tp[t] >= static_cast<std::int64_t>(P))
      f.fail("/tetrahedra/pore", "pore index out of range");
    g.tet_pore[t] = static_cast<int>(tp[t]);
  }
  g.pores.resize(P);
  for (std::size_t i = 0; i < P; ++i) {
    auto& p = g.pores[i];
    p.centre = Vec3(pc[3 * i], pc[3 * i + 1], pc[3 * i + 2]);
    p.radius = pr[i];
    p.void_volume = pv[i];
    p.volume = pvol[i];
    p.n_tets = static_cast<int>(pn[i]);
    p.host_tet = static_cast<int>(ph[i]);
    p.walls = pw[i];
    if (!std::isfinite(p.radius) || !(p.radius >= 0) || !std::isfinite(p.void_volume))
      f.fail("/pores", "pore " + std::to_string(i) + ": radius or volume not finite");
  }
  g.constrictions.resize(C);
  for (std::size_t i = 0; i < C; ++i) {
    auto& k = g.constrictions[i];
    k.pore_a = static_cast<int>(cp[2 * i]);
    k.pore_b = static_cast<int>(cp[2 * i + 1]);
    if (k.pore_a < 0 || k.pore_a >= static_cast<int>(P) || k.pore_b >= static_cast<int>(P) ||
        k.pore_b < wall_code(5))
      f.fail("/constrictions/pores", "index out of range at row " + std::to_string(i));
    k.centre = Vec3(cc[3 * i], cc[3 * i + 1], cc[3 * i + 2]);
    k.radius = cr[i];
    k.radius_disk = crd[i];
    k.area = ca[i];
    k.n_faces = static_cast<int>(cn[i]);
  }
  return out;
}

void write_transport_file(const std::string& path, const porenet::TransportResult& res,
                          const std::vector<std::uint8_t>& placement, const State& input,
                          const Summary& summary, const TransportMeta& meta) {
  h5::AtomicOutput out(path);
  {
    h5::File f = h5::File::create(out.temp_path());
    f.attr("/", "schema", transport_schema);
    f.attr("/", "schema_version", std::int64_t(transport_schema_version));
    f.attr("/", "units", std::int64_t(1)); // datasets carry H5MD `unit` attributes
    f.group("/parameters");
    f.attr("/parameters", "axis", std::int64_t(meta.axis));
    f.attr("/parameters", "direction", std::int64_t(meta.direction));
    f.attr("/parameters", "weight", meta.weight);
    f.attr("/parameters", "clogging", std::int64_t(meta.clogging));
    f.attr("/parameters", "seed", static_cast<std::int64_t>(meta.seed));
    f.attr("/parameters", "network", meta.network);
    f.attr("/parameters", "band", meta.band);
    f.attr("/parameters", "reflow_every", std::int64_t(meta.reflow_every));
    const hsize_t F = res.fates.size();
    std::vector<std::int64_t> id(F), idx(F), sp(F), fp(F), mv(F), ex(F);
    std::vector<std::uint8_t> fate(F);
    std::vector<double> len(F), dia(F);
    for (std::size_t k = 0; k < F; ++k) {
      const auto& x = res.fates[k];
      idx[k] = x.particle;
      id[k] = input.id[x.particle];
      fate[k] = x.fate;
      sp[k] = x.start_pore;
      fp[k] = x.final_pore;
      mv[k] = x.moves;
      ex[k] = x.exit_constriction;
      len[k] = x.path_length;
      dia[k] = 2 * input.radius[x.particle];
    }
    f.group("/fates");
    f.write("/fates/id", id, {F});
    f.write("/fates/index", idx, {F});
    f.write("/fates/diameter", dia, {F});
    f.write("/fates/eroded", fate, {F});
    f.write("/fates/start_pore", sp, {F});
    f.write("/fates/final_pore", fp, {F});
    f.write("/fates/moves", mv, {F});
    f.write("/fates/path_length", len, {F});
    f.attr("/fates/diameter", "unit", "m");
    f.attr("/fates/path_length", "unit", "m");
    f.write("/fates/exit_constriction", ex, {F});
    f.write("/fates/placement", placement, {F});
    if (!meta.gradients.empty()) { // eroded mass against the hydraulic gradient
      const hsize_t K = meta.gradients.size();
      std::vector<double> gi(K), mu(K);
      std::vector<std::int64_t> nd(K), ne(K);
      for (std::size_t i = 0; i < K; ++i) {
        gi[i] = meta.gradients[i].i;
        nd[i] = meta.gradients[i].n_detached;
        ne[i] = meta.gradients[i].n_eroded;
        mu[i] = meta.gradients[i].mu_e;
      }
      f.group("/gradient");
      f.write("/gradient/i", gi, {K});
      f.write("/gradient/n_detached", nd, {K});
      f.write("/gradient/n_eroded", ne, {K});
      f.write("/gradient/mu_e", mu, {K});
      f.attr("/gradient/i", "unit", "1");
      f.attr("/gradient/mu_e", "unit", "1");
    }
    if (!res.flow.empty()) { // --weight flux: k as the sample clogs
      const hsize_t K = res.flow.size();
      std::vector<std::int64_t> done(K), plug(K);
      std::vector<double> kk(K);
      for (std::size_t i = 0; i < K; ++i) {
        done[i] = res.flow[i].processed;
        plug[i] = res.flow[i].plugged;
        kk[i] = res.flow[i].permeability;
      }
      f.group("/flow");
      f.write("/flow/processed", done, {K});
      f.write("/flow/plugged", plug, {K});
      f.write("/flow/permeability", kk, {K});
      f.attr("/flow/permeability", "unit", "m2");
    }
    f.group("/summary");
    for (auto& [k, v] : summary.values)
      f.attr("/summary", k, v);
    for (auto& [k, v] : summary.text)
      f.attr("/summary", k, v);
    write_provenance(f, meta.provenance);
  }
  out.commit();
}

void write_flow_file(const std::string& path, const std::vector<FlowFileEntry>& flows,
                     const Provenance& provenance) {
  h5::AtomicOutput out(path);
  {
    h5::File f = h5::File::create(out.temp_path());
    f.attr("/", "schema", flow_schema);
    f.attr("/", "schema_version", std::int64_t(flow_schema_version));
    f.attr("/", "units", std::int64_t(1));
    for (const FlowFileEntry& e : flows) {
      const auto& o = e.options;
      const auto& r = e.result;
      const std::string g = "/axis" + std::to_string(o.axis + 1);
      f.group(g);
      f.attr(g, "law", porenet::to_string(o.law));
      f.attr(g, "boundary", porenet::to_string(o.boundary));
      f.attr(g, "band", o.boundary == porenet::FlowBoundary::band ? o.band : 0.0);
      f.attr(g, "viscosity", o.viscosity);
      f.attr(g, "p_inlet", o.p_inlet);
      f.attr(g, "p_outlet", o.p_outlet);
      f.attr(g, "permeability", r.permeability);
      f.attr(g, "inflow", r.inflow);
      f.attr(g, "outflow", r.outflow);
      f.attr(g, "max_imbalance", r.max_imbalance);
      f.attr(g, "iterations", std::int64_t(r.iterations));
      f.attr(g, "isolated_pores", std::int64_t(r.isolated_pores));
      f.attr(g, "domain_lo",
             std::vector<double>{r.domain.lo.x(), r.domain.lo.y(), r.domain.lo.z()});
      f.attr(g, "domain_hi",
             std::vector<double>{r.domain.hi.x(), r.domain.hi.y(), r.domain.hi.z()});
      f.write(g + "/pressure", r.pressure);
      f.write(g + "/flux", r.flux);
      f.write(g + "/conductance", r.conductance);
      f.attr(g + "/pressure", "unit", "Pa");
      f.attr(g + "/flux", "unit", "m3 s-1");
      f.attr(g + "/conductance", "unit", "m3 Pa-1 s-1");
    }
    write_provenance(f, provenance);
  }
  out.commit();
}

} // namespace erodem::io
