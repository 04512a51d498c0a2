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

/// Conductance law of a constriction.
enum class ConductanceLaw {
  /// Poiseuille tube of the constriction's radius r over the distance L between the centres
  /// it joins (pore to pore; pore to the constriction's centre on a wall):
  /// g = pi r^4 / (8 mu L)
  poiseuille,
};
ConductanceLaw parse_conductance_law(const std::string& s); ///< "poiseuille" (UsageError else)
std::string to_string(ConductanceLaw l);

struct FlowOptions {
  int axis = 0;              ///< flow axis, 0-based (0 = x, METHODS axis 1)
  double viscosity = 1.0e-3; ///< dynamic viscosity mu (Pa s), water at 20 C
  double p_inlet = 1.0;      ///< pressure on the lower wall of the axis (Pa)
  double p_outlet = 0.0;     ///< pressure on the upper wall (Pa)
  ConductanceLaw law = ConductanceLaw::poiseuille;
  double tolerance = 1e-12; ///< relative residual of the conjugate-gradient solve
};

/// The flow domain: the triangulated hull, whose boundary faces carry the wall pressures. Per
/// axis, the mean coordinate of the constriction centres on the lower and on the upper wall
/// (the box's wall where a wall has no constriction).
struct FlowDomain {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
};

struct FlowResult {
  std::vector<double> pressure;    ///< per pore (Pa); NaN for a pore cut off from both walls
  std::vector<double> flux;        ///< per constriction, from pore_a to pore_b (or its wall), m3/s
  std::vector<double> conductance; ///< per constriction (m3 / (Pa s)); 0: no flow (side wall)
  double inflow = 0.0;             ///< total flux through the inlet wall's constrictions (m3/s)
  double outflow = 0.0;            ///< total flux through the outlet wall's constrictions (m3/s)
  double permeability = 0.0;       ///< Darcy k = mu Q L / (A (p_in - p_out)) of the domain (m2)
  FlowDomain domain;               ///< L and A of k: the hull between the walls' constrictions
  double max_imbalance = 0.0;      ///< max over connected pores of |sum of fluxes| / inflow
  int iterations = 0;              ///< of the solver
  std::size_t isolated_pores = 0;  ///< pores with no path to either fixed-pressure wall
};

/// Length of a constriction's conduit: from pore centre to pore centre (on a wall: from the
/// pore's centre to the constriction's), at least the inscribed radii it joins (a pore on a
/// wall can have its centre on the wall's constriction).
double conduit_length(const PoreGraph& g, const Constriction& c);

FlowDomain flow_domain(const PoreGraph& g, const Vec3& box_lo, const Vec3& box_hi);

/// Solves the flow (InputError when no open path joins the inlet to the outlet face); `box_lo`,
/// `box_hi` (the walls) stand in for a hull face without constrictions. Throws InputError when no
/// pore connects the inlet to the outlet.
FlowResult solve_flow(const PoreGraph& g, const Vec3& box_lo, const Vec3& box_hi,
                      const FlowOptions& opt);

} // namespace erodem::porenet
