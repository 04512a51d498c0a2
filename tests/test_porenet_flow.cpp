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

double k_along(const PoreGraph& g, const Packing& p, int axis, FlowResult* out = nullptr) {
  FlowOptions fo;
  fo.axis = axis;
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
  const FlowResult r = solve_flow(g, Vec3(0, 0, 0), Vec3(4, 1, 1), FlowOptions{});
  CHECK(r.isolated_pores == 2);
  CHECK(std::isnan(r.pressure[1]));
  CHECK(r.inflow == Approx(r.outflow).epsilon(1e-12));
  PoreGraph none;
  none.pores = {pore_at(1)};
  CHECK_THROWS_AS(solve_flow(none, Vec3(0, 0, 0), Vec3(4, 1, 1), FlowOptions{}), InputError);
}

TEST_CASE("flow on cubic lattices: mass conserved, k isotropic and ~ R^2", "[flow]") {
  for (const bool fcc_lattice : {false, true}) {
    const double R = 0.002;
    const Packing p = fcc_lattice ? fcc(2, R) : simple_cubic(3, R);
    const PoreGraph g = network_of(p);
    FlowResult rx;
    const double kx = k_along(g, p, 0, &rx), ky = k_along(g, p, 1), kz = k_along(g, p, 2);
    INFO((fcc_lattice ? "fcc" : "simple cubic") << ": k = " << kx << " " << ky << " " << kz);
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
    CHECK(k_along(network_of(q), q, 0) == Approx(4 * kx).epsilon(1e-9));
  }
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
  INFO("largest departure from the line (Pa, dp = 1 Pa): " << worst);
  CHECK(worst < 1e-9);
}
