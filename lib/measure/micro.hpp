#pragma once
// Everything METHODS 4 computes from one state, in one pass (tool analyze-micro).
#include "core/state.hpp"
#include "measure/contact_geometry.hpp"
#include "measure/coordination.hpp"
#include "measure/fabric.hpp"
#include "measure/networks.hpp"
#include "measure/skeleton.hpp"
#include "measure/stress.hpp"
#include "measure/void_ratio.hpp"

namespace erodem::measure {

struct MicroOptions {
  SkeletonOptions skeleton;
  MicroCategoryOptions category;
  int pdf_bins = 60;      ///< bins of the f_n/<f_n> histogram
  double pdf_x_max = 6.0; ///< upper end of the histogram (-)
};

/// Size descriptors of a sample for the REV statistics (METHODS 1.1, 4).
struct SampleSize {
  double D_max = 0.0;        ///< largest diameter (m)
  double d_max_fine = 0.0;   ///< largest fine diameter (m); NaN without fines
  double D_min_coarse = 0.0; ///< smallest coarse diameter (m); NaN without coarse
  double Gr = 0.0;           ///< gap ratio D_min / d_max as found in the sample (-)
  double L_over_D_max = 0.0; ///< V^(1/3) / D_max (cube edge over largest diameter) (-)
};
SampleSize sample_size(const State& s);

struct MicroAnalysis {
  SampleSize size;
  VoidRatios voids;
  Coordination coordination;
  Fabric fabric;
  Vec3 wall_stress = Vec3::Zero(); ///< METHODS 2.3 (Pa)
  HomogenisedStress stress;
  /// the homogenised vs wall stress mismatch (an error indicator, METHODS 7):
  /// homogenised_vs_wall_mismatch(stress.total, wall_stress) (stress.hpp)
  double homogenised_vs_wall_mismatch = 0.0;
  InternalMoments moments;
  std::vector<Mat3> particle_stress;
  FractionStress fractions;
  ForceNetworks networks;
  ForcePdf pdf;
  SkeletonClass skeleton;
  SkeletonStats skeleton_stats;
  MicroCategory category;
};

/// METHODS 4 on state s. Throws InputError when the state has no contact (a
/// fresh sample has nothing to analyse) or its contacts are inconsistent.
MicroAnalysis analyze_micro(const State& s, const MicroOptions& opt = {});

} // namespace erodem::measure
