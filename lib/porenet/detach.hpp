#pragma once
// Detachment of fines under a hydraulic gradient (data-schema/transport.md "Detachment under a
// gradient"): the seepage force on a fine in its pore against the contact forces that hold it.
#include "core/state.hpp"
#include "porenet/flow.hpp"
#include <cstdint>
#include <vector>

namespace erodem::porenet {

struct DetachOptions {
  double fluid_unit_weight = 9810.0; ///< rho_w g (N/m3): the gradient i is dh/dx, dp/dx = rho_w g i
};

/// Per particle the hydraulic gradient i at which it detaches (NaN where not in `mask`):
/// i_crit = T / (V rho_w g G_P), with V the particle's volume, T the sum of the normal forces of
/// its contacts (0 with none: any gradient detaches it) and G_P the steepest pressure
/// difference per length between its pore and a neighbour, |p_P - p_Q| / L_PQ (an estimate of
/// |grad p| there), in units of the mean gradient of
/// `unit` (a banded flow, FlowBoundary::band; 1 on a uniform lattice). +inf where G_P = 0 (no
/// flow through the pore). `pore_of_particle`: the pore each particle starts in (-1: none).
std::vector<double> detachment_gradient(const PoreGraph& g, const FlowResult& unit,
                                        const FlowOptions& unit_options, const Vec3& box_lo,
                                        const Vec3& box_hi, const State& s,
                                        const std::vector<std::uint8_t>& mask,
                                        const std::vector<int>& pore_of_particle,
                                        const DetachOptions& opt = {});

} // namespace erodem::porenet
