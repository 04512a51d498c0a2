// transport-fines: level-3 erosion (METHODS 6.5): the loose fines travel through
// the pore network of the skeleton; eroded ones leave, blocked ones stay. Writes the
// eroded state (kind "eroded") and the per-particle fates (erodem.transport).
#include "common.hpp"
#include "io/h5.hpp"
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include "porenet/transport_stage.hpp"
#include <cmath>
#include <cstdio>
#include <optional>

using namespace erodem;

int main(int argc, char** argv) {
  return tool_main("transport-fines", argc, argv, [&](CLI::App& app, const ToolRun& run) {
    app.description(
        "Level-3 erosion (METHODS 6.5). Detachable particles = fines of the loose fraction\n"
        "(< 2 strong contacts, METHODS 4); the pore network is that of the skeleton (read\n"
        "with --network, built by build-porenet --skeleton-only from the same state, or built\n"
        "here). Each detachable fine starts in the pore containing its centre and, one\n"
        "particle at a time in a seeded random order, moves through a downstream\n"
        "constriction (next pore centre further along the flow, or an outlet-wall boundary\n"
        "constriction) whose diameter exceeds its own, chosen with probability proportional\n"
        "to --weight; none: blocked; through the outlet: eroded. Writes the eroded state\n"
        "(eroded particles removed; blocked particles that travelled moved to their final\n"
        "pore's inscribed centre if they fit there without overlap, else left in place and\n"
        "flagged) and the fates file (data-schema/transport.md).");
    app.footer(
        "mu_e = eroded mass / original_solid_mass of the state (the current solid mass when\n"
        "that is 0). Outlet: the boundary constrictions (convex-hull faces) assigned to the\n"
        "outlet wall (see build-porenet --help for the boundary handling).\n"
        "Clogging (--clogging): a blocked particle plugs one downstream constriction of its\n"
        "pore (drawn by weight among those it could not pass), closed to every follower,\n"
        "and adds its volume to the pore; a pore refuses a particle that would make its\n"
        "filled volume exceed its void volume.");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto fates = std::make_shared<std::string>();
    auto netf = std::make_shared<std::string>();
    auto crit = std::make_shared<std::string>("new");
    auto gamma = std::make_shared<double>(0.0);
    auto axis = std::make_shared<int>(1);
    auto dir = std::make_shared<int>(-1);
    auto weight = std::make_shared<std::string>("area");
    auto clog = std::make_shared<bool>(false);
    auto seed = std::make_shared<std::uint64_t>(1);
    add_input(app, *in, "input state file (erodem.state, with contacts)");
    app.add_option("-o,--output", *out, "output eroded state file (kind 'eroded')")->required();
    app.add_option("--fates", *fates, "output fates file (erodem.transport)")->required();
    app.add_option("--network", *netf,
                   "pore-network file of this state built with --skeleton-only (default: build "
                   "the skeleton network here)");
    app.add_option("--criterion", *crit, "without --network: merging criterion new|shire|l1")
        ->capture_default_str();
    app.add_option("--gamma-th", *gamma, "without --network: gamma_th (-)")
        ->check(interval(-1, 1))
        ->capture_default_str();
    app.add_option("--axis", *axis, "flow axis 1..3 (1 = x, the axial direction)")
        ->check(interval(1, 3))
        ->capture_default_str();
    app.add_option("--direction", *dir,
                   "flow sense along the axis: -1 towards the lower wall (outlet = lower wall), "
                   "+1 towards the upper wall")
        ->capture_default_str();
    app.add_option("--weight,--walk", *weight,
                   "random-walk weight of a constriction: area (void area of its faces, m2), "
                   "size2 (diameter squared) or flux (the constriction's flux in the steady flow "
                   "towards the outlet wall, flow-porenet's model; downstream = where the flux "
                   "leaves the pore; with --clogging solved again as constrictions plug, see "
                   "--reflow-every; the flow's end bands as "
                   "flow-porenet's default: a fine that reaches the outlet band is eroded)")
        ->capture_default_str();
    auto band = std::make_shared<double>(0.0);
    auto gradients = std::make_shared<std::vector<double>>();
    app.add_option("--gradients", *gradients,
                   "--weight flux: hydraulic gradients i (dh/dx); a detachable fine detaches at "
                   "i when the seepage force V rho_w g i G_P (G_P its pore's steepest pressure "
                   "drop per length, in units of the mean gradient) exceeds the sum of its "
                   "contacts' normal forces (none: any i); each i is a transport of the intact "
                   "sample's detached fines, /gradient in the fates file; the outputs are those "
                   "of the largest i");
    CLI::Option* band_opt =
        app.add_option("--band", *band,
                       "--weight flux: width of the flow's end bands (m); default: the largest "
                       "diameter of the skeleton's particles")
            ->check(above(0));
    app.add_flag("--clogging", *clog, "enable clogging (see below)");
    auto reflow = std::make_shared<long>(100);
    CLI::Option* reflow_opt =
        app.add_option("--reflow-every", *reflow,
                       "--weight flux with --clogging: solve the flow again (plugged constrictions "
                       "closed) after every N new plugs; 0: never")
            ->check(at_least(0))
            ->capture_default_str();
    app.add_option("--seed", *seed, "RNG seed (GSL mt19937)")->capture_default_str();
    const OptionNames names = {{"merging criterion", "--criterion"}};
    return naming_options(names, [=, &run]() -> int {
      if (*axis < 1 || *axis > 3)
        throw UsageError("--axis must be 1, 2 or 3");
      if (*dir != -1 && *dir != 1)
        throw UsageError("--direction must be -1 or +1");
      if (*weight != "area" && *weight != "size2" && *weight != "flux")
        throw UsageError("--weight must be area, size2 or flux");
      if (!gradients->empty() && *weight != "flux")
        throw UsageError("--gradients needs --weight flux");
      // options that would do nothing are refused, not silently ignored
      if (band_opt->count() > 0 && *weight != "flux")
        throw UsageError("--band needs --weight flux (the area and size2 walks have no flow)");
      if (reflow_opt->count() > 0 && (*weight != "flux" || !*clog))
        throw UsageError("--reflow-every needs --weight flux and --clogging");
      for (double gi : *gradients)
        if (!(gi >= 0.0) || !std::isfinite(gi))
          throw UsageError("--gradients: each i must be a finite number >= 0");
      check_distinct_files({{"--input", *in}, {"--network", *netf}},
                           {{"--output", *out}, {"--fates", *fates}});
      h5::check_writable(*out, "--output");
      h5::check_writable(*fates, "--fates");
      io::ReadOptions ro;
      ro.snapshots = false;
      const io::StateFile sf = io::read_state_file(*in, ro);
      const State& s = sf.state;
      // the stage's input errors concern the state file
      auto about_input = [&](auto&& f) {
        try {
          return f();
        } catch (const InputError& e) {
          throw InputError(*in + ": " + e.what());
        }
      };
      const porenet::TransportScene scene =
          about_input([&] { return porenet::transport_scene(s); });
      porenet::TransportStageSettings st;
      io::TransportMeta meta;
      std::optional<porenet::PoreGraph> network;
      if (!netf->empty()) {
        io::PorenetFile pf = io::read_porenet_file(*netf);
        io::check_skeleton_network(pf.meta, *netf, s, scene.in_skeleton, *in);
        network = std::move(pf.graph);
        meta.network = *netf;
      } else {
        st.network.criterion = porenet::parse_criterion(*crit);
        st.network.gamma_th = *gamma;
      }
      porenet::TransportOptions& to = st.transport;
      to.axis = *axis - 1;
      to.direction = *dir;
      to.weight = *weight == "area"    ? porenet::Weight::area
                  : *weight == "size2" ? porenet::Weight::size2
                                       : porenet::Weight::flux;
      to.clogging = *clog;
      to.seed = *seed;
      to.band = band_opt->count() > 0 ? *band : 0.0;
      to.reflow_every = *reflow;
      st.gradients = *gradients;
      const porenet::TransportStageResult r = about_input([&] {
        return porenet::run_transport_stage(s, scene, st, network ? &*network : nullptr);
      });
      meta.gradients = r.gradients;
      for (const porenet::GradientRow& g : r.gradients) {
        std::printf("i = %.6g: %ld detached, %ld eroded, mu_e %.6f\n", g.i, g.n_detached,
                    g.n_eroded, g.mu_e);
      }
      const porenet::TransportResult& res = r.result;
      const porenet::ErodedSample& es = r.eroded;
      io::Summary sm;
      sm.values = r.summary.values;
      sm.text = r.summary.text;
      io::StateFile ef;
      ef.kind = "eroded";
      ef.state = es.state;
      ef.removed_id = es.removed_id;
      ef.removed_step.assign(es.removed_id.size(), 1);
      meta.axis = *axis;
      meta.direction = *dir;
      meta.weight = *weight;
      meta.clogging = *clog;
      if (to.weight == porenet::Weight::flux) {
        meta.band = r.walk.band;
        meta.reflow_every = *clog ? to.reflow_every : 0;
      }
      meta.seed = *seed;
      std::vector<io::InputRef> inputs = {io::input_ref(*in)};
      if (!netf->empty())
        inputs.push_back(io::input_ref(*netf));
      meta.provenance = ef.provenance = run.provenance(inputs, *seed);
      ef.summary = sm;
      // both files complete under temporary names, then renamed together (signals
      // blocked between the renames): a stop never leaves fates without their state
      h5::AtomicOutput fates_out(*fates), state_out(*out);
      io::write_transport_file(fates_out.temp_path(), res, es.placement, s, sm, meta);
      io::write_state_file(state_out.temp_path(), ef);
      h5::commit_together(fates_out, state_out);
      std::printf("skeleton %ld particles, %zu pores; detachable loose fines %ld\n",
                  scene.n_skeleton, r.graph.pores.size(), scene.n_detachable);
      std::printf("eroded %ld, blocked %ld (%ld in their first pore; moved %ld, flagged %ld); "
                  "mu_e = %.6f (eroded %.6g kg of %.6g kg)\n",
                  res.n_eroded, res.n_blocked, res.n_blocked_first_pore, es.n_moved, es.n_flagged,
                  es.mu_e, es.eroded_mass, es.reference_mass);
      if (*clog)
        std::printf("clogging: %ld constrictions plugged, %ld pores filled\n",
                    res.plugged_constrictions, res.filled_pores);
      if (!res.flow.empty())
        std::printf("flow: k %.6g m2 before, %.6g m2 after (%zu solves)\n",
                    res.flow.front().permeability, res.flow.back().permeability, res.flow.size());
      std::printf("timings (s): network %.3f, transport %.3f; wrote %s and %s in %.3f s\n",
                  sm.values.at("time_network_s"), sm.values.at("time_transport_s"), out->c_str(),
                  fates->c_str(), run.seconds());
      return 0;
    });
  });
}
