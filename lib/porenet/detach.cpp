#include "porenet/detach.hpp"
#include "core/error.hpp"
#include "measure/void_ratio.hpp"
#include "porenet/transport.hpp"
#include <cmath>
#include <limits>

namespace erodem::porenet {

std::vector<double> detachment_gradient(const PoreGraph& g, const FlowResult& unit,
                                        const FlowOptions& uo, const Vec3& box_lo,
                                        const Vec3& box_hi, const State& s,
                                        const std::vector<std::uint8_t>& mask,
                                        const std::vector<int>& pore_of_particle,
                                        const DetachOptions& opt) {
  const std::size_t n = s.size();
  if (mask.size() != n || pore_of_particle.size() != n)
    throw UsageError("detachment: one mask flag and one pore per particle");
  if (!(opt.fluid_unit_weight > 0.0))
    throw UsageError("detachment: the fluid's unit weight must be > 0");
  // the mean pressure gradient of the unit flow (Pa/m): its drop between the walls
  const double mean = std::abs(uo.p_inlet - uo.p_outlet) / (box_hi[uo.axis] - box_lo[uo.axis]);
  // steepest drop per length out of each pore, in units of the mean gradient
  std::vector<double> steep(g.pores.size(), 0.0);
  for (std::size_t k = 0; k < g.constrictions.size(); ++k) {
    const Constriction& c = g.constrictions[k];
    if (c.pore_b < 0 || !(unit.conductance[k] > 0.0))
      continue;
    const double pa = unit.pressure[std::size_t(c.pore_a)],
                 pb = unit.pressure[std::size_t(c.pore_b)];
    if (std::isnan(pa) || std::isnan(pb))
      continue;
    // the magnitude: the seepage force follows |grad p| (a pore of the outlet band has no
    // neighbour downstream, only upstream ones)
    const double gr = std::abs(pa - pb) / conduit_length(g, c) / mean;
    steep[std::size_t(c.pore_a)] = std::max(steep[std::size_t(c.pore_a)], gr);
    steep[std::size_t(c.pore_b)] = std::max(steep[std::size_t(c.pore_b)], gr);
  }
  std::vector<double> hold(n, 0.0);   // T: sum of the contacts' normal forces
  for (const Contact& c : s.contacts) // a wall contact (b < 0) holds its particle too
    for (const std::int64_t p : {c.a, c.b})
      if (p >= 0 && std::size_t(p) < n)
        hold[std::size_t(p)] += c.fn;
  std::vector<double> out(n, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < n; ++i) {
    if (!mask[i])
      continue;
    const int P = pore_of_particle[i];
    const double G = P >= 0 ? steep[std::size_t(P)] : 0.0;
    const double V = measure::sphere_volume(s.radius[i]);
    if (hold[i] <= 0.0)
      out[i] = 0.0;
    else if (!(G > 0.0))
      out[i] = std::numeric_limits<double>::infinity();
    else
      out[i] = hold[i] / (V * opt.fluid_unit_weight * G); // V rho_w g i G = T
  }
  return out;
}

} // namespace erodem::porenet
