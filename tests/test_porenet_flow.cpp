// Flow on the pore network (lib/porenet/flow): a series chain against the closed form,
// mass conservation, isotropy of k on cubic lattices, k ~ R^2 under scaling, linear pressure
// on a uniform lattice, no flow through side walls, isolated pores.
#include "core/error.hpp"
#include "porenet/flow.hpp"
#include "porenet/network.hpp"
#include "test_porenet_fixtures.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace erodem;
using namespace erodem::porenet;
using namespace porenet_fixtures;

namespace {
constexpr double pi = 3.14159265358979323846;

Pore pore_at(double x) {
  Pore p;
  p.centre = Vec3(x, 0.5, 0.5);
  p.radius = 0.1;
  return p;
}
Constriction link(int a, int b, double r, Vec3 c = Vec3::Zero()) {
  Constriction k;
  k.pore_a = a;
  k.pore_b = b;
  k.radius = r;
  k.centre = c;
  return k;
}

PoreGraph network_of(const Packing& p) {
  Options o;
  o.wall_lo = p.lo;
  o.wall_hi = p.hi;
  return graph_of(build_network(p.pos, p.radius, {}, o));
}

double k_along(const PoreGraph& g, const Packing& p, int axis, FlowResult* out = nullptr,
               FlowBoundary b = FlowBoundary::hull, double band = 0.0,
               ConductanceLaw law = ConductanceLaw::poiseuille) {
  FlowOptions fo;
  fo.axis = axis;
  fo.law = law;
  fo.boundary = b;
  fo.band = band;
  const FlowResult r = solve_flow(g, p.lo, p.hi, fo);
  if (out)
    *out = r;
  return r.permeability;
}
} // namespace

TEST_CASE("flow: a series chain of conduits gives the closed-form flux and pressures", "[flow]") {
  // inlet wall (x = 0) - pore 0 (x 1) - pore 1 (x 2) - pore 2 (x 3) - outlet wall (x = 4)
  PoreGraph g;
  g.pores = {pore_at(1), pore_at(2), pore_at(3)};
  const double r0 = 0.1, r1 = 0.2, r2 = 0.15, r3 = 0.05;
  g.constrictions = {link(0, int(wall_code(0)), r0, Vec3(0, 0.5, 0.5)), link(0, 1, r1),
                     link(1, 2, r2), link(2, int(wall_code(1)), r3, Vec3(4, 0.5, 0.5)),
                     link(1, int(wall_code(2)), 0.3, Vec3(2, 0, 0.5))}; // a side wall: no flow
  FlowOptions o;
  o.boundary = FlowBoundary::hull; // the walls' constrictions carry the pressures
  o.law = ConductanceLaw::poiseuille;
  o.viscosity = 2e-3;
  o.p_inlet = 10.0;
  o.p_outlet = 4.0;
  const FlowResult r = solve_flow(g, Vec3(0, 0, 0), Vec3(4, 1, 1), o);
  // g = pi r^4 / (8 mu L), every L = 1 here; in series Q = dp / sum(1/g)
  auto gk = [&](double rr) { return pi * std::pow(rr, 4) / (8 * o.viscosity * 1.0); };
  const double R = 1 / gk(r0) + 1 / gk(r1) + 1 / gk(r2) + 1 / gk(r3);
  const double Q = 6.0 / R;
  CHECK(r.inflow == Approx(Q).epsilon(1e-10));
  CHECK(r.outflow == Approx(Q).epsilon(1e-10));
  CHECK(r.pressure[0] == Approx(10.0 - Q / gk(r0)).epsilon(1e-10));
  CHECK(r.pressure[2] == Approx(4.0 + Q / gk(r3)).epsilon(1e-10));
  CHECK(r.flux[1] == Approx(Q).epsilon(1e-10));
  CHECK(r.flux[4] == 0.0); // side wall
  CHECK(r.max_imbalance < 1e-10);
  // Darcy: k = mu Q L / (A dp) over the domain: x from the inlet to the outlet constriction
  // (0 to 4), y and z the box (no constriction on those walls but the side one at y = 0)
  CHECK(r.domain.lo.x() == 0.0);
  CHECK(r.domain.hi.x() == 4.0);
  CHECK(r.permeability == Approx(o.viscosity * Q * 4.0 / (1.0 * 6.0)).epsilon(1e-12));
  CHECK(r.isolated_pores == 0);
}

TEST_CASE("flow: a pore without a path to either wall is left out (NaN), not singular", "[flow]") {
  PoreGraph g;
  g.pores = {pore_at(1), pore_at(2), pore_at(3)};
  g.constrictions = {link(0, int(wall_code(0)), 0.1, Vec3(0, 0.5, 0.5)),
                     link(0, int(wall_code(1)), 0.1, Vec3(4, 0.5, 0.5)), link(1, 2, 0.1)};
  FlowOptions hull;
  hull.boundary = FlowBoundary::hull;
  hull.law = ConductanceLaw::poiseuille;
  const FlowResult r = solve_flow(g, Vec3(0, 0, 0), Vec3(4, 1, 1), hull);
  CHECK(r.isolated_pores == 2);
  CHECK(std::isnan(r.pressure[1]));
  CHECK(r.inflow == Approx(r.outflow).epsilon(1e-12));
  PoreGraph none;
  none.pores = {pore_at(1)};
  CHECK_THROWS_AS(solve_flow(none, Vec3(0, 0, 0), Vec3(4, 1, 1), hull), InputError);
  FlowOptions band;
  band.band = 0.5; // pores at x 1, 2, 3: none in a band of 0.5 and no hull faces
  CHECK_THROWS_AS(solve_flow(g, Vec3(0, 0, 0), Vec3(4, 1, 1), band), InputError);
  band.band = 2.5; // the bands overlap
  CHECK_THROWS_AS(solve_flow(g, Vec3(0, 0, 0), Vec3(4, 1, 1), band), UsageError);
  band.band = 0.0;
  CHECK_THROWS_AS(solve_flow(g, Vec3(0, 0, 0), Vec3(4, 1, 1), band), UsageError);
}

TEST_CASE("flow with end bands: a chain between two banded pores", "[flow]") {
  // pores at x 0.5 (lower band), 1.5, 2.5 (free), 3.5 (upper band) between walls at 0 and 4;
  // the bands hold the linear field p(x) = 10 - 6 x / 4, so the free chain sees 9.25 and
  // 4.75 at its ends
  PoreGraph g;
  g.pores = {pore_at(0.5), pore_at(1.5), pore_at(2.5), pore_at(3.5)};
  const double r0 = 0.1, r1 = 0.2, r2 = 0.15;
  g.constrictions = {link(0, 1, r0), link(1, 2, r1), link(2, 3, r2),
                     link(1, int(wall_code(2)), 0.3, Vec3(1.5, 0, 0.5)),  // side wall
                     link(0, int(wall_code(0)), 0.3, Vec3(0, 0.5, 0.5))}; // the inlet: no flow
  FlowOptions o;
  o.law = ConductanceLaw::poiseuille;
  o.band = 1.0;
  o.viscosity = 2e-3;
  o.p_inlet = 10.0;
  o.p_outlet = 4.0;
  const FlowResult r = solve_flow(g, Vec3(0, 0, 0), Vec3(4, 1, 1), o);
  auto gk = [&](double rr) { return pi * std::pow(rr, 4) / (8 * o.viscosity * 1.0); };
  const double Q = (9.25 - 4.75) / (1 / gk(r0) + 1 / gk(r1) + 1 / gk(r2));
  CHECK(r.band_side == std::vector<std::int8_t>{-1, 0, 0, 1});
  CHECK(r.pressure[0] == 9.25);
  CHECK(r.pressure[3] == 4.75);
  CHECK(r.inflow == Approx(Q).epsilon(1e-10));
  CHECK(r.outflow == Approx(Q).epsilon(1e-10));
  CHECK(r.pressure[1] == Approx(9.25 - Q / gk(r0)).epsilon(1e-10));
  CHECK(r.flux[3] == 0.0);
  CHECK(r.flux[4] == 0.0);
  CHECK(r.conductance[4] == 0.0);
  // k = mu Q L / (A dp) between the walls (= mu Q L_i / (A dp_i) over the interior)
  CHECK(r.permeability == Approx(o.viscosity * Q * 4.0 / (1.0 * 6.0)).epsilon(1e-12));
}

TEST_CASE("flow on cubic lattices: mass conserved, k isotropic and ~ R^2", "[flow]") {
  for (const ConductanceLaw law : {ConductanceLaw::series, ConductanceLaw::poiseuille})
    for (const FlowBoundary b : {FlowBoundary::band, FlowBoundary::hull})
      for (const bool fcc_lattice : {false, true}) {
        const double R = 0.002;
        const Packing p = fcc_lattice ? fcc(2, R) : simple_cubic(3, R);
        const PoreGraph g = network_of(p);
        FlowResult rx;
        const double kx = k_along(g, p, 0, &rx, b, R, law),
                     ky = k_along(g, p, 1, nullptr, b, R, law),
                     kz = k_along(g, p, 2, nullptr, b, R, law);
        INFO((fcc_lattice ? "fcc" : "simple cubic")
             << " boundary " << to_string(b) << " law " << to_string(law) << ": k = " << kx << " "
             << ky << " " << kz);
        CHECK(kx > 0);
        CHECK(rx.max_imbalance < 1e-10);
        CHECK(rx.inflow == Approx(rx.outflow).epsilon(1e-10));
        CHECK(ky == Approx(kx).epsilon(1e-9));
        CHECK(kz == Approx(kx).epsilon(1e-9));
        // every length scaled by 2: g ~ r^4 / L ~ 8, Q ~ 8, k = mu Q L / (A dp) ~ 4
        Packing q = p;
        for (auto& x : q.pos)
          x *= 2;
        for (auto& r : q.radius)
          r *= 2;
        q.lo *= 2;
        q.hi *= 2;
        CHECK(k_along(network_of(q), q, 0, nullptr, b, 2 * R, law) == Approx(4 * kx).epsilon(1e-9));
      }
}

TEST_CASE("flow with end bands on a simple cubic lattice: the closed-form k", "[flow]") {
  // n cubes (n + 1 spheres) per side touching the walls (box 2 (n+1) R): n^3 cube pores on
  // layers 2R apart, the first and last layers on the hull faces (the bands), columns of
  // square constrictions of radius (sqrt 2 - 1) R (METHODS 6.4) and conduits 2R long between
  // pores of inscribed radius (sqrt 3 - 1) R; the linear field is exact, so each of the n^2
  // columns carries g 2R dp / L and k = mu n^2 g 2R / (2 (n+1) R)^2, with
  // poiseuille: g = pi rc^4 / (8 mu 2R);
  // series: 1/g = 8 mu / pi (2 rp / rp^4 + (2R - 2 rp) / rc^4)
  const double R = 0.002;
  const double mu = 1e-3, rc = (std::sqrt(2.0) - 1) * R, rp = (std::sqrt(3.0) - 1) * R;
  const double g_pois = pi * std::pow(rc, 4) / (8 * mu * 2 * R);
  const double g_series =
      pi / (8 * mu) / (2 * rp / std::pow(rp, 4) + (2 * R - 2 * rp) / std::pow(rc, 4));
  for (int n : {4, 5})
    for (const ConductanceLaw law : {ConductanceLaw::poiseuille, ConductanceLaw::series}) {
      const Packing p = simple_cubic(n, R);
      const PoreGraph g = network_of(p);
      const double gc = law == ConductanceLaw::series ? g_series : g_pois;
      const double k = mu * n * n * gc * 2 * R / std::pow(2 * (n + 1) * R, 2);
      for (int axis = 0; axis < 3; ++axis) {
        FlowResult r;
        INFO("n = " << n << " axis " << axis + 1 << " law " << to_string(law));
        CHECK(k_along(g, p, axis, &r, FlowBoundary::band, R, law) == Approx(k).epsilon(1e-6));
        CHECK(r.max_imbalance < 1e-10);
      }
    }
  // the infinite lattice (n -> inf): k / R^2 = 0.0029 (poiseuille), 0.0084 (series) against
  // Zick & Homsy's Stokes solution for touching spheres, about 0.010 (METHODS 6 has no flow;
  // data-schema/flow.md)
  CHECK(mu * g_pois / (2 * R) / (R * R) == Approx(0.00289).epsilon(0.01));
  CHECK(mu * g_series / (2 * R) / (R * R) == Approx(0.0084).epsilon(0.02));
}

TEST_CASE("flow: the pressure falls linearly across a uniform simple cubic lattice", "[flow]") {
  const Packing p = simple_cubic(4, 0.002);
  const PoreGraph g = network_of(p);
  FlowResult r;
  k_along(g, p, 0, &r);
  // p(x) = p_in + (p_out - p_in) (x - lo) / L for every pore: the lattice is uniform and a
  // wall conduit is half a cell long, so the line runs between the hull's faces
  const double L = r.domain.hi.x() - r.domain.lo.x();
  CHECK(L == Approx(p.hi.x() - p.lo.x() - 2 * 0.002).epsilon(1e-12)); // the hull of the centres
  double worst = 0.0;
  for (std::size_t i = 0; i < g.pores.size(); ++i) {
    const double lin = 1.0 - (g.pores[i].centre.x() - r.domain.lo.x()) / L;
    worst = std::max(worst, std::abs(r.pressure[i] - lin));
  }
  INFO("hull: largest departure from the line (Pa, dp = 1 Pa): " << worst);
  CHECK(worst < 1e-9);
  // end bands: the line between the walls themselves
  k_along(g, p, 0, &r, FlowBoundary::band, 0.002);
  CHECK(r.domain.lo.x() == p.lo.x());
  CHECK(r.domain.hi.x() == p.hi.x());
  worst = 0.0;
  for (std::size_t i = 0; i < g.pores.size(); ++i) {
    const double lin = 1.0 - (g.pores[i].centre.x() - p.lo.x()) / (p.hi.x() - p.lo.x());
    worst = std::max(worst, std::abs(r.pressure[i] - lin));
  }
  INFO("bands: largest departure from the line (Pa, dp = 1 Pa): " << worst);
  CHECK(worst < 1e-9);
}
