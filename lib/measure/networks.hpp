#pragma once
// Strong and weak force networks (Radjai; METHODS 4), the probability density
// of f_n / <f_n>, the skeleton / loose fraction statistics and the four
// micro-structure categories (METHODS 4).
#include "core/state.hpp"
#include "measure/contact_geometry.hpp"
#include "measure/skeleton.hpp"
#include "measure/stress.hpp"
#include <array>
#include <string>
#include <vector>

namespace erodem::measure {

/// Strong/weak split of the particle-particle contacts (wall contacts are not
/// part of the network; shares are relative to the interior stress
/// sigma^CC + sigma^CF + sigma^FF, so strong + weak = 1).
struct ForceNetworks {
  double fn_mean = 0.0;                  ///< threshold <f_n> of particle-particle contacts (N)
  std::int64_t n_strong = 0, n_weak = 0; ///< particle-particle contacts
  Mat3 sigma_strong = Mat3::Zero(), sigma_weak = Mat3::Zero(); ///< (Pa)
  double p_share_strong = 0.0, p_share_weak = 0.0;             ///< p^s / p^int, p^w / p^int (-)
  double q_share_strong = 0.0, q_share_weak = 0.0;             ///< q^s / q^int, q^w / q^int (-)
  double weak_percent = 0.0; ///< 100 n_weak / (n_strong + n_weak) (%)
  /// fractions of CC, CF, FF contacts among the strong contacts (-, sum 1)
  std::array<double, 3> strong_fraction{0.0, 0.0, 0.0};
};

ForceNetworks force_networks(const State& s, const ContactGeometry& g);

/// Probability density of x = f_n / <f_n> over the particle-particle contacts on
/// n_bins equal bins of [0, x_max] (GSL histogram); contacts above x_max are
/// counted in `overflow` and, like all contacts, in the normalisation, so
/// sum pdf * width + overflow/n = 1.
struct ForcePdf {
  std::vector<double> edges; ///< n_bins + 1 bin edges of x (-)
  std::vector<double> pdf;   ///< density (-)
  std::int64_t n = 0, overflow = 0;
  double x_max_observed = 0.0;
};
ForcePdf force_pdf(const State& s, int n_bins = 60, double x_max = 6.0);

/// Mass percentages and stresses of the skeleton and the loose fraction (METHODS 4).
struct SkeletonStats {
  double loose_fines_percent = 0.0;    ///< loose fines mass / total solid mass (%)
  double loose_coarse_percent = 0.0;   ///< loose coarse mass / total solid mass (%)
  double floating_fines_percent = 0.0; ///< fines with no contact / total solid mass (%)
  double skeleton_percent = 0.0;       ///< skeleton mass / total solid mass (%)
  std::int64_t n_skeleton = 0, n_loose = 0, n_floating = 0;
  Mat3 sigma_skeleton = Mat3::Zero(); ///< (1/V) sum of M^p over skeleton particles (Pa)
  Mat3 sigma_loose = Mat3::Zero();    ///< (1/V) sum of M^p over loose particles (Pa)
};

SkeletonStats skeleton_stats(const State& s, const SkeletonClass& k, const InternalMoments& im);

/// The four micro-structure categories of the mixture (METHODS 4). Decision
/// (data-schema/analysis.md): with s_X = q^X / (q^CC + q^CF + q^FF) the category
/// shares of q,
///   FF largest                              -> 4 fines matrix with coarse inclusions
///   else CF largest                         -> 3 fines reinforcing, C-F dominant
///   else (CC largest) s_CF + s_FF < fines_floating_share (0.10)
///                                           -> 1 fines floating (not load bearing)
///   else                                    -> 2 fines reinforcing, C-C dominant.
/// When |q| < isotropic_q_over_p * p (q/p below 0.05: nearly isotropic, shares of q
/// are noise) the shares of p are used instead and `basis` says "p".
struct MicroCategory {
  int category = 0; ///< 1..4
  std::string name;
  std::string basis;                          ///< "q" or "p"
  std::array<double, 3> share{0.0, 0.0, 0.0}; ///< s_CC, s_CF, s_FF on that basis
  std::array<double, 3> q_share{0.0, 0.0, 0.0};
  std::array<double, 3> p_share{0.0, 0.0, 0.0};
};
struct MicroCategoryOptions {
  double fines_floating_share = 0.10;
  double isotropic_q_over_p = 0.05;
};
const char* micro_category_name(int category);
MicroCategory micro_category(const HomogenisedStress& h, const MicroCategoryOptions& opt = {});

} // namespace erodem::measure
