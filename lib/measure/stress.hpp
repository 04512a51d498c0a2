#pragma once
// Homogenised stress, internal moment tensors and the stresses carried by the
// fine and coarse fractions (METHODS 4). Compression positive throughout.
//
// Sign: with F_a the force on a (state.hpp) and l the branch vector a -> b
// (wall: centre -> contact point), a contact contributes -F_a,i l_j / V, which
// is positive for a compressive contact. Likewise the internal moment of a
// particle is M^p_ij = -sum_k f_i^k r_j^k with f^k the force on p and r^k the
// vector centre -> contact point, so tr(M^p) > 0 for a compressed particle.
// Exact identities (no equilibrium needed): sum_p M^p = V sigma and
// sigma = sigma^CC + sigma^CF + sigma^FF + sigma^wall.
#include "core/state.hpp"
#include "measure/contact_geometry.hpp"
#include <vector>

namespace erodem::measure {

/// sigma_ij = (1/V) sum_k f_i^k l_j^k split by contact category (METHODS 4) (Pa).
struct HomogenisedStress {
  Mat3 total = Mat3::Zero(); ///< all contacts: particle and wall
  Mat3 cc = Mat3::Zero(), cf = Mat3::Zero(), ff = Mat3::Zero();
  Mat3 wall = Mat3::Zero(); ///< particle-wall contacts (l = centre -> contact point)
  Mat3 interior() const { return cc + cf + ff; } ///< particle-particle contacts only
};

/// Contribution (-F_a l^T)/V of contact k, compression positive (METHODS 4).
inline Mat3 contact_stress(const ContactGeometry& g, std::size_t k, double V) {
  return -(g.force[k] * g.branch[k].transpose()) / V;
}

HomogenisedStress homogenised_stress(const State& s, const ContactGeometry& g);
inline HomogenisedStress homogenised_stress(const State& s) {
  return homogenised_stress(s, contact_geometry(s));
}

/// The homogenised vs wall stress mismatch (METHODS 7's error indicator; METHODS 4: the two
/// agree within ~1 % at equilibrium), the one definition of every tool's summary key
/// `homogenised_vs_wall_mismatch`: max_i |sigma_ii - s_i| / |p_wall|, with s the wall stresses
/// (METHODS 2.3) and p_wall = (s_1 + s_2 + s_3)/3 (-); NaN when p_wall = 0.
double homogenised_vs_wall_mismatch(const Mat3& sigma, const Vec3& wall_stress);

/// Per-particle internal moment tensors M^p (N m) and mean internal moments
/// m^p = tr(M^p) (N m), indexed by particle index (METHODS 4).
struct InternalMoments {
  std::vector<Mat3> M;
  std::vector<double> m;
};

/// METHODS 4: M^p_ij = sum_k f_i^k r_j^k over all contacts of p (walls included),
/// sign as in the header comment. The erosion moment criterion uses m.
InternalMoments internal_moments(const State& s, const ContactGeometry& g);
inline InternalMoments internal_moments(const State& s) {
  return internal_moments(s, contact_geometry(s));
}

/// Particle stress sigma^p = M^p / V_s^p (METHODS 4) (Pa).
std::vector<Mat3> particle_stress(const State& s, const InternalMoments& im);

/// Stresses carried by the fine (F) and coarse (C) fractions (METHODS 4) (Pa).
struct FractionStress {
  double phi_F = 0.0, phi_C = 0.0; ///< solid volume fractions V_s^X / V (-)
  Mat3 intrinsic_F = Mat3::Zero(); ///< sigma^F = (1/V_s^F) sum_{p in F} M^p (0 without fines)
  Mat3 intrinsic_C = Mat3::Zero(); ///< sigma^C = (1/V_s^C) sum_{p in C} M^p
  Mat3 partial_F = Mat3::Zero();   ///< hat sigma^F = (1/V) sum_{p in F} M^p
  Mat3 partial_C = Mat3::Zero();   ///< hat sigma^C = (1/V) sum_{p in C} M^p
  /// stress reduction factor alpha = p^F / p with p^F the mean of the fines'
  /// partial stress and p that of the homogenised stress (NaN when p = 0)
  double alpha = 0.0;
};

FractionStress fraction_stresses(const State& s, const InternalMoments& im);

/// (1/V) sum of M^p over the particles with mask[p] != 0 (a partial stress, Pa).
Mat3 partial_stress(const State& s, const InternalMoments& im,
                    const std::vector<std::uint8_t>& mask);

} // namespace erodem::measure
