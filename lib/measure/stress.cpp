#include "measure/stress.hpp"
#include "measure/void_ratio.hpp"
#include <algorithm>
#include <cmath>
#include <limits>

namespace erodem::measure {

HomogenisedStress homogenised_stress(const State& s, const ContactGeometry& g) {
  const double V = s.box.volume();
  HomogenisedStress h;
  Mat3* part[n_categories] = {&h.cc, &h.cf, &h.ff, &h.wall};
  for (std::size_t k = 0; k < g.size(); ++k)
    // METHODS 4: sigma_ij = (1/V) sum_k f_i^k l_j^k, compression positive
    part[static_cast<int>(g.category[k])]->noalias() -= g.force[k] * g.branch[k].transpose();
  for (Mat3* m : part)
    *m /= V;
  h.total = h.cc + h.cf + h.ff + h.wall;
  return h;
}

double homogenised_vs_wall_mismatch(const Mat3& sigma, const Vec3& wall_stress) {
  const double pw = mean_stress(wall_stress);
  if (pw == 0.0)
    return std::numeric_limits<double>::quiet_NaN();
  double mis = 0.0;
  for (int i = 0; i < 3; ++i)
    mis = std::max(mis, std::abs(sigma(i, i) - wall_stress[i]));
  return mis / std::abs(pw);
}

InternalMoments internal_moments(const State& s, const ContactGeometry& g) {
  InternalMoments im;
  im.M.assign(s.size(), Mat3::Zero());
  im.m.assign(s.size(), 0.0);
  for (std::size_t k = 0; k < g.size(); ++k) {
    const Contact& c = s.contacts[k];
    const Vec3& f = g.force[k]; // on a; -f on b
    // METHODS 4: M^p_ij = sum_k f_i^k r_j^k, r = centre -> contact point (compression positive)
    im.M[c.a].noalias() -= f * (g.point[k] - s.pos[c.a]).transpose();
    if (c.b >= 0)
      im.M[c.b].noalias() += f * (g.point[k] - s.pos[c.b]).transpose();
  }
  for (std::size_t p = 0; p < s.size(); ++p)
    im.m[p] = im.M[p].trace(); // m^p = tr(M^p)
  return im;
}

std::vector<Mat3> particle_stress(const State& s, const InternalMoments& im) {
  std::vector<Mat3> out(s.size());
  for (std::size_t p = 0; p < s.size(); ++p)
    out[p] = im.M[p] / sphere_volume(s.radius[p]);
  return out;
}

Mat3 partial_stress(const State& s, const InternalMoments& im,
                    const std::vector<std::uint8_t>& mask) {
  Mat3 sum = Mat3::Zero();
  for (std::size_t p = 0; p < s.size(); ++p)
    if (mask[p])
      sum += im.M[p];
  return sum / s.box.volume();
}

FractionStress fraction_stresses(const State& s, const InternalMoments& im) {
  const double V = s.box.volume();
  Mat3 sum_F = Mat3::Zero(), sum_C = Mat3::Zero();
  double vs_F = 0.0, vs_C = 0.0;
  for (std::size_t p = 0; p < s.size(); ++p) {
    const double v = sphere_volume(s.radius[p]);
    if (s.fraction[p] == fine) {
      sum_F += im.M[p];
      vs_F += v;
    } else {
      sum_C += im.M[p];
      vs_C += v;
    }
  }
  FractionStress r;
  r.phi_F = vs_F / V;
  r.phi_C = vs_C / V;
  // METHODS 4: intrinsic sigma^X = (1/V_s^X) sum M^p, partial hat sigma^X = (1/V) sum M^p
  if (vs_F > 0.0)
    r.intrinsic_F = sum_F / vs_F;
  if (vs_C > 0.0)
    r.intrinsic_C = sum_C / vs_C;
  r.partial_F = sum_F / V;
  r.partial_C = sum_C / V;
  const double p = mean_stress(Mat3(r.partial_F + r.partial_C));
  r.alpha = p != 0.0 ? mean_stress(r.partial_F) / p : std::numeric_limits<double>::quiet_NaN();
  return r;
}

} // namespace erodem::measure
