// Unit tests of lib/sample: PSD sampling, fine content, sizing, non-overlap.
#include "core/error.hpp"
#include "sample/generate.hpp"
#include "sample/psd.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

using namespace erodem;
using namespace erodem::sample;

namespace {
double mass(double d) {
  return 2600 * std::numbers::pi / 6 * d * d * d;
}
} // namespace

TEST_CASE("fine content within one fine particle's mass of the target", "[sample]") {
  for (double fc : {0.05, 0.1, 0.2, 0.3, 0.5, 0.8}) {
    Psd psd = binary_psd(fc, 3, 1e-3, 2, 2);
    GenerateOptions o;
    o.sizing.n_coarse = 50;
    std::vector<double> d;
    std::vector<std::uint8_t> f;
    GenerateReport rep;
    draw_diameters(psd, o, 2600, d, f, rep);
    double mc = 0, mf = 0;
    for (std::size_t i = 0; i < d.size(); ++i)
      (f[i] == fine ? mf : mc) += mass(d[i]);
    const double target = fc / (1 - fc) * mc; // fine mass that gives fc exactly
    INFO("fc = " << fc);
    CHECK(std::abs(mf - target) <= mass(2e-3)); // the largest fine particle's mass
    CHECK(rep.n_coarse == 50);
  }
}

TEST_CASE("diameters follow the uniform-by-mass law (Kolmogorov-Smirnov)", "[sample]") {
  // number CDF of d^-3 on [a,b]: F(d) = (a^-2 - d^-2)/(a^-2 - b^-2)
  Psd psd = binary_psd(0.3, 3, 1e-3, 2, 2);
  Rng rng(11);
  const int n = 20000;
  for (Fraction fr : {fine, coarse}) {
    const double a = fr == fine ? 1e-3 : 6e-3, b = 2 * a;
    std::vector<double> d(n);
    for (auto& x : d)
      x = psd.draw(fr, rng);
    std::sort(d.begin(), d.end());
    double dks = 0;
    for (int i = 0; i < n; ++i) {
      double F = (1 / (a * a) - 1 / (d[i] * d[i])) / (1 / (a * a) - 1 / (b * b));
      dks = std::max({dks, std::abs(F - double(i) / n), std::abs(F - double(i + 1) / n)});
    }
    // 99.9 % critical value of the KS statistic: 1.95/sqrt(n)
    CHECK(dks < 1.95 / std::sqrt(double(n)));
    CHECK(d.front() >= a);
    CHECK(d.back() <= b);
  }
}

TEST_CASE("mass passing of a drawn table sample matches the table", "[sample]") {
  // GG-like table: (mm, %) — compare the mass-weighted CDF of drawn particles at the points
  std::vector<double> dm = {0.7e-3, 2e-3, 4e-3, 4.86e-3, 10e-3}, p = {0, 20, 20, 60, 100};
  Psd psd = table_psd(dm, p, 2e-3);
  CHECK(psd.fine_content() == Approx(0.2));
  CHECK(psd.quantile(60) / psd.quantile(10) == Approx(3.6).epsilon(0.01));
  GenerateOptions o;
  o.sizing.n_coarse = 3000;
  std::vector<double> d;
  std::vector<std::uint8_t> f;
  GenerateReport rep;
  draw_diameters(psd, o, 2600, d, f, rep);
  double total = 0;
  for (double x : d)
    total += mass(x);
  for (std::size_t k = 1; k + 1 < dm.size(); ++k) {
    double below = 0;
    for (double x : d)
      if (x <= dm[k])
        below += mass(x);
    INFO("point " << dm[k]);
    CHECK(100 * below / total == Approx(p[k]).margin(1.5)); // sampling error of 3000 coarse
  }
}

TEST_CASE("fc = 0 and fc = 1 are legal", "[sample]") {
  GenerateOptions o;
  o.sizing.n_total = 300;
  GenerateReport rep;
  State s0 = generate_cloud(binary_psd(0.0, 3, 1e-3, 2, 2), o, rep);
  CHECK(rep.n_fine == 0);
  CHECK(std::count(s0.fraction.begin(), s0.fraction.end(), fine) == 0);
  State s1 = generate_cloud(binary_psd(1.0, 3, 1e-3, 2, 2), o, rep);
  CHECK(rep.n_coarse == 0);
  CHECK(s1.size() == Approx(300).epsilon(0.1));
  CHECK(std::count(s1.fraction.begin(), s1.fraction.end(), coarse) == 0);
  o.sizing = Sizing{};
  o.sizing.n_coarse = 10;
  CHECK_THROWS_AS(generate_cloud(binary_psd(1.0, 3, 1e-3, 2, 2), o, rep), UsageError);
}

TEST_CASE("no overlaps and inside the box, for gap ratios 2 to 6", "[sample]") {
  for (double gr : {2.0, 3.0, 4.0, 6.0}) {
    GenerateOptions o;
    o.sizing.n_coarse = 8;
    o.seed = 5;
    GenerateReport rep;
    State s = generate_cloud(binary_psd(0.2, gr, 1e-3, 2, 2), o, rep);
    INFO("Gr = " << gr << ", N = " << s.size());
    const double dmin_c = gr * 2e-3;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.fraction[i] == coarse)
        CHECK(2 * s.radius[i] / o.radius_factor >= dmin_c * (1 - 1e-12));
    std::size_t bad = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      for (int k = 0; k < 3; ++k)
        bad += s.pos[i][k] - s.radius[i] < s.box.lo[k] || s.pos[i][k] + s.radius[i] > s.box.hi[k];
      for (std::size_t j = i + 1; j < s.size(); ++j)
        bad += (s.pos[i] - s.pos[j]).norm() < s.radius[i] + s.radius[j];
    }
    CHECK(bad == 0);
  }
}

TEST_CASE("sizing by L/D_max gives the expected edge", "[sample]") {
  GenerateOptions o;
  o.sizing.l_over_dmax = 5;
  o.sizing.porosity = 0.35;
  GenerateReport rep;
  generate_cloud(binary_psd(0.2, 3, 1e-3, 2, 2), o, rep);
  // realised L/D_max differs from 5 by the sampling of the coarse mass and the largest drawn D
  CHECK(rep.expected_edge / 12e-3 == Approx(5).epsilon(0.1));
}

TEST_CASE("bad PSD parameters are usage errors", "[sample]") {
  CHECK_THROWS_AS(binary_psd(-0.1, 3, 1e-3, 2, 2), UsageError);
  CHECK_THROWS_AS(binary_psd(1.1, 3, 1e-3, 2, 2), UsageError);
  CHECK_THROWS_AS(binary_psd(0.3, 0.5, 1e-3, 2, 2), UsageError);
  // the library names quantities, not the tools' options (tools/generate.cpp maps them)
  using Catch::Matchers::StartsWith;
  CHECK_THROWS_WITH(binary_psd(1.1, 3, 1e-3, 2, 2), StartsWith("fine content 1.1"));
  CHECK_THROWS_WITH(binary_psd(0.3, 0.5, 1e-3, 2, 2), StartsWith("gap ratio 0.5"));
  CHECK_THROWS_WITH(binary_psd(0.3, 3, 0, 2, 2), StartsWith("smallest fine diameter:"));
  CHECK_THROWS_WITH(binary_psd(0.3, 3, 1e-3, 0.5, 2), StartsWith("fine width ratio:"));
  CHECK_THROWS_WITH(binary_psd(0.3, 3, 1e-3, 2, 0.5), StartsWith("coarse width ratio:"));
  GenerateOptions go;
  GenerateReport rep;
  CHECK_THROWS_WITH(generate_cloud(binary_psd(0.3, 3, 1e-3, 2, 2), go, rep),
                    StartsWith("sample size: give exactly one of"));
  go.sizing.n_total = 0;
  CHECK_THROWS_WITH(generate_cloud(binary_psd(0.3, 3, 1e-3, 2, 2), go, rep),
                    StartsWith("total count 0: must be > 0"));
  go.radius_factor = 2;
  CHECK_THROWS_WITH(generate_cloud(binary_psd(0.3, 3, 1e-3, 2, 2), go, rep),
                    StartsWith("radius factor: must be in (0, 1]"));
  CHECK_THROWS_AS(table_psd({1e-3, 2e-3}, {0, 50}, 1e-3), InputError);
  CHECK_THROWS_AS(table_psd({2e-3, 1e-3}, {0, 100}, 1e-3), InputError);
}
