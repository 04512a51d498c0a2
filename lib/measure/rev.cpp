#include "measure/rev.hpp"
#include "core/error.hpp"
#include <cmath>
#include <gsl/gsl_multifit.h>
#include <limits>
#include <memory>

namespace erodem::measure {

namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
}

double coefficient_of_variation_percent(const std::vector<double>& v) {
  if (v.size() < 2)
    return nan;
  double mean = 0.0;
  for (double x : v)
    mean += x;
  mean /= double(v.size());
  double ss = 0.0;
  for (double x : v)
    ss += (x - mean) * (x - mean);
  const double sd = std::sqrt(ss / double(v.size() - 1));
  return mean != 0.0 ? 100.0 * sd / std::abs(mean) : nan; // METHODS 4: C_v = std/mean
}

namespace {
double mean_of(const std::vector<Replicate>& r, double Replicate::*m) {
  double s = 0.0;
  for (const auto& x : r)
    s += x.*m;
  return r.empty() ? nan : s / double(r.size());
}
double cv_of(const std::vector<Replicate>& r, double Replicate::*m) {
  std::vector<double> v;
  for (const auto& x : r)
    v.push_back(x.*m);
  return coefficient_of_variation_percent(v);
}
} // namespace

ReplicateSetStats replicate_set_stats(const std::vector<Replicate>& reps) {
  ReplicateSetStats r;
  r.n = static_cast<int>(reps.size());
  r.L_over_D = mean_of(reps, &Replicate::L_over_D);
  r.fc_percent = mean_of(reps, &Replicate::fc_percent);
  r.Gr = mean_of(reps, &Replicate::Gr);
  r.n_particles = mean_of(reps, &Replicate::n_particles);
  r.porosity = mean_of(reps, &Replicate::porosity);
  r.N_C_CC = mean_of(reps, &Replicate::N_C_CC);
  r.qp_max = mean_of(reps, &Replicate::qp_max);
  r.cv_porosity = cv_of(reps, &Replicate::porosity);
  r.cv_N_C_CC = cv_of(reps, &Replicate::N_C_CC);
  r.cv_qp_max = cv_of(reps, &Replicate::qp_max);
  return r;
}

double ReplicateSetStats::particles_at(double L_over_D_target) const {
  const double x = L_over_D_target / L_over_D;
  return n_particles * x * x * x;
}

double CvRelation::min_L_over_D(double cv_admissible, double fc_percent, double Gr) const {
  if (!(c_LD < 0.0))
    return nan;
  return (cv_admissible - c0 - c_fc * fc_percent - (c_Gr != 0.0 ? c_Gr * Gr : 0.0)) / c_LD;
}

double cv_of(const ReplicateSetStats& s, CvQuantity q) {
  switch (q) {
  case CvQuantity::porosity:
    return s.cv_porosity;
  case CvQuantity::N_C_CC:
    return s.cv_N_C_CC;
  case CvQuantity::qp_max:
    return s.cv_qp_max;
  default:
    break;
  }
  double m = nan; // the largest finite C_v
  for (double c : {s.cv_porosity, s.cv_N_C_CC, s.cv_qp_max})
    if (std::isfinite(c) && (std::isnan(m) || c > m))
      m = c;
  return m;
}

RevRow rev_row(const ReplicateSetStats& s, CvQuantity q, double cv_admissible) {
  RevRow r;
  r.stats = s;
  r.cv = cv_of(s, q);
  const CvRelation gr3 = study_cv_gr3(), all = study_cv_all_gr();
  r.cv_study_gr3 = gr3.eval(s.L_over_D, s.fc_percent, s.Gr);
  r.cv_study_all_gr = all.eval(s.L_over_D, s.fc_percent, s.Gr);
  const bool is3 = std::abs(s.Gr - 3.0) < 0.25;
  r.min_L_over_D_study = (is3 ? gr3 : all).min_L_over_D(cv_admissible, s.fc_percent, s.Gr);
  r.min_particles_study = s.particles_at(r.min_L_over_D_study);
  return r;
}

std::vector<CvPoint> cv_points(const std::vector<RevRow>& rows) {
  std::vector<CvPoint> pts;
  for (const RevRow& r : rows)
    if (std::isfinite(r.cv) && std::isfinite(r.stats.L_over_D) && std::isfinite(r.stats.fc_percent))
      pts.push_back({r.stats.L_over_D, r.stats.fc_percent, r.stats.Gr, r.cv});
  return pts;
}

bool spans_gap_ratios(const std::vector<CvPoint>& pts) {
  for (const CvPoint& p : pts)
    if (std::abs(p.Gr - pts.front().Gr) > 0.25)
      return true;
  return false;
}

CvRelation study_cv_gr3() {
  return {21.8, -2.0, -0.196, 0.0};
}
CvRelation study_cv_all_gr() {
  return {17.96, -2.11, -0.15, 1.41};
}

CvFit fit_cv_relation(const std::vector<CvPoint>& pts, bool with_gr) {
  const std::size_t p = with_gr ? 4 : 3, n = pts.size();
  if (n < p)
    throw InputError("REV fit: " + std::to_string(n) + " replicate sets for " + std::to_string(p) +
                     " coefficients");
  using M = std::unique_ptr<gsl_matrix, void (*)(gsl_matrix*)>;
  using V = std::unique_ptr<gsl_vector, void (*)(gsl_vector*)>;
  M X(gsl_matrix_alloc(n, p), &gsl_matrix_free), cov(gsl_matrix_alloc(p, p), &gsl_matrix_free);
  V y(gsl_vector_alloc(n), &gsl_vector_free), c(gsl_vector_alloc(p), &gsl_vector_free);
  for (std::size_t i = 0; i < n; ++i) {
    gsl_matrix_set(X.get(), i, 0, 1.0);
    gsl_matrix_set(X.get(), i, 1, pts[i].L_over_D);
    gsl_matrix_set(X.get(), i, 2, pts[i].fc_percent);
    if (with_gr)
      gsl_matrix_set(X.get(), i, 3, pts[i].Gr);
    gsl_vector_set(y.get(), i, pts[i].cv_percent);
  }
  std::unique_ptr<gsl_multifit_linear_workspace, void (*)(gsl_multifit_linear_workspace*)> w(
      gsl_multifit_linear_alloc(n, p), &gsl_multifit_linear_free);
  double chi2 = 0.0;
  // METHODS 4: refit with GSL linear least squares (SVD); a rank-deficient design is refused
  gsl_multifit_linear(X.get(), y.get(), c.get(), cov.get(), &chi2, w.get());
  const std::size_t rank = gsl_multifit_linear_rank(1e-10, w.get());
  if (rank < p)
    throw InputError("REV fit: the replicate sets do not vary enough (rank " +
                     std::to_string(rank) + " < " + std::to_string(p) +
                     "): need several L/D_max and fc values" + (with_gr ? " and Gr values" : ""));
  CvFit f;
  f.relation.c0 = gsl_vector_get(c.get(), 0);
  f.relation.c_LD = gsl_vector_get(c.get(), 1);
  f.relation.c_fc = gsl_vector_get(c.get(), 2);
  f.relation.c_Gr = with_gr ? gsl_vector_get(c.get(), 3) : 0.0;
  // gsl's cov is sigma^2 (X^T X)^-1, sigma the residual standard deviation
  for (std::size_t i = 0; i < p; ++i) {
    const double var = gsl_matrix_get(cov.get(), i, i);
    f.std_error.push_back(n > p ? std::sqrt(var) : nan);
  }
  f.chi2 = chi2;
  f.n_points = static_cast<int>(n);
  f.n_coefficients = static_cast<int>(p);
  return f;
}

} // namespace erodem::measure
