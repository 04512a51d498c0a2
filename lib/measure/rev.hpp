#pragma once
// Representative elementary volume (REV) statistics across replicate samples (METHODS 4).
#include <string>
#include <vector>

namespace erodem::measure {

/// C_v = std/mean in percent, std the sample standard deviation (n - 1);
/// NaN with fewer than 2 values or a zero mean.
double coefficient_of_variation_percent(const std::vector<double>& v);

/// Linear relation C_v = c0 + c_LD (L/D_max) + c_fc fc + c_Gr Gr (C_v and fc in %).
struct CvRelation {
  double c0 = 0.0, c_LD = 0.0, c_fc = 0.0, c_Gr = 0.0;
  double eval(double L_over_D, double fc_percent, double Gr) const {
    return c0 + c_LD * L_over_D + c_fc * fc_percent + (c_Gr != 0.0 ? c_Gr * Gr : 0.0);
  }
  /// smallest L/D_max with C_v <= cv_admissible (the relation decreases in L/D);
  /// NaN when c_LD >= 0
  double min_L_over_D(double cv_admissible, double fc_percent, double Gr) const;
};

/// The study's fit for Gr = 3: C_v = -2.0 (L/D_max) - 0.196 fc + 21.8 (METHODS 4).
CvRelation study_cv_gr3();
/// The study's fit across Gr: C_v = -2.11 (L/D_max) - 0.15 fc + 1.41 Gr + 17.96 (METHODS 4).
CvRelation study_cv_all_gr();

/// What one replicate sample contributes to the REV statistics.
struct Replicate {
  double porosity = 0.0;   ///< n (-)
  double N_C_CC = 0.0;     ///< 2 n_CC / N_C
  double qp_max = 0.0;     ///< (q/p)_max of its shear (NaN when not sheared)
  double L_over_D = 0.0;   ///< V^(1/3) / D_max
  double fc_percent = 0.0; ///< fine content (%)
  double Gr = 0.0;         ///< gap ratio
  double n_particles = 0.0;
};

/// Means and coefficients of variation (%) over one set of replicates (METHODS 4).
struct ReplicateSetStats {
  int n = 0;
  double L_over_D = 0.0, fc_percent = 0.0, Gr = 0.0, n_particles = 0.0; ///< means
  double porosity = 0.0, N_C_CC = 0.0, qp_max = 0.0;                    ///< means
  double cv_porosity = 0.0, cv_N_C_CC = 0.0, cv_qp_max = 0.0;           ///< C_v (%)
  /// particles of a sample of the same PSD with edge ratio L/D: N (L/D / mean L/D)^3
  double particles_at(double L_over_D_target) const;
};
ReplicateSetStats replicate_set_stats(const std::vector<Replicate>& reps);

/// Which C_v a REV criterion uses: one quantity, or the largest finite of the three.
enum class CvQuantity { porosity, N_C_CC, qp_max, max };
double cv_of(const ReplicateSetStats& s, CvQuantity q);

/// One row of the REV report: a set's statistics, the study's relations at its
/// L/D_max and fc, and the minimum L/D_max (and particles) for an admissible C_v
/// from the study's relation (the Gr = 3 fit when |Gr - 3| < 0.25, else the general one).
struct RevRow {
  ReplicateSetStats stats;
  double cv = 0.0;              ///< C_v of the chosen quantity (%)
  double cv_study_gr3 = 0.0;    ///< study_cv_gr3() at the set (%)
  double cv_study_all_gr = 0.0; ///< study_cv_all_gr() at the set (%)
  double min_L_over_D_study = 0.0;
  double min_particles_study = 0.0;
};
RevRow rev_row(const ReplicateSetStats& s, CvQuantity q, double cv_admissible);

/// One replicate set: its mean L/D_max, fc (%), Gr and the measured C_v (%).
struct CvPoint {
  double L_over_D = 0.0, fc_percent = 0.0, Gr = 0.0, cv_percent = 0.0;
};

/// Least-squares refit (gsl_multifit_linear) of the relation on replicate-set points.
/// with_gr = false fits c0, c_LD, c_fc (c_Gr = 0: one gap ratio).
struct CvFit {
  CvRelation relation;
  std::vector<double> std_error; ///< standard errors of the fitted coefficients, in order
                                 ///< c0, c_LD, c_fc[, c_Gr]
  double chi2 = 0.0;             ///< residual sum of squares (%^2)
  int n_points = 0, n_coefficients = 0;
};
/// Throws InputError when there are fewer points than coefficients or the design is
/// singular (e.g. one fc only); a single L/D value cannot fit c_LD either.
CvFit fit_cv_relation(const std::vector<CvPoint>& pts, bool with_gr);

/// The refit points of the rows with a finite C_v, L/D and fc.
std::vector<CvPoint> cv_points(const std::vector<RevRow>& rows);
/// Whether the points span several gap ratios (|Gr - Gr_0| > 0.25): fit c_Gr too.
bool spans_gap_ratios(const std::vector<CvPoint>& pts);

} // namespace erodem::measure
