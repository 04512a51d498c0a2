#include "measure/networks.hpp"
#include "core/error.hpp"
#include "measure/void_ratio.hpp"
#include <algorithm>
#include <cmath>
#include <gsl/gsl_histogram.h>
#include <limits>
#include <memory>

namespace erodem::measure {

namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
double ratio(double a, double b) {
  return b != 0.0 ? a / b : nan;
}
} // namespace

ForceNetworks force_networks(const State& s, const ContactGeometry& g) {
  ForceNetworks r;
  r.fn_mean = mean_normal_force(s);
  const double V = s.box.volume();
  std::array<std::int64_t, 3> n_strong_cat{0, 0, 0};
  for (std::size_t k = 0; k < g.size(); ++k) {
    const int c = static_cast<int>(g.category[k]);
    if (c >= 3)
      continue; // particle-particle contacts only
    const Mat3 sk = contact_stress(g, k, V);
    if (s.contacts[k].fn > r.fn_mean) { // METHODS 4 (Radjai): strong when f_n > <f_n>
      ++r.n_strong;
      ++n_strong_cat[c];
      r.sigma_strong += sk;
    } else {
      ++r.n_weak;
      r.sigma_weak += sk;
    }
  }
  const Mat3 in = r.sigma_strong + r.sigma_weak;
  const double p = mean_stress(in), q = deviator_stress(in);
  r.p_share_strong = ratio(mean_stress(r.sigma_strong), p);
  r.p_share_weak = ratio(mean_stress(r.sigma_weak), p);
  r.q_share_strong = ratio(deviator_stress(r.sigma_strong), q);
  r.q_share_weak = ratio(deviator_stress(r.sigma_weak), q);
  r.weak_percent = ratio(100.0 * double(r.n_weak), double(r.n_strong + r.n_weak));
  for (int c = 0; c < 3; ++c)
    r.strong_fraction[c] = ratio(double(n_strong_cat[c]), double(r.n_strong));
  return r;
}

ForcePdf force_pdf(const State& s, int n_bins, double x_max) {
  if (n_bins < 1 || !(x_max > 0.0))
    throw UsageError("force pdf: need n_bins >= 1 and x_max > 0");
  ForcePdf r;
  const double fm = mean_normal_force(s);
  std::unique_ptr<gsl_histogram, void (*)(gsl_histogram*)> h(
      gsl_histogram_alloc(static_cast<std::size_t>(n_bins)), &gsl_histogram_free);
  gsl_histogram_set_ranges_uniform(h.get(), 0.0, x_max);
  for (const Contact& c : s.contacts) {
    if (c.b < 0)
      continue;
    ++r.n;
    const double x = fm > 0.0 ? c.fn / fm : 0.0;
    r.x_max_observed = std::max(r.x_max_observed, x);
    if (x >= x_max)
      ++r.overflow; // gsl ignores values outside [0, x_max)
    else
      gsl_histogram_increment(h.get(), x);
  }
  const double width = x_max / n_bins;
  r.edges.resize(n_bins + 1);
  r.pdf.resize(n_bins);
  for (int i = 0; i <= n_bins; ++i)
    r.edges[i] = h->range[i];
  for (int i = 0; i < n_bins; ++i)
    r.pdf[i] = r.n > 0 ? gsl_histogram_get(h.get(), i) / (double(r.n) * width) : 0.0;
  return r;
}

SkeletonStats skeleton_stats(const State& s, const SkeletonClass& k, const InternalMoments& im) {
  SkeletonStats r;
  double m_total = 0.0, m_loose_f = 0.0, m_loose_c = 0.0, m_float_f = 0.0, m_skel = 0.0;
  const double rho = s.material.density;
  for (std::size_t p = 0; p < s.size(); ++p) {
    const double m = rho * sphere_volume(s.radius[p]);
    m_total += m;
    const bool f = s.fraction[p] == fine;
    if (k.in_skeleton[p]) {
      m_skel += m;
      ++r.n_skeleton;
    } else {
      (f ? m_loose_f : m_loose_c) += m;
      ++r.n_loose;
    }
    if (k.floating[p]) {
      ++r.n_floating;
      if (f)
        m_float_f += m;
    }
  }
  r.loose_fines_percent = ratio(100.0 * m_loose_f, m_total);
  r.loose_coarse_percent = ratio(100.0 * m_loose_c, m_total);
  r.floating_fines_percent = ratio(100.0 * m_float_f, m_total);
  r.skeleton_percent = ratio(100.0 * m_skel, m_total);
  r.sigma_skeleton = partial_stress(s, im, k.in_skeleton);
  r.sigma_loose = partial_stress(s, im, k.loose);
  return r;
}

const char* micro_category_name(int category) {
  switch (category) {
  case 1:
    return "fines floating";
  case 2:
    return "fines reinforcing, C-C dominant";
  case 3:
    return "fines reinforcing, C-F dominant";
  case 4:
    return "fines matrix with coarse inclusions";
  default:
    return "undefined";
  }
}

MicroCategory micro_category(const HomogenisedStress& h, const MicroCategoryOptions& opt) {
  MicroCategory r;
  const Mat3* part[3] = {&h.cc, &h.cf, &h.ff};
  const Mat3 in = h.interior();
  const double p = mean_stress(in), q = deviator_stress(in);
  for (int c = 0; c < 3; ++c) {
    r.q_share[c] = ratio(deviator_stress(*part[c]), q);
    r.p_share[c] = ratio(mean_stress(*part[c]), p);
  }
  const bool use_q = std::abs(q) >= opt.isotropic_q_over_p * std::abs(p) && q != 0.0;
  r.basis.assign(1, use_q ? 'q' : 'p');
  r.share = use_q ? r.q_share : r.p_share;
  const auto& sh = r.share;
  if (!(std::isfinite(sh[0]) && std::isfinite(sh[1]) && std::isfinite(sh[2]))) {
    r.category = 0; // no stress at all
  } else if (sh[2] >= sh[0] && sh[2] >= sh[1]) {
    r.category = 4;
  } else if (sh[1] >= sh[0]) {
    r.category = 3;
  } else if (sh[1] + sh[2] < opt.fines_floating_share) {
    r.category = 1;
  } else {
    r.category = 2;
  }
  r.name = micro_category_name(r.category);
  return r;
}

} // namespace erodem::measure
