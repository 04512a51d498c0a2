#include "measure/void_ratio.hpp"
#include <limits>

namespace erodem::measure {

VoidRatios void_ratios(const State& s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  VoidRatios r;
  r.V = s.box.volume();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double v = sphere_volume(s.radius[i]);
    if (s.fraction[i] == fine)
      r.V_s_fine += v;
    else
      r.V_s_coarse += v;
  }
  r.V_s = r.V_s_coarse + r.V_s_fine;
  const double rho = s.material.density;
  r.mass_coarse = rho * r.V_s_coarse;
  r.mass_fine = rho * r.V_s_fine;
  r.mass = r.mass_coarse + r.mass_fine;
  // METHODS 1.1: fc = m_F / (m_F + m_C)
  r.fc = r.mass > 0.0 ? r.mass_fine / r.mass : nan;
  // METHODS 3.4
  r.e = r.V_s > 0.0 ? (r.V - r.V_s) / r.V_s : nan;
  r.n = r.V > 0.0 ? (r.V - r.V_s) / r.V : nan;
  r.e_c = (r.fc < 1.0) ? (r.e + r.fc) / (1.0 - r.fc) : nan; // undefined at fc = 1 (and NaN fc)
  r.e_f = (r.fc > 0.0) ? r.e / r.fc : nan;                  // undefined at fc = 0
  return r;
}

} // namespace erodem::measure
