#include "measure/micro.hpp"
#include "core/error.hpp"
#include <cmath>
#include <limits>

namespace erodem::measure {

MicroAnalysis analyze_micro(const State& s, const MicroOptions& opt) {
  if (s.contacts.empty())
    throw InputError("the state has no contacts (a fresh sample?): nothing to analyse; "
                     "analyse a compacted, sheared or eroded state");
  if (!(s.box.volume() > 0.0))
    throw InputError("the box has no volume");
  MicroAnalysis a;
  const ContactGeometry g = contact_geometry(s); // checks the contacts
  a.voids = void_ratios(s);
  a.coordination = coordination(s);
  a.fabric = fabric(g);
  a.wall_stress = wall_stress(s);
  a.stress = homogenised_stress(s, g);
  const double pw = mean_stress(a.wall_stress);
  double mis = 0.0;
  for (int i = 0; i < 3; ++i)
    mis = std::max(mis, std::abs(a.stress.total(i, i) - a.wall_stress[i]));
  a.stress_mismatch = pw != 0.0 ? mis / std::abs(pw) : std::numeric_limits<double>::quiet_NaN();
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
