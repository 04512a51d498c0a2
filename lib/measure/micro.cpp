#include "measure/micro.hpp"
#include "core/error.hpp"
#include <algorithm>
#include <cmath>
#include <limits>

namespace erodem::measure {

SampleSize sample_size(const State& s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SampleSize r;
  double dmf = -1.0, Dmc = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double d = 2.0 * s.radius[i];
    r.D_max = std::max(r.D_max, d);
    if (s.fraction[i] == fine)
      dmf = std::max(dmf, d);
    else
      Dmc = std::min(Dmc, d);
  }
  r.d_max_fine = dmf > 0.0 ? dmf : nan;
  r.D_min_coarse = std::isfinite(Dmc) ? Dmc : nan;
  r.Gr = r.D_min_coarse / r.d_max_fine; // METHODS 1.1: Gr = D_min / d_max
  r.L_over_D_max = r.D_max > 0.0 ? std::cbrt(s.box.volume()) / r.D_max : nan;
  return r;
}

MicroAnalysis analyze_micro(const State& s, const MicroOptions& opt) {
  if (s.contacts.empty())
    throw InputError("the state has no contacts (a fresh sample?): nothing to analyse; "
                     "analyse a compacted, sheared or eroded state");
  if (!(s.box.volume() > 0.0))
    throw InputError("the box has no volume");
  MicroAnalysis a;
  const ContactGeometry g = contact_geometry(s); // checks the contacts
  a.size = sample_size(s);
  a.voids = void_ratios(s);
  a.coordination = coordination(s);
  a.fabric = fabric(g);
  a.wall_stress = wall_stress(s);
  a.stress = homogenised_stress(s, g);
  a.homogenised_vs_wall_mismatch = homogenised_vs_wall_mismatch(a.stress.total, a.wall_stress);
  a.moments = internal_moments(s, g);
  a.particle_stress = measure::particle_stress(s, a.moments);
  a.fractions = fraction_stresses(s, a.moments);
  a.networks = force_networks(s, g);
  a.pdf = force_pdf(s, opt.pdf_bins, opt.pdf_x_max);
  a.skeleton = classify_skeleton(s, opt.skeleton);
  a.skeleton_stats = measure::skeleton_stats(s, a.skeleton, a.moments);
  a.category = micro_category(a.stress, opt.category);
  return a;
}

} // namespace erodem::measure
