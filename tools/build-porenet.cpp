// build-porenet: the pore network of a state (METHODS 6): weighted Delaunay
// triangulation, inscribed void spheres, merging into pores, constrictions,
// distributions; writes a pore-network file (data-schema/porenet.md).
#include "common.hpp"
#include "io/h5.hpp"
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include "measure/skeleton.hpp"
#include "porenet/network.hpp"
#include <cmath>
#include <cstdio>
#include <malloc.h>

using namespace erodem;

int main(int argc, char** argv) {
  // the network's arrays are allocated and freed by the hundred thousand (per sub-domain,
  // per face): keeping freed memory in the heap instead of handing large blocks back to the
  // kernel saves a third of the page faults (25k state: 37,400 -> 26,900; peak 108 -> 122 MB)
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  prefer_huge_pages(argv); // 2 MB pages for the heap (common.hpp; ERODEM_HUGE_PAGES=0: off)
  return tool_main("build-porenet", argc, argv, [&](CLI::App& app, const ToolRun& run) {
    app.description(
        "Pore network of a state file (METHODS 6): CGAL regular triangulation of the particle\n"
        "centres weighted by R^2, the inscribed void sphere of every tetrahedron (closed-form\n"
        "tangency, checked against all other spheres; the exact maximal ball otherwise), merging "
        "of\n"
        "tetrahedra into pores (--criterion), pores (inscribed and equivalent diameters, void\n"
        "volume = tetrahedra minus spherical sectors), constrictions (shared faces grouped by\n"
        "edges; largest sphere centred on the faces cutting no particle, and Reboul's largest\n"
        "empty disk), PSD/CSD. Writes erodem.porenet (data-schema/porenet.md).");
    app.footer(
        "Boundary handling: no mirror points. The network covers the convex hull of the\n"
        "particle centres; the box walls are solid planes for every inscribed sphere. A\n"
        "tetrahedron face on the convex hull is a boundary constriction assigned to the wall\n"
        "whose outward normal is closest to the face's; a pore holding such a face is a\n"
        "boundary pore (/pores/walls bit w set, w = 2*axis + side). Distributions use interior\n"
        "pores and constrictions only (all of them when none is interior).\n"
        "Skeleton: a particle with >= 2 strong contacts (normal force above the mean of the\n"
        "particle-particle contacts), METHODS 4.\n"
        "Memory: on glibc >= 2.35 with the kernel's THP mode \"madvise\" the tool runs itself\n"
        "once more with GLIBC_TUNABLES=glibc.malloc.hugetlb=1 (2 MB pages for the heap: the same\n"
        "network, fewer page faults); ERODEM_HUGE_PAGES=0, or GLIBC_TUNABLES already set, keeps\n"
        "the process as started.");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto crit = std::make_shared<std::string>("new");
    auto optim = std::make_shared<std::string>("constrained");
    auto gamma = std::make_shared<double>(0.0);
    auto tol = std::make_shared<double>(1e-6);
    auto skel = std::make_shared<bool>(false);
    auto nowalls = std::make_shared<bool>(false);
    auto threads = std::make_shared<int>(0);
    add_input(app, *in, "input state file (erodem.state)");
    app.add_option("-o,--output", *out, "output pore-network file (erodem.porenet)")->required();
    app.add_option("--criterion", *crit,
                   "merging of tetrahedra into pores: new (the study's rules 1-3 with "
                   "recomputation), shire (union-find on gamma > gamma_th), l1 (Reboul/Seblany "
                   "L'0 pre-pass, hosts absorb direct neighbours)")
        ->capture_default_str();
    app.add_option("--gamma-th", *gamma,
                   "overlap threshold gamma_th of rule 3 / Shire (-, relative overlap "
                   "delta/min(d1,d2); Shire 0.5 = Al-Raoush 2003, 0 = Sufian 2015)")
        ->check(interval(-1, 1))
        ->capture_default_str();
    app.add_option("--optimizer", *optim,
                   "inscribed sphere of merged sub-domains: constrained (max R s.t. |x-x_i|-R_i "
                   ">= R, exact by sequential LP), study (min sum_i ||x-x_i|-(R+R_i)|, "
                   "Nelder-Mead) or slsqp (the constrained problem by NLopt SLSQP to --tol, the "
                   "solver before; also for the constrictions)")
        ->capture_default_str();
    app.add_option("--tol", *tol,
                   "relative tolerance (-): optimizer xtol_rel and geometric tests (x radius)")
        ->check(interval(0, 0.1, true, true))
        ->capture_default_str();
    app.add_flag("--skeleton-only", *skel,
                 "triangulate the solid skeleton only (needs contacts in the state)");
    app.add_flag("--ignore-walls", *nowalls,
                 "do not use the box walls as constraints of the void spheres");
    app.add_option("--threads", *threads,
                   "OpenMP threads (0: OMP_NUM_THREADS or all cores); the network is the same "
                   "for any count")
        ->check(at_least(0))
        ->capture_default_str();
    const OptionNames names = {{"merging criterion", "--criterion"},
                               {"inscribed-sphere optimizer", "--optimizer"}};
    return naming_options(names, [=, &run]() -> int {
      if (!std::isfinite(*gamma) || *gamma < -1 || *gamma > 1)
        throw UsageError("--gamma-th must be in [-1, 1]");
      if (!(*tol > 0 && *tol < 0.1))
        throw UsageError("--tol must be in (0, 0.1)");
      if (*threads < 0)
        throw UsageError("--threads must be >= 0");
      porenet::Options o;
      o.criterion = porenet::parse_criterion(*crit);
      o.optimizer = porenet::parse_optimizer(*optim);
      o.gamma_th = *gamma;
      o.tol = *tol;
      o.walls = !*nowalls;
      o.threads = *threads;
      check_distinct_files({{"--input", *in}}, {{"--output", *out}});
      h5::check_writable(*out, "--output");
      io::ReadOptions ro;
      ro.snapshots = false;
      const io::StateFile sf = io::read_state_file(*in, ro);
      const State& s = sf.state;
      o.wall_lo = s.box.lo;
      o.wall_hi = s.box.hi;
      std::vector<std::uint8_t> use;
      if (*skel) {
        if (s.contacts.empty())
          throw InputError(*in + ": --skeleton-only needs contacts, and this state has none "
                                 "(run compact first)");
        const auto cls = measure::classify_skeleton(s);
        use = cls.in_skeleton;
        long n = 0;
        for (auto u : use)
          n += u;
        if (n < 4)
          throw InputError(*in + ": the skeleton has " + std::to_string(n) +
                           " particles (>= 2 strong contacts); a network needs at least 4");
      }
      const porenet::Network net = porenet::build_network(s.pos, s.radius, use, o);

      io::PorenetMeta meta;
      meta.criterion = *crit;
      meta.optimizer = *optim;
      meta.gamma_th = *gamma;
      meta.tol = *tol;
      meta.skeleton_only = *skel;
      meta.particle_id = s.id;
      meta.used = use.empty() ? std::vector<std::uint8_t>(s.size(), 1) : use;
      for (int h : net.tri.hidden)
        meta.used[h] = 0;
      meta.box_lo = s.box.lo;
      meta.box_hi = s.box.hi;
      meta.max_radius = 0.0;
      for (std::size_t i = 0; i < s.size(); ++i)
        if (meta.used[i])
          meta.max_radius = std::max(meta.max_radius, s.radius[i]);
      meta.provenance = run.provenance({io::input_ref(*in)});
      io::write_porenet_file(*out, net, meta);

      const auto& st = net.stats;
      const auto& t = net.time;
      int big = 0;
      for (const auto& p : net.pores)
        big = std::max(big, p.n_tets);
      std::printf("particles used %ld of %zu (hidden %ld) -> %ld tetrahedra\n", st.particles_used,
                  s.size(), st.hidden, st.tets);
      std::printf("criterion %s (gamma_th %g, optimizer %s): %zu pores (%ld boundary), largest "
                  "%d tetrahedra; %zu constrictions (%ld boundary)\n",
                  crit->c_str(), *gamma, optim->c_str(), net.pores.size(), st.boundary_pores, big,
                  net.constrictions.size(), st.boundary_constrictions);
      std::printf("PSD by number D50 %.4g mm, by volume D50 %.4g mm; CSD D_c35 %.4g mm, D_c50 "
                  "%.4g mm\n",
                  1e3 * net.psd_number.quantile(0.5), 1e3 * net.psd_volume.quantile(0.5),
                  1e3 * net.csd_number.quantile(0.35), 1e3 * net.csd_number.quantile(0.5));
      std::printf("timings (s): triangulation %.3f, inscribed spheres %.3f, merging %.3f, pores "
                  "%.3f, constrictions %.3f, distributions %.3f\n",
                  t.triangulation, t.inscribed, t.merging, t.pores, t.constrictions,
                  t.distributions);
      std::printf("indicators: closed-form rejected %ld of %ld tetrahedra, ball solves %ld "
                  "(failures %ld), plane solves %ld (failures %ld), fast path %ld, centres "
                  "outside their pore %ld, tetrahedra with sphere overlap/face crossing %ld, "
                  "balls of radius 0: %ld tetrahedra, %ld pores\n",
                  st.closed_form_rejected, st.tets, st.solver.calls, st.solver.failures,
                  st.plane_solver.calls, st.plane_solver.failures, st.fast_path, st.centre_outside,
                  st.overlap_tets, st.zero_radius_tets, st.zero_radius_pores);
      std::printf("wrote %s in %.3f s\n", out->c_str(), run.seconds());
      return 0;
    });
  });
}
