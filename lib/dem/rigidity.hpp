#pragma once
// Rigidity of the contacts (METHODS 1.3): kappa = (k_n/D) / p, and what it means for
// the smallest fine of a gap-graded sample. Checked before a stage runs so that a scene
// the linear contact model cannot represent is refused with its reason instead of dying
// at the overlap health limit thousands of steps later (README "Stability").
#include <cstdio>
#include <string>

namespace erodem::dem {

/// kappa = (k_n/D) / p (METHODS 1.3): the inverse of a typical contact's overlap per
/// diameter under the stress p.
inline double rigidity(double kn_over_d, double p) {
  return kn_over_d / p;
}

/// Overlap of the smallest fine (diameter d_min) pinched in a coarse force chain, as a
/// fraction of its radius: it carries a coarse-scale force p D_max^2 through a contact of
/// stiffness ~(k_n/D) d_min (the fine's spring dominates the series), so
/// delta / r_min = 2 (D_max / d_min)^2 / kappa. Measured on 20-coarse fc 0.2 samples
/// (Gr 3) compacted at 100 kPa: the largest final overlap is 0.3-1.3 times this.
inline double fine_overlap_estimate(double kappa, double d_min, double d_max) {
  const double s = d_max / d_min;
  return 2.0 * s * s / kappa;
}

/// sigma_1 of a drained triaxial compression at sigma_3 when q/p = 1.5, a dense sample's peak:
/// q = eta sigma_3 / (1 - eta/3), sigma_1 = sigma_3 + q = 4 sigma_3 (METHODS 3.3)
inline double peak_axial_stress(double sigma3) {
  const double eta = 1.5;
  return sigma3 * (1.0 + eta / (1.0 - eta / 3.0));
}

struct RigidityCheck {
  double kappa = 0.0;
  double fine_overlap = 0.0; ///< fine_overlap_estimate
  bool refuse = false;       ///< a pinched fine would overlap its radius: refuse the stage
  std::string message;       ///< reason (refuse) or warning (empty when neither)
};

/// Largest overlap, fraction of the smaller radius, above which a finished stage warns that
/// its result depends on the contact stiffness (a fine pinched so far carries a coarse chain
/// through half its radius); the DEM stops only at interpenetration (Options::max_overlap).
inline constexpr double kOverlapWarn = 0.5;

/// Estimated pinched-fine overlap (fine_overlap_estimate) at which a stage is refused: under
/// the mean chain force the fine would overlap its whole radius, which the linear contact
/// model cannot represent (at Gr 3 and 100 kPa, k_n/D = 2.5e7, estimate 1.15, stopped at the
/// overlap limit on 2 of 3 seeds; 5e7, 0.58, and more passed).
inline constexpr double kRefuseFineOverlap = 1.0;

/// METHODS 1.3: warn when kappa < 500 (too soft) or above 1e6 (the time step, ~1/sqrt(kappa),
/// makes the stage slow), and when a pinched fine would overlap more than a quarter of its
/// radius; refuse at kRefuseFineOverlap.
inline RigidityCheck check_rigidity(double kn_over_d, double p, double d_min, double d_max) {
  RigidityCheck c;
  c.kappa = rigidity(kn_over_d, p);
  c.fine_overlap = fine_overlap_estimate(c.kappa, d_min, d_max);
  auto g = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", v);
    return std::string(b);
  };
  const std::string what = "k_n/D = " + g(kn_over_d) + " Pa at " + g(p) +
                           " Pa gives kappa = " + g(c.kappa) +
                           ": the smallest fine (d = " + g(d_min * 1e3) +
                           " mm) in a chain of the largest grains (D = " + g(d_max * 1e3) +
                           " mm) would overlap about " + g(c.fine_overlap) + " of its radius";
  if (c.fine_overlap >= kRefuseFineOverlap) {
    c.refuse = true;
    c.message = what + ": stiffen the material (a larger k_n/D) or lower the stress";
  } else if (c.kappa < 500.0 || c.fine_overlap > 0.25) {
    c.message = what + ": soft contacts, results depend on the stiffness (METHODS 1.3)";
  } else if (c.kappa > 1e6) {
    c.message = what + ": very stiff contacts, the time step is small and the stage slow";
  }
  return c;
}

/// The warning a finished stage gives for its largest overlap `peak` (fraction of the smaller
/// radius, max_overlap_peak); empty at or below kOverlapWarn.
inline std::string overlap_warning(double peak) {
  if (!(peak > kOverlapWarn))
    return {};
  char b[240];
  std::snprintf(b, sizeof b,
                "the largest overlap reached %.2f of the smaller radius (a fine pinched in a "
                "coarse chain): the result depends on the contact stiffness (METHODS 1.3)",
                peak);
  return b;
}

} // namespace erodem::dem
