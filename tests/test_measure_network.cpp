// Fabric, force networks, f_n pdf, skeleton statistics, micro-structure
// categories and REV statistics (METHODS 4).
#include "core/error.hpp"
#include "core/rng.hpp"
#include "measure/fabric.hpp"
#include "measure/networks.hpp"
#include "measure/rev.hpp"
#include "measure/void_ratio.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace erodem;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {
constexpr double pi = 3.14159265358979323846;

measure::ContactGeometry directions(const std::vector<Vec3>& n, const std::vector<double>& len,
                                    const std::vector<measure::Category>& cat) {
  measure::ContactGeometry g;
  for (std::size_t k = 0; k < n.size(); ++k) {
    g.normal.push_back(n[k]);
    g.branch.push_back(len[k] * n[k]);
    g.point.push_back(Vec3::Zero());
    g.force.push_back(Vec3::Zero());
    g.category.push_back(cat[k]);
  }
  return g;
}

/// The chain of test_measure_basic: wall-0-1-2-3-wall carrying 3 N (coarse,
/// R = 0.1, spacing 0.2) and a fine side branch 1-4-5 carrying 0.5 N, fine 6 floating.
State chain() {
  State s;
  s.box.hi = Vec3(0.8, 1, 1);
  s.box.reference_size = s.box.hi;
  auto add = [&](Vec3 x, double r, Fraction f) {
    const std::size_t i = s.size();
    s.resize(i + 1);
    s.id[i] = std::int64_t(i);
    s.pos[i] = x;
    s.radius[i] = r;
    s.fraction[i] = f;
  };
  for (int i = 0; i < 4; ++i)
    add(Vec3(0.1 + 0.2 * i, 0.5, 0.5), 0.1, coarse);
  add(Vec3(0.3, 0.65, 0.5), 0.05, fine);
  add(Vec3(0.3, 0.75, 0.5), 0.05, fine);
  add(Vec3(0.6, 0.9, 0.9), 0.05, fine);
  auto touch = [&](std::int64_t a, std::int64_t b, double fn) {
    s.contacts.push_back(Contact{a, b, fn, Vec3::Zero()});
  };
  touch(0, wall_code(0), 3.0);
  touch(0, 1, 3.0);
  touch(1, 2, 3.0);
  touch(3, 2, 3.0);
  touch(3, wall_code(1), 3.0);
  touch(1, 4, 0.5);
  touch(5, 4, 0.5);
  return s;
}
} // namespace

TEST_CASE("fabric of contacts spread uniformly on a sphere is isotropic", "[measure]") {
  const int N = 20000;
  Rng rng(2024);
  std::vector<Vec3> n;
  std::vector<double> len;
  std::vector<measure::Category> cat;
  for (int k = 0; k < N; ++k) {
    const double z = rng.uniform(-1.0, 1.0), ph = rng.uniform(0.0, 2.0 * pi);
    const double r = std::sqrt(1.0 - z * z);
    n.emplace_back(r * std::cos(ph), r * std::sin(ph), z);
    len.push_back(rng.uniform(0.5, 1.5));
    cat.push_back(static_cast<measure::Category>(k % 3));
  }
  const auto f = measure::fabric(directions(n, len, cat));
  CHECK(f.total.n_contacts == N);
  CHECK(f.cc.n_contacts + f.cf.n_contacts + f.ff.n_contacts == N);
  const Mat3 diff = f.total.H - (f.cc.H + f.cf.H + f.ff.H);
  CHECK(diff.cwiseAbs().maxCoeff() <= 1e-12 * f.total.H.trace());
  // Sampling error: for N uniform directions (lengths uniform in [0.5, 1.5]) H_d is
  // about 1.1/sqrt(N) on average and stayed below 1.2/sqrt(N) over 300 seeds (an
  // independent numpy check); bound 3/sqrt(N).
  const double bound = 3.0 / std::sqrt(double(N));
  CHECK(f.H_d() < bound);
  CHECK(f.cc.anisotropy_own < std::sqrt(3.0) * bound);     // each category has N/3 contacts
  CHECK_THAT(f.total.H.trace(), WithinRel(1.0 * N, 0.01)); // mean length 1

  SECTION("an anisotropic set is detected") {
    // keep only the directions within 45 degrees of the x axis
    std::vector<Vec3> nx;
    std::vector<double> lx;
    std::vector<measure::Category> cx;
    for (int k = 0; k < N; ++k)
      if (std::abs(n[k].x()) > std::sqrt(0.5)) {
        nx.push_back(n[k]);
        lx.push_back(1.0);
        cx.push_back(measure::Category::cc);
      }
    const auto a = measure::fabric(directions(nx, lx, cx));
    // analytic: <n_x^2> over the caps |n_x| > c is (1 + c + c^2)/3, the others (1 - <n_x^2>)/2
    const double c = std::sqrt(0.5), nx2 = (1 + c + c * c) / 3.0, ny2 = (1 - nx2) / 2.0;
    CHECK_THAT(a.H_d(), WithinAbs(nx2 - ny2, bound));
    CHECK(a.H_d() > 10 * bound);
    CHECK(a.cf.n_contacts == 0);
    CHECK(std::isnan(a.cf.anisotropy_own));
  }
}

TEST_CASE("fabric of three orthogonal contacts (exact)", "[measure]") {
  using C = measure::Category;
  const auto f = measure::fabric(directions({Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)},
                                            {3.0, 2.0, 1.0}, {C::cc, C::cf, C::ff}));
  CHECK((f.total.principal - Vec3(3, 2, 1)).norm() < 1e-14);
  CHECK_THAT(f.H_d(), WithinRel(2.0 / 6.0, 1e-14));
  CHECK_THAT(f.cc.anisotropy_contribution, WithinRel(3.0 / 6.0, 1e-14));
  CHECK_THAT(f.cc.anisotropy_own, WithinRel(1.0, 1e-14));
  CHECK_THAT(f.cf.anisotropy_contribution, WithinRel(2.0 / 6.0, 1e-14));
  CHECK_THAT(f.ff.anisotropy_contribution, WithinRel(1.0 / 6.0, 1e-14));
}

TEST_CASE("strong/weak networks, force pdf and skeleton mass of a hand-built chain", "[measure]") {
  const State s = chain();
  const auto g = measure::contact_geometry(s);
  const auto nw = measure::force_networks(s, g);
  CHECK_THAT(nw.fn_mean, WithinRel(2.0, 1e-15));
  CHECK(nw.n_strong == 3);
  CHECK(nw.n_weak == 2);
  CHECK_THAT(nw.weak_percent, WithinRel(40.0, 1e-15));
  CHECK(nw.strong_fraction == std::array<double, 3>{1.0, 0.0, 0.0});
  // strong: 3 contacts x 3 N x 0.2 m along x; weak: 0.5 N x (0.15 + 0.1) m along y
  const double V = 0.8, sxx = 1.8 / V, syy = 0.125 / V;
  CHECK_THAT(nw.sigma_strong(0, 0), WithinRel(sxx, 1e-13));
  CHECK_THAT(nw.sigma_weak(1, 1), WithinRel(syy, 1e-13));
  CHECK_THAT(nw.p_share_strong, WithinRel(1.8 / 1.925, 1e-13));
  CHECK_THAT(nw.p_share_weak, WithinRel(0.125 / 1.925, 1e-13));
  CHECK_THAT(nw.q_share_strong, WithinRel(1.8 / (1.8 - 0.0625), 1e-13));
  CHECK_THAT(nw.q_share_weak, WithinRel(-0.0625 / (1.8 - 0.0625), 1e-12));

  // pdf of f_n/<f_n>: values 1.5 (x3) and 0.25 (x2) on 10 bins of width 0.4
  const auto pdf = measure::force_pdf(s, 10, 4.0);
  REQUIRE(pdf.pdf.size() == 10);
  REQUIRE(pdf.edges.size() == 11);
  CHECK(pdf.n == 5);
  CHECK(pdf.overflow == 0);
  CHECK_THAT(pdf.pdf[0], WithinRel(2.0 / (5 * 0.4), 1e-14));
  CHECK_THAT(pdf.pdf[3], WithinRel(3.0 / (5 * 0.4), 1e-14));
  double integral = 0.0;
  for (double v : pdf.pdf)
    integral += v * 0.4;
  CHECK_THAT(integral, WithinRel(1.0, 1e-14));
  CHECK(measure::force_pdf(s, 4, 1.0).overflow == 3);
  CHECK_THROWS_AS(measure::force_pdf(s, 0, 1.0), UsageError);

  // skeleton mass percentages (equal density): fines 3 x 0.05^3, coarse 4 x 0.1^3
  const auto sk = measure::classify_skeleton(s);
  const auto im = measure::internal_moments(s, g);
  const auto st = measure::skeleton_stats(s, sk, im);
  const double total = 4 * 1e-3 + 3 * 1.25e-4;
  CHECK_THAT(st.loose_fines_percent, WithinRel(100 * 3.75e-4 / total, 1e-13));
  CHECK(st.loose_coarse_percent == 0.0);
  CHECK_THAT(st.floating_fines_percent, WithinRel(100 * 1.25e-4 / total, 1e-13));
  CHECK_THAT(st.skeleton_percent, WithinRel(100 * 4e-3 / total, 1e-13));
  CHECK(st.n_skeleton == 4);
  CHECK(st.n_loose == 3);
  CHECK(st.n_floating == 1);
}

TEST_CASE("micro-structure categories from the category shares of q", "[measure]") {
  measure::HomogenisedStress h;
  auto set = [&](double cc, double cf, double ff) { // q of each part on axis 1, p = q / 3
    h.cc = Vec3(cc, 0, 0).asDiagonal();
    h.cf = Vec3(cf, 0, 0).asDiagonal();
    h.ff = Vec3(ff, 0, 0).asDiagonal();
  };
  set(0.95, 0.04, 0.01);
  auto c = measure::micro_category(h);
  CHECK(c.category == 1);
  CHECK(c.basis == "q");
  CHECK_THAT(c.share[0], WithinRel(0.95, 1e-14));
  set(0.7, 0.2, 0.1);
  CHECK(measure::micro_category(h).category == 2);
  set(0.3, 0.5, 0.2);
  CHECK(measure::micro_category(h).category == 3);
  set(0.1, 0.3, 0.6);
  c = measure::micro_category(h);
  CHECK(c.category == 4);
  CHECK(c.name == "fines matrix with coarse inclusions");
  // nearly isotropic: the p shares decide
  h.cc = Vec3(1.0, 1.0, 1.0).asDiagonal();
  h.cf = Vec3(0.5, 0.5, 0.5).asDiagonal();
  h.ff = Mat3::Zero();
  c = measure::micro_category(h);
  CHECK(c.basis == "p");
  CHECK_THAT(c.share[1], WithinRel(1.0 / 3.0, 1e-14));
  CHECK(c.category == 2);
  h = measure::HomogenisedStress{};
  CHECK(measure::micro_category(h).category == 0);
}

TEST_CASE("REV statistics: C_v, the study's relations, minimum L/D and refit", "[measure]") {
  CHECK_THAT(measure::coefficient_of_variation_percent({1.0, 2.0, 3.0}), WithinRel(50.0, 1e-14));
  CHECK(std::isnan(measure::coefficient_of_variation_percent({1.0})));
  const auto gr3 = measure::study_cv_gr3();
  CHECK_THAT(gr3.eval(8.0, 20.0, 3.0), WithinRel(21.8 - 16.0 - 3.92, 1e-14));
  CHECK_THAT(gr3.min_L_over_D(2.0, 20.0, 3.0), WithinRel((2.0 - 21.8 + 3.92) / -2.0, 1e-14));
  const auto all = measure::study_cv_all_gr();
  CHECK_THAT(all.eval(8.0, 20.0, 4.0), WithinRel(-16.88 - 3.0 + 5.64 + 17.96, 1e-13));
  // the relation at its own minimum L/D gives the admissible C_v back
  const double ld = all.min_L_over_D(1.5, 30.0, 3.0);
  CHECK_THAT(all.eval(ld, 30.0, 3.0), WithinRel(1.5, 1e-13));

  // points generated from the study's relation: the refit recovers it
  std::vector<measure::CvPoint> pts;
  for (double L : {5.0, 7.0, 9.0})
    for (double fc : {10.0, 20.0, 30.0})
      for (double Gr : {2.0, 3.0, 4.0})
        pts.push_back({L, fc, Gr, all.eval(L, fc, Gr)});
  const auto fit = measure::fit_cv_relation(pts, true);
  CHECK_THAT(fit.relation.c0, WithinRel(17.96, 1e-10));
  CHECK_THAT(fit.relation.c_LD, WithinRel(-2.11, 1e-10));
  CHECK_THAT(fit.relation.c_fc, WithinRel(-0.15, 1e-10));
  CHECK_THAT(fit.relation.c_Gr, WithinRel(1.41, 1e-10));
  CHECK(fit.chi2 < 1e-18);
  CHECK(fit.n_points == 27);
  // with noise of +-0.1 % the fit stays within a few standard errors
  Rng rng(7);
  for (auto& p : pts)
    p.cv_percent += rng.uniform(-0.1, 0.1);
  const auto noisy = measure::fit_cv_relation(pts, true);
  CHECK(std::abs(noisy.relation.c_LD + 2.11) < 5 * noisy.std_error[1]);
  CHECK(noisy.std_error[1] > 0.0);
  // one Gr only: refuse the 4-coefficient fit, accept the 3-coefficient one
  std::vector<measure::CvPoint> one;
  for (auto& p : pts)
    if (p.Gr == 3.0)
      one.push_back(p);
  CHECK_THROWS_AS(measure::fit_cv_relation(one, true), InputError);
  CHECK_THAT(measure::fit_cv_relation(one, false).relation.c_LD, WithinAbs(-2.11, 0.1));
  CHECK_THROWS_AS(measure::fit_cv_relation({pts[0], pts[1]}, false), InputError);
}

TEST_CASE("REV rows: replicate statistics, C_v choice, study minimum L/D", "[measure]") {
  std::vector<measure::Replicate> reps(3);
  const double por[3] = {0.38, 0.40, 0.42}, ncc[3] = {4.0, 4.0, 4.0}, qp[3] = {0.6, 0.7, 0.8};
  for (int i = 0; i < 3; ++i) {
    reps[i].porosity = por[i];
    reps[i].N_C_CC = ncc[i];
    reps[i].qp_max = qp[i];
    reps[i].L_over_D = 6.0 + 0.1 * (i - 1);
    reps[i].fc_percent = 20.0;
    reps[i].Gr = 3.0;
    reps[i].n_particles = 1000.0;
  }
  const auto st = measure::replicate_set_stats(reps);
  CHECK(st.n == 3);
  CHECK_THAT(st.porosity, WithinRel(0.40, 1e-14));
  CHECK_THAT(st.cv_porosity, WithinRel(100 * 0.02 / 0.40, 1e-12));
  CHECK(st.cv_N_C_CC == 0.0);
  CHECK_THAT(st.cv_qp_max, WithinRel(100 * 0.1 / 0.7, 1e-12));
  CHECK_THAT(st.particles_at(12.0), WithinRel(8000.0, 1e-12)); // (12/6)^3 x 1000
  CHECK(measure::cv_of(st, measure::CvQuantity::max) == st.cv_qp_max);
  CHECK(measure::cv_of(st, measure::CvQuantity::porosity) == st.cv_porosity);
  const auto row = measure::rev_row(st, measure::CvQuantity::qp_max, 2.0);
  CHECK(row.cv == st.cv_qp_max);
  CHECK_THAT(row.cv_study_gr3, WithinRel(-12.0 - 3.92 + 21.8, 1e-13));
  CHECK_THAT(row.min_L_over_D_study, WithinRel((2.0 - 21.8 + 3.92) / -2.0, 1e-13));
  CHECK_THAT(row.min_particles_study, WithinRel(1000.0 * std::pow(7.94 / 6.0, 3), 1e-12));
  // Gr = 4: the general relation
  auto st4 = st;
  st4.Gr = 4.0;
  CHECK_THAT(measure::rev_row(st4, measure::CvQuantity::max, 2.0).min_L_over_D_study,
             WithinRel((2.0 - 17.96 + 0.15 * 20.0 - 1.41 * 4.0) / -2.11, 1e-13));
  CHECK(!measure::spans_gap_ratios(measure::cv_points({row, row})));
  CHECK(measure::spans_gap_ratios(
      measure::cv_points({row, measure::rev_row(st4, measure::CvQuantity::max, 2.0)})));
}
