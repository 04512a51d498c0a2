#pragma once
// The contact law of one particle pair (METHODS 2.1): linear spring + Coulomb
// slider (Cundall & Strack), stiffnesses in series, tangential history rotated
// with the contact frame like YADE's ScGeom (normal change, then twist).
// Header-only so that the force kernel inlines it and tests can drive it directly.
#include "core/state.hpp"
#include <Eigen/Geometry>
#include <cmath>

namespace erodem::dem {

/// Springs in series (METHODS 2.1): K = k_i k_j / (k_i + k_j).
inline double series_stiffness(double ki, double kj) {
  return ki * kj / (ki + kj);
}

/// Output of one contact evaluation.
struct PairForce {
  double fn = 0.0;           ///< normal force magnitude (N), 0 when not touching
  Vec3 force{0, 0, 0};       ///< force on a: -fn n + ft (N)
  Vec3 n_cross_ft{0, 0, 0};  ///< n x ft, so torque on a = la * n_cross_ft, on b = lb * n_cross_ft
  double la = 0.0, lb = 0.0; ///< lever arms: centre to contact point of a and b (m)
  double delta = 0.0;        ///< overlap (m), <= 0 when not touching
  Vec3 n{0, 0, 0};           ///< contact normal a -> b (0 when not touching)
};

/// One step of the contact law for the pair (a, b).
/// Inputs: positions, velocities, angular velocities (at the half step just used to
/// move the particles), radii, per-particle normal/tangential stiffnesses, time step
/// and tan(phi). In/out: the history `ft` (tangential force on a, global frame) and
/// `n_prev` (the contact normal of the previous evaluation).
/// With Friction = false there is no tangential force and no history.
/// A separated pair (delta <= 0) loses its history (METHODS 2.1).
template <bool Friction>
[[gnu::always_inline]] inline PairForce
contact_law(const Vec3& xa, const Vec3& xb, const Vec3& va, const Vec3& vb, const Vec3& wa,
            const Vec3& wb, double ra, double rb, double kna, double knb, double kta, double ktb,
            double dt, double tan_phi, Vec3& ft, Vec3& n_prev) {
  PairForce out;
  const Vec3 d = xb - xa;
  const double dist2 = d.squaredNorm();
  const double rs = ra + rb;
  if (dist2 >= rs * rs) {
    if constexpr (Friction)
      ft.setZero();
    return out;
  }
  const double dist = std::sqrt(dist2);
  const Vec3 n = d / dist;
  out.n = n;
  out.delta = rs - dist;
  // METHODS 2.1: f_n = K_n delta, K_n in series
  out.fn = series_stiffness(kna, knb) * out.delta;
  if constexpr (Friction) {
    out.la = ra - 0.5 * out.delta;
    out.lb = rb - 0.5 * out.delta;
    // rotate the stored f_t with the contact frame (YADE ScGeom::precompute/rotate):
    // normal change n_prev -> n, then twist by the mean spin about n.
    Vec3 f = ft;
    const Vec3 axis = n_prev.cross(n);
    f -= f.cross(axis);
    const double twist = 0.5 * dt * n.dot(wa + wb);
    f -= f.cross(twist * n);
    // keep it in the tangent plane and keep its magnitude (rotation only)
    const double f2_before = ft.squaredNorm();
    f -= n.dot(f) * n;
    const double f2_after = f.squaredNorm();
    if (f2_after > 0.0)
      f *= std::sqrt(f2_before / f2_after);
    // increment: f_t += K_t du_t (du_t = tangential relative displacement of b
    // with respect to a at the contact point during this step)
    const Vec3 vrel = (vb + wb.cross(-out.lb * n)) - (va + wa.cross(out.la * n));
    const Vec3 vt = vrel - n.dot(vrel) * n;
    f += (series_stiffness(kta, ktb) * dt) * vt;
    // Coulomb: |f_t| <= f_n tan(phi), scaled back onto the cone
    const double fmax = out.fn * tan_phi;
    const double ft2 = f.squaredNorm();
    if (ft2 > fmax * fmax)
      f *= fmax / std::sqrt(ft2);
    ft = f;
    n_prev = n;
    out.force = f - out.fn * n;
    out.n_cross_ft = n.cross(f);
  } else {
    out.force = -out.fn * n;
  }
  return out;
}

/// Force of the pair from the stored history without advancing it (used once after
/// loading a state: reproduces the forces of the step that wrote it).
inline PairForce contact_force_static(const Vec3& xa, const Vec3& xb, double ra, double rb,
                                      double kna, double knb, const Vec3& ft) {
  PairForce out;
  const Vec3 d = xb - xa;
  const double dist2 = d.squaredNorm();
  const double rs = ra + rb;
  if (dist2 >= rs * rs)
    return out;
  const double dist = std::sqrt(dist2);
  const Vec3 n = d / dist;
  out.n = n;
  out.delta = rs - dist;
  out.fn = series_stiffness(kna, knb) * out.delta;
  out.la = ra - 0.5 * out.delta;
  out.lb = rb - 0.5 * out.delta;
  out.force = ft - out.fn * n;
  out.n_cross_ft = n.cross(ft);
  return out;
}

} // namespace erodem::dem
