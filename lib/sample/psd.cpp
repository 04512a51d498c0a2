#include "sample/psd.hpp"
#include "core/error.hpp"
#include "core/sphere.hpp"
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace erodem::sample {
namespace {
// Moments of the number density n(d) ~ d^-3 on [a, b].
double mean_d3(double a, double b) { // E[d^3] under d^-3 on [a,b]
  return a == b ? a * a * a : (b - a) / (0.5 * (1.0 / (a * a) - 1.0 / (b * b)));
}
} // namespace

double inverse_cdf_inv_cube(double a, double b, double u) {
  if (a == b)
    return a;
  const double ia = 1.0 / (a * a), ib = 1.0 / (b * b);
  return 1.0 / std::sqrt(ia - u * (ia - ib));
}

double Psd::fine_content() const {
  double m = 0, f = 0;
  for (auto& s : segments) {
    m += s.mass_fraction;
    if (s.fraction == fine)
      f += s.mass_fraction;
  }
  return m > 0 ? f / m : 0.0;
}
double Psd::d_max() const {
  double d = 0;
  for (auto& s : segments)
    if (s.mass_fraction > 0)
      d = std::max(d, s.d_hi);
  return d;
}
double Psd::d_min() const {
  double d = INFINITY;
  for (auto& s : segments)
    if (s.mass_fraction > 0)
      d = std::min(d, s.d_lo);
  return d;
}
bool Psd::has(Fraction f) const {
  for (auto& s : segments)
    if (s.fraction == f && s.mass_fraction > 0)
      return true;
  return false;
}
double Psd::passing(double d) const {
  double p = 0;
  for (auto& s : segments) {
    if (d >= s.d_hi)
      p += s.mass_fraction;
    else if (d > s.d_lo)
      p += s.mass_fraction * (d - s.d_lo) / (s.d_hi - s.d_lo);
  }
  return 100.0 * p;
}
double Psd::quantile(double percent) const {
  double target = percent / 100.0, p = 0;
  for (auto& s : segments) {
    if (s.mass_fraction <= 0)
      continue;
    if (p + s.mass_fraction >= target)
      return s.d_lo + (s.d_hi - s.d_lo) * std::clamp((target - p) / s.mass_fraction, 0.0, 1.0);
    p += s.mass_fraction;
  }
  return d_max();
}
double Psd::mean_mass(Fraction f, double rho) const {
  // particles per unit mass summed over the fraction's segments
  double count = 0, mass = 0;
  for (auto& s : segments) {
    if (s.fraction != f || s.mass_fraction <= 0)
      continue;
    // mean particle mass rho pi/6 E[d^3]: a unit-diameter sphere's mass times E[d^3]
    double m1 = sphere_mass(0.5, rho) * mean_d3(s.d_lo, s.d_hi);
    count += s.mass_fraction / m1;
    mass += s.mass_fraction;
  }
  return count > 0 ? mass / count : 0.0;
}
double Psd::draw(Fraction f, Rng& rng) const {
  // segment by number share (mass share / mean particle mass), then inverse CDF
  std::vector<const PsdSegment*> seg;
  std::vector<double> share;
  for (auto& s : segments)
    if (s.fraction == f && s.mass_fraction > 0) {
      seg.push_back(&s);
      share.push_back(s.mass_fraction / mean_d3(s.d_lo, s.d_hi));
    }
  if (seg.empty())
    throw Error(Exit::internal, "PSD has no segment of the requested fraction");
  const PsdSegment* pick = seg[rng.discrete(share)];
  return inverse_cdf_inv_cube(pick->d_lo, pick->d_hi, rng.uniform());
}

Psd binary_psd(double fc, double gr, double dmin, double fw, double cw) {
  if (!(fc >= 0 && fc <= 1))
    throw UsageError("fine content " + std::to_string(fc) + ": must be in [0, 1]");
  if (!(gr >= 1))
    throw UsageError("gap ratio " + std::to_string(gr) + ": must be >= 1 (D_min/d_max)");
  if (!(dmin > 0) || !std::isfinite(dmin))
    throw UsageError("smallest fine diameter: must be > 0");
  if (!(fw >= 1))
    throw UsageError("fine width ratio: must be >= 1 (d_max/d_min)");
  if (!(cw >= 1))
    throw UsageError("coarse width ratio: must be >= 1 (D_max/D_min)");
  Psd p;
  const double dmaxf = dmin * fw;
  p.fine_below = dmaxf * (1 + 1e-12);
  p.segments.push_back({dmin, dmaxf, fc, fine});
  p.segments.push_back({gr * dmaxf, gr * dmaxf * cw, 1 - fc, coarse});
  return p;
}

Psd table_psd(const std::vector<double>& d, const std::vector<double>& pass, double fine_below) {
  if (d.size() != pass.size() || d.size() < 2)
    throw InputError("PSD table: needs at least two (diameter, passing) points");
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!(d[i] > 0) || !std::isfinite(d[i]))
      throw InputError("PSD table: point " + std::to_string(i + 1) + ": diameter must be > 0");
    if (i && !(d[i] > d[i - 1]))
      throw InputError("PSD table: point " + std::to_string(i + 1) +
                       ": diameters must increase strictly");
    if (i && pass[i] < pass[i - 1])
      throw InputError("PSD table: point " + std::to_string(i + 1) +
                       ": percent passing must not decrease");
  }
  if (std::abs(pass.front()) > 1e-9 || std::abs(pass.back() - 100) > 1e-9)
    throw InputError("PSD table: percent passing must start at 0 and end at 100");
  Psd p;
  p.fine_below = fine_below;
  for (std::size_t i = 0; i + 1 < d.size(); ++i) {
    double a = d[i], b = d[i + 1], m = (pass[i + 1] - pass[i]) / 100.0;
    if (m <= 0)
      continue;
    if (a < fine_below && b > fine_below) { // split the straddling segment
      double mf = m * (fine_below - a) / (b - a);
      p.segments.push_back({a, fine_below, mf, fine});
      p.segments.push_back({fine_below, b, m - mf, coarse});
    } else {
      p.segments.push_back({a, b, m, b <= fine_below ? fine : coarse});
    }
  }
  return p;
}

Psd read_psd_table(const std::string& path, double fine_below) {
  std::ifstream in(path);
  if (!in)
    throw IoError(path + ": cannot open PSD table");
  std::vector<double> d, p;
  std::string line;
  int ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    auto h = line.find('#');
    if (h != std::string::npos)
      line.resize(h);
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    double a, b;
    if (!(ss >> a))
      continue;
    if (!(ss >> b))
      throw InputError(path + ": line " + std::to_string(ln) +
                       ": expected 'diameter_mm percent_passing'");
    d.push_back(a * 1e-3);
    p.push_back(b);
  }
  try {
    return table_psd(d, p, fine_below);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

} // namespace erodem::sample
