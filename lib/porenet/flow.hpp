#pragma once
// Steady Stokes flow on the pore network (data-schema/flow.md; README "Flow on the pore network"):
// pores are nodes with one pressure each, constrictions are conduits of hydraulic
// conductance g; fixed pressures on the inlet and outlet walls of one axis, no flow through
// the other four; one sparse symmetric solve gives the pore pressures, the flux of every
// constriction and the sample's Darcy permeability along the axis.
#include "porenet/transport.hpp"
#include <string>
#include <vector>

namespace erodem::porenet {

/// Conductance law of a constriction (data-schema/flow.md "Conductance laws").
enum class ConductanceLaw {
  /// one Poiseuille tube of the constriction's radius r over the distance L between the
  /// centres it joins (pore to pore; pore to the constriction's centre on a wall):
  /// g = pi r^4 / (8 mu L)
  poiseuille,
  /// Poiseuille tubes in series: each pore's inscribed radius over that radius, the
  /// constriction's radius over the rest of L (conduit_segments):
  /// 1/g = 8 mu / pi (l_a / r_a^4 + l_t / r^4 + l_b / r_b^4)
  series,
};
ConductanceLaw parse_conductance_law(const std::string& s); ///< "poiseuille" or "series"
std::string to_string(ConductanceLaw l);

/// Where the wall pressures act (data-schema/flow.md "Boundary conditions").
enum class FlowBoundary {
  /// pores whose centre lies within `band` of the inlet or outlet wall, or that have a hull
  /// face on it, have the pressure of the linear field between the two walls (no flow through
  /// any wall); k is measured on the rest (the default: the hull's few large facets on a flat
  /// wall are not openings)
  band,
  /// the hull's boundary constrictions on the inlet and outlet faces carry the wall pressures
  hull,
};
FlowBoundary parse_flow_boundary(const std::string& s); ///< "band" or "hull" (UsageError else)
std::string to_string(FlowBoundary b);

struct FlowOptions {
  int axis = 0; ///< flow axis, 0-based (0 = x, METHODS axis 1)
  FlowBoundary boundary = FlowBoundary::band;
  double band = 0.0;         ///< FlowBoundary::band: width of each end band (m), > 0
  double viscosity = 1.0e-3; ///< dynamic viscosity mu (Pa s), water at 20 C
  double p_inlet = 1.0;      ///< pressure on the lower wall of the axis (Pa)
  double p_outlet = 0.0;     ///< pressure on the upper wall (Pa)
  ConductanceLaw law = ConductanceLaw::series;
  double tolerance = 1e-12; ///< relative residual of the conjugate-gradient solve
  /// threads of Eigen's sparse products in the solve (0: the OpenMP default); the result does
  /// not depend on it (each row's product is one thread's)
  int threads = 1;
};

/// The flow domain, whose lower and upper planes carry p_inlet and p_outlet. FlowBoundary::band:
/// the walls. FlowBoundary::hull: the triangulated hull, per axis the mean coordinate of the
/// constriction centres on the lower and on the upper wall (the wall where it has none).
struct FlowDomain {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
};

struct FlowResult {
  std::vector<double> pressure;    ///< per pore (Pa); NaN for a pore cut off from both walls
  std::vector<double> flux;        ///< per constriction, from pore_a to pore_b (or its wall), m3/s
  std::vector<double> conductance; ///< per constriction (m3 / (Pa s)); 0: no flow (side wall)
  double inflow = 0.0;             ///< flux out of the inlet band (or the inlet wall), m3/s
  double outflow = 0.0;            ///< flux into the outlet band (or the outlet wall), m3/s
  /// per pore: -1 in the lower band of the axis, +1 in the upper band, 0 free (FlowBoundary::band)
  std::vector<std::int8_t> band_side;
  double permeability = 0.0;      ///< Darcy k = mu Q L / (A (p_in - p_out)) of the domain (m2)
  FlowDomain domain;              ///< L and A of k: the hull between the walls' constrictions
  double max_imbalance = 0.0;     ///< max over free connected pores of |sum of fluxes| / inflow
  int iterations = 0;             ///< of the solver
  std::size_t isolated_pores = 0; ///< pores with no path to either fixed-pressure wall
};

/// Length of a constriction's conduit: from pore centre to pore centre (on a wall: from the
/// pore's centre to the constriction's), at least the inscribed radii it joins (a pore on a
/// wall can have its centre on the wall's constriction).
double conduit_length(const PoreGraph& g, const Constriction& c);

/// The conduit split pore a / throat / pore b: each pore's share its inscribed radius (0 for
/// the wall of a boundary constriction), the throat the rest of conduit_length, at least 1e-3
/// of it (the Statoil export's link2 lengths).
struct ConduitSegments {
  double pore_a = 0.0, throat = 0.0, pore_b = 0.0;
};
ConduitSegments conduit_segments(const PoreGraph& g, const Constriction& c);

/// Hydraulic conductance of a constriction (m3 / (Pa s)) under `law`.
double conductance(const PoreGraph& g, const Constriction& c, ConductanceLaw law, double mu);

FlowDomain flow_domain(const PoreGraph& g, const Vec3& box_lo, const Vec3& box_hi);

/// Solves the flow (InputError when no open path joins the inlet to the outlet face); `box_lo`,
/// `box_hi` (the walls) stand in for a hull face without constrictions. Throws InputError when no
/// pore connects the inlet to the outlet.
/// `closed` (empty, or one flag per constriction): constrictions with no conductance (plugged
/// by a blocked fine).
FlowResult solve_flow(const PoreGraph& g, const Vec3& box_lo, const Vec3& box_hi,
                      const FlowOptions& opt, const std::vector<std::uint8_t>& closed = {});

} // namespace erodem::porenet
