#include "sample/generate.hpp"
#include "core/error.hpp"
#include "core/rng.hpp"
#include "core/solid_mass.hpp"
#include "core/spatial_order.hpp"
#include "core/sphere.hpp"
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

namespace erodem::sample {
void draw_diameters(const Psd& psd, const GenerateOptions& opt, double rho,
                    std::vector<double>& diameter, std::vector<std::uint8_t>& fraction,
                    GenerateReport& rep) {
  const Sizing& sz = opt.sizing;
  int given =
      int(sz.n_coarse.has_value()) + int(sz.n_total.has_value()) + int(sz.l_over_dmax.has_value());
  if (given != 1)
    throw UsageError(
        "sample size: give exactly one of the coarse count, the total count and L/D_max");
  const double fc = psd.fine_content();
  rep.fc_target = fc;
  const bool hasC = psd.has(coarse), hasF = psd.has(fine);
  const double mC = hasC ? psd.mean_mass(coarse, rho) : 0, mF = hasF ? psd.mean_mass(fine, rho) : 0;

  // Sizing -> either a coarse count (fines follow from fc) or, without coarse, a fine mass.
  std::int64_t n_c = 0;
  double fine_mass_target = 0;
  if (sz.n_coarse) {
    if (*sz.n_coarse <= 0)
      throw UsageError("coarse count " + std::to_string(*sz.n_coarse) + ": must be > 0");
    if (!hasC)
      throw UsageError(
          "coarse count: fc = 1 leaves no coarse particles; size by the total count or L/D_max");
    n_c = *sz.n_coarse;
  } else if (sz.n_total) {
    if (*sz.n_total <= 0)
      throw UsageError("total count " + std::to_string(*sz.n_total) + ": must be > 0");
    if (hasC) {
      // expected N_f/N_c = (fc/(1-fc)) * mean coarse mass / mean fine mass
      double ratio = hasF ? fc / (1 - fc) * mC / mF : 0.0;
      n_c = std::max<std::int64_t>(1, std::llround(double(*sz.n_total) / (1 + ratio)));
    } else {
      fine_mass_target = double(*sz.n_total) * mF;
    }
  } else {
    double l = *sz.l_over_dmax;
    if (!(l > 0) || !std::isfinite(l))
      throw UsageError("L/D_max: must be > 0");
    if (!(sz.porosity > 0 && sz.porosity < 1))
      throw UsageError("assumed porosity: must be in (0, 1)");
    double edge = l * psd.d_max();
    double solid = (1 - sz.porosity) * edge * edge * edge;
    if (hasC)
      n_c = std::max<std::int64_t>(1, std::llround((1 - fc) * solid * rho / mC));
    else
      fine_mass_target = solid * rho;
  }
  if (n_c > max_particles)
    throw UsageError("sample too large: " + std::to_string(n_c) +
                     " coarse particles, above the limit of " + std::to_string(max_particles) +
                     " of one erodem run");

  Rng rng(opt.seed);
  diameter.clear();
  fraction.clear();
  double mass_c = 0, mass_f = 0;
  for (std::int64_t i = 0; i < n_c; ++i) {
    double d = psd.draw(coarse, rng);
    diameter.push_back(d);
    fraction.push_back(coarse);
    mass_c += sphere_mass(0.5 * d, rho);
  }
  if (hasF) {
    if (hasC)
      fine_mass_target = fc / (1 - fc) * mass_c;
    // add fines while it brings the fine mass closer to the target: |m_F - target| <= m_last/2
    const double est = fine_mass_target / mF;
    // refused before any particle is drawn (a 50M-particle request used to run 6 minutes
    // and 9.4 GB before failing in the placement)
    if (double(n_c) + est > double(max_particles))
      throw UsageError("sample too large: about " +
                       std::to_string(std::llround(double(n_c) + est)) + " particles (" +
                       std::to_string(n_c) + " coarse, about " + std::to_string(std::llround(est)) +
                       " fines), above the limit of " + std::to_string(max_particles) +
                       " of one erodem run");
    while (true) {
      double d = psd.draw(fine, rng);
      double m = sphere_mass(0.5 * d, rho);
      if (mass_f + 0.5 * m > fine_mass_target)
        break;
      diameter.push_back(d);
      fraction.push_back(fine);
      mass_f += m;
    }
    if (mass_f == 0 && !hasC)
      throw UsageError("the requested size holds no particle");
  }
  if (diameter.empty())
    throw UsageError("the requested size holds no particle");
  // largest first (placement order)
  std::vector<std::size_t> order(diameter.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](auto a, auto b) { return diameter[a] > diameter[b]; });
  std::vector<double> d2(order.size());
  std::vector<std::uint8_t> f2(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    d2[i] = diameter[order[i]];
    f2[i] = fraction[order[i]];
  }
  diameter.swap(d2);
  fraction.swap(f2);
  rep.n_coarse = n_c;
  rep.n_fine = static_cast<std::int64_t>(diameter.size()) - n_c;
  rep.fc_actual = mass_f / (mass_f + mass_c);
}

OverlapGrid::OverlapGrid(const Vec3& lo, const Vec3& hi, double r_min, double r_max) : lo_(lo) {
  // levels with largest radius r_max, r_max/2, ... down to r_min
  double r = r_max;
  do {
    Level L;
    L.r_max = r;
    L.cell = 2 * r;
    for (int k = 0; k < 3; ++k)
      L.n[k] = std::max<std::int64_t>(1, std::int64_t(std::ceil((hi[k] - lo[k]) / L.cell)));
    if (double(L.n[0]) * L.n[1] * L.n[2] > 4e8)
      throw UsageError("box too large for the overlap grid");
    L.cells.resize(std::size_t(L.n[0] * L.n[1] * L.n[2]));
    levels_.push_back(std::move(L));
    r *= 0.5;
  } while (r >= r_min && levels_.size() < 12);
}

int OverlapGrid::level_of(double r) const {
  int l = 0;
  while (l + 1 < int(levels_.size()) && r <= levels_[l + 1].r_max)
    ++l;
  return l;
}

bool OverlapGrid::overlaps(const Vec3& c, double r) const {
  for (const Level& L : levels_) {
    const double reach = r + L.r_max;
    std::array<std::int64_t, 3> a, b;
    for (int k = 0; k < 3; ++k) {
      a[k] = std::clamp<std::int64_t>(std::int64_t(std::floor((c[k] - reach - lo_[k]) / L.cell)), 0,
                                      L.n[k] - 1);
      b[k] = std::clamp<std::int64_t>(std::int64_t(std::floor((c[k] + reach - lo_[k]) / L.cell)), 0,
                                      L.n[k] - 1);
    }
    for (auto i = a[0]; i <= b[0]; ++i)
      for (auto j = a[1]; j <= b[1]; ++j)
        for (auto k = a[2]; k <= b[2]; ++k)
          for (std::uint32_t q : L.cells[std::size_t((i * L.n[1] + j) * L.n[2] + k)]) {
            double s = r + r_[q];
            if ((c_[q] - c).squaredNorm() < s * s)
              return true;
          }
  }
  return false;
}

void OverlapGrid::insert(const Vec3& c, double r) {
  Level& L = levels_[std::size_t(level_of(r))];
  std::array<std::int64_t, 3> g;
  for (int k = 0; k < 3; ++k)
    g[k] =
        std::clamp<std::int64_t>(std::int64_t(std::floor((c[k] - lo_[k]) / L.cell)), 0, L.n[k] - 1);
  L.cells[std::size_t((g[0] * L.n[1] + g[1]) * L.n[2] + g[2])].push_back(std::uint32_t(c_.size()));
  c_.push_back(c);
  r_.push_back(r);
}

State generate_cloud(const Psd& psd, const GenerateOptions& opt, GenerateReport& rep) {
  if (!(opt.initial_porosity > 0 && opt.initial_porosity < 1))
    throw UsageError("initial porosity: must be in (0, 1)");
  if (!(opt.radius_factor > 0 && opt.radius_factor <= 1))
    throw UsageError("radius factor: must be in (0, 1]");
  const double rho = opt.material.density;
  std::vector<double> d;
  std::vector<std::uint8_t> fr;
  draw_diameters(psd, opt, rho, d, fr, rep);
  double vs = 0;
  for (double x : d)
    vs += sphere_volume(0.5 * x);
  rep.solid_volume = vs;
  rep.d_max = d.front();
  const double edge = std::cbrt(vs / (1 - opt.initial_porosity));
  rep.box_edge = edge;
  rep.expected_edge = std::cbrt(vs / (1 - opt.sizing.porosity));
  rep.expected_l_over_dmax = rep.expected_edge / rep.d_max;
  const double rmax = 0.5 * d.front() * opt.radius_factor;
  if (edge < 2 * rmax * 1.01)
    throw UsageError("the box (edge " + std::to_string(edge) +
                     " m) is smaller than the largest particle: sample too small");

  State s;
  s.resize(d.size());
  s.material = opt.material;
  s.box.lo = Vec3::Zero();
  s.box.hi = Vec3::Constant(edge);
  s.box.reference_size = s.box.size();
  OverlapGrid grid(s.box.lo, s.box.hi, 0.5 * d.back() * opt.radius_factor, rmax);
  Rng rng(opt.seed ^ 0x9e3779b97f4a7c15ULL);
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double r = 0.5 * d[i] * opt.radius_factor;
    bool placed = false;
    for (int t = 0; t < opt.max_attempts && !placed; ++t) {
      Vec3 c(rng.uniform(r, edge - r), rng.uniform(r, edge - r), rng.uniform(r, edge - r));
      if (!grid.overlaps(c, r)) {
        grid.insert(c, r);
        s.pos[i] = c;
        placed = true;
      }
    }
    if (!placed)
      throw UsageError("could not place particle " + std::to_string(i) + " (d = " +
                       std::to_string(d[i]) + " m) after " + std::to_string(opt.max_attempts) +
                       " trials: raise the initial porosity or lower the radius factor");
    s.id[i] = static_cast<std::int64_t>(i);
    s.radius[i] = r;
    s.fraction[i] = fr[i];
  }
  double mass = 0;
  for (double x : d)
    mass += sphere_mass(0.5 * x, rho);
  s.original_solid_mass = mass;
  spatial_order(s, true); // core/spatial_order.hpp
  return s;
}

State read_text_packing(const std::string& path, double fine_below, const Material& m) {
  std::ifstream in(path);
  if (!in)
    throw IoError(path + ": cannot open");
  State s;
  s.material = m;
  std::string line;
  int ln = 0;
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  while (std::getline(in, line)) {
    ++ln;
    auto h = line.find('#');
    if (h != std::string::npos)
      line.resize(h);
    std::istringstream ss(line);
    double x, y, z, r;
    if (!(ss >> x))
      continue;
    if (!(ss >> y >> z >> r))
      throw InputError(path + ": line " + std::to_string(ln) + ": expected 'x y z r'");
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !(r > 0) ||
        !std::isfinite(r))
      throw InputError(path + ": line " + std::to_string(ln) + ": non-finite value or radius <= 0");
    std::size_t i = s.size();
    s.resize(i + 1);
    s.id[i] = std::int64_t(i);
    s.pos[i] = Vec3(x, y, z);
    s.radius[i] = r;
    s.fraction[i] = 2 * r < fine_below ? fine : coarse;
    lo = lo.cwiseMin(s.pos[i] - Vec3::Constant(r));
    hi = hi.cwiseMax(s.pos[i] + Vec3::Constant(r));
  }
  if (s.size() == 0)
    throw InputError(path + ": no particles");
  s.box.lo = lo;
  s.box.hi = hi;
  s.box.reference_size = hi - lo;
  s.original_solid_mass = solid_mass(s);
  return s;
}

} // namespace erodem::sample
