#pragma once
// Particle size distributions (METHODS 1.1, 1.2). A PSD is a list of segments; within
// a segment the cumulative MASS curve is linear in diameter ("uniform by mass"), so the
// NUMBER density is proportional to 1/d^3 there.
#include "core/rng.hpp"
#include "core/state.hpp"
#include <string>
#include <vector>

namespace erodem::sample {

struct PsdSegment {
  double d_lo = 0, d_hi = 0; ///< diameters (m), d_lo <= d_hi (equal: a single size)
  double mass_fraction = 0;  ///< share of the total solid mass
  Fraction fraction = coarse;
};

struct Psd {
  std::vector<PsdSegment> segments;
  double fine_below = 0; ///< diameter threshold (m) separating fines from coarse

  /// fine content fc = m_F/(m_F + m_C) the PSD implies (METHODS 1.1)
  double fine_content() const;
  double d_max() const;
  double d_min() const;
  /// percent passing (by mass, 0..100) at diameter d
  double passing(double d) const;
  /// diameter at a given percent passing (D10 = quantile(10), etc.)
  double quantile(double percent) const;
  /// expected particle mass of fraction f (number-weighted), density rho
  double mean_mass(Fraction f, double rho) const;
  /// draw one diameter of fraction f (segment chosen by number share, then 1/d^3 inverse CDF)
  double draw(Fraction f, Rng& rng) const;
  bool has(Fraction f) const;
};

/// Gap-graded binary mixture (METHODS 1.1): fines [d_min, d_min*fine_width],
/// coarse [Gr*d_max_fine, Gr*d_max_fine*coarse_width], fine content fc.
/// Throws UsageError on fc outside [0,1], Gr < 1, non-positive sizes or widths < 1.
Psd binary_psd(double fc, double gap_ratio, double d_min_fine, double fine_width,
               double coarse_width);

/// PSD from a table of (diameter, percent passing by mass), piecewise linear between
/// points (METHODS 1.2). Diameters in metres, strictly increasing; passing non-decreasing
/// from 0 to 100. Segments below `fine_below` are fines (a straddling segment is split).
Psd table_psd(const std::vector<double>& diameter, const std::vector<double>& passing,
              double fine_below);

/// Reads a table file: lines "diameter_mm percent_passing" (comma or blank separated,
/// '#' comments). Throws InputError naming the file and line.
Psd read_psd_table(const std::string& path, double fine_below);

/// The closed-form inverse CDF of the 1/d^3 number density on [a, b] (u in [0,1)).
double inverse_cdf_inv_cube(double a, double b, double u);

} // namespace erodem::sample
