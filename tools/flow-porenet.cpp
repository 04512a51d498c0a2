// flow-porenet: steady flow on a pore network (data-schema/flow.md).
#include "common.hpp"
#include "io/h5.hpp"
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include "porenet/flow.hpp"
#include <cmath>
#include <cstdio>
#include <memory>

using namespace erodem;

int main(int argc, char** argv) {
  return tool_main("flow-porenet", argc, argv, [&](CLI::App& app, const ToolRun& run) {
    app.description(
        "Steady Stokes flow through a pore network (build-porenet): one pressure per pore,\n"
        "a conductance per constriction (--law series, the default: Poiseuille tubes of the two\n"
        "pores' inscribed radii over those radii and of the constriction's radius over the rest\n"
        "of the centre-to-centre length, in series; poiseuille: g = pi r^4 / (8 mu L) of the\n"
        "constriction's radius r over the whole length L), --p-inlet on the\n"
        "lower and --p-outlet on the upper wall of the axis, no flow through any wall. By\n"
        "default (--boundary band) the pores centred within --band (default the largest grain\n"
        "diameter) of either end wall take\n"
        "the pressure of the linear field between the walls and k is that of the interior;\n"
        "--boundary hull puts the wall pressures on the hull's boundary constrictions (the\n"
        "hull of a flat wall layer is a few large facets: k is then 5x too low and\n"
        "anisotropic). One preconditioned conjugate-gradient solve per axis. Writes pore\n"
        "pressures, constriction fluxes and the Darcy permeability k = mu Q L / (A dp)\n"
        "(erodem.flow, data-schema/flow.md) and prints k.");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto axes = std::make_shared<std::vector<int>>(std::vector<int>{1});
    auto o = std::make_shared<porenet::FlowOptions>();
    auto law = std::make_shared<std::string>("series");
    auto boundary = std::make_shared<std::string>("band");
    auto band = std::make_shared<double>(0.0);
    add_input(app, *in, "input pore-network file (erodem.porenet)");
    app.add_option("-o,--output", *out, "output flow file (erodem.flow)")->required();
    app.add_option("--axis", *axes, "flow axes, 1 2 3 (x y z); several give k along each")
        ->check(interval(1, 3))
        ->capture_default_str();
    app.add_option("--viscosity", o->viscosity, "dynamic viscosity mu (Pa s; water at 20 C)")
        ->check(above(0))
        ->capture_default_str();
    app.add_option("--p-inlet", o->p_inlet, "pressure on the lower face of the axis (Pa)")
        ->capture_default_str();
    app.add_option("--p-outlet", o->p_outlet, "pressure on the upper face (Pa)")
        ->capture_default_str();
    app.add_option("--law", *law,
                   "conductance law: poiseuille (one tube of the constriction's radius over the "
                   "centre-to-centre length) or series (pore, throat, pore tubes in series; "
                   "data-schema/flow.md)")
        ->capture_default_str();
    app.add_option("--boundary", *boundary,
                   "where the wall pressures act: band (end bands of pores) or hull (the hull's "
                   "boundary constrictions)")
        ->capture_default_str();
    app.add_option("--band", *band,
                   "width of each end band (m); default: the largest particle diameter of the "
                   "network (2 /parameters@max_radius)")
        ->check(above(0));
    app.add_option("--tolerance", o->tolerance,
                   "relative residual of the conjugate-gradient solve (README \"Flow on the "
                   "pore network\": k's error and the time against it)")
        ->check(interval(1e-15, 1e-3))
        ->capture_default_str();
    app.add_option("--threads", o->threads,
                   "threads of the sparse solve (0: the OpenMP default; the result is the same)")
        ->check(at_least(0))
        ->capture_default_str();
    return [=, &run]() -> int {
      if (!std::isfinite(o->p_inlet) || !std::isfinite(o->p_outlet) || o->p_inlet == o->p_outlet)
        throw UsageError("--p-inlet and --p-outlet must be finite and differ");
      if (!std::isfinite(o->viscosity))
        throw UsageError("--viscosity must be finite");
      for (std::size_t i = 0; i < axes->size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
          if ((*axes)[i] == (*axes)[j])
            throw UsageError("--axis " + std::to_string((*axes)[i]) + " is given twice");
      o->law = porenet::parse_conductance_law(*law);
      o->boundary = porenet::parse_flow_boundary(*boundary);
      if (!std::isfinite(*band))
        throw UsageError("--band must be finite");
      h5::check_writable(*out, "--output");
      check_distinct_files({{"input", *in}}, {{"--output", *out}});
      const io::PorenetFile net = io::read_porenet_file(*in, false); // no tetrahedra
      const double t_read = run.seconds();
      double t_solve = 0.0;
      o->band = *band;
      if (o->boundary == porenet::FlowBoundary::band && !(o->band > 0.0)) {
        if (!(net.meta.max_radius > 0.0))
          throw UsageError(*in + " predates /parameters@max_radius (build-porenet before "
                                 "2026-12-16): give --band or rebuild the network");
        o->band = 2.0 * net.meta.max_radius; // one largest grain diameter
        for (int a : *axes) {
          const double len = net.meta.box_hi[a - 1] - net.meta.box_lo[a - 1];
          if (!(len > 2.0 * o->band))
            throw InputError(*in + ": the sample (" + std::to_string(len) + " m along axis " +
                             std::to_string(a) +
                             ") is too short for the default end bands (the largest grain "
                             "diameter, " +
                             std::to_string(o->band) + " m each): give a narrower --band");
        }
      }
      std::vector<io::FlowFileEntry> flows;
      for (int a : *axes) {
        porenet::FlowOptions fo = *o;
        fo.axis = a - 1;
        WallTimer ts;
        io::FlowFileEntry e{fo,
                            porenet::solve_flow(net.graph, net.meta.box_lo, net.meta.box_hi, fo)};
        t_solve += ts.seconds();
        const auto& r = e.result;
        std::printf("axis %d: k = %.6g m2  Q = %.6g m3/s  |balance| %.2e  %d CG iterations  "
                    "%zu isolated pores  (boundary %s",
                    a, r.permeability, r.inflow, r.max_imbalance, r.iterations, r.isolated_pores,
                    porenet::to_string(fo.boundary).c_str());
        if (fo.boundary == porenet::FlowBoundary::band)
          std::printf(", band %.4g m", fo.band);
        std::printf(")\n");
        flows.push_back(std::move(e));
      }
      io::write_flow_file(*out, flows, run.provenance({io::input_ref(*in)}));
      std::printf("timings (s): read %.3f, solve %.3f; wrote %s in %.3f s\n", t_read, t_solve,
                  out->c_str(), run.seconds());
      return 0;
    };
  });
}
