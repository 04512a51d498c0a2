#pragma once
// Elementary geometry of the pore network (METHODS 6.2, 6.4): spheres tangent to
// four (or, in a plane, three) solid spheres, solid angles, tetrahedron volumes.
// Pure functions on Eigen vectors; no CGAL, no io.
#include "core/state.hpp"
#include <Eigen/Geometry>
#include <array>
#include <optional>

namespace erodem::porenet {

/// A ball (void sphere or solid sphere): centre and radius (m).
struct Ball {
  Vec3 c = Vec3::Zero();
  double r = 0.0;
};

/// Signed volume of the tetrahedron (a, b, c, d): positive when (b-a, c-a, d-a) is right-handed.
inline double tet_signed_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).dot((c - a).cross(d - a)) / 6.0;
}

/// Barycentric coordinates of p in the tetrahedron v[0..3].
std::array<double, 4> barycentric(const std::array<Vec3, 4>& v, const Vec3& p);

/// Solid angle (sr) subtended at vertex o by the triangle (a, b, c) (Van Oosterom &
/// Strackee 1983): tan(Omega/2) = |A.(B x C)| / (abc + (A.B)c + (A.C)b + (B.C)a).
double solid_angle(const Vec3& o, const Vec3& a, const Vec3& b, const Vec3& c);

/// Volume of the part of the sphere (o, R) inside the tetrahedron (o, a, b, c) (m3):
/// METHODS 6.4's sector Omega R^3 / 3 when the sphere does not reach the opposite face;
/// when it crosses that face, V = (h/3) A(abc n D) + (R^3/3) Omega(abc \ D) in closed form
/// (h = height of o above the face, D = the disk the sphere cuts from the face's plane).
/// Overlaps with the other vertex spheres are not handled here.
double sphere_in_tet(const Vec3& o, double R, const Vec3& a, const Vec3& b, const Vec3& c);

/// Result of the tangency problem of METHODS 6.2 for one tetrahedron.
struct TangentBall {
  Ball ball;
  bool found = false;  ///< a positive root exists
  bool inside = false; ///< the centre lies inside the tetrahedron (barycentrics >= -1e-9)
};

/// METHODS 6.2: the void sphere externally tangent to four solid spheres,
/// |x - c_i| = R + r_i (Apollonius problem). Subtracting the first equation gives a
/// linear system x = u + R v; the first equation then gives a quadratic in R. Among
/// the positive roots the one whose centre lies inside the tetrahedron is chosen,
/// else the smaller positive one.
TangentBall tangent_ball_4(const std::array<Vec3, 4>& c, const std::array<double, 4>& r);

/// METHODS 6.4: the circle in the plane of three sphere centres externally tangent
/// to their equatorial circles (the planar Apollonius problem), i.e. the largest
/// disk centred in that plane touching the three spheres. `inside`: centre inside
/// the triangle (barycentrics >= -1e-9).
TangentBall tangent_disk_3(const std::array<Vec3, 3>& c, const std::array<double, 3>& r);

/// Void area of a triangular face: triangle area minus the three circular sectors
/// of the equatorial disks (sector = theta_i r_i^2 / 2), clamped at 0 (METHODS 6.4;
/// used as the constriction area for the random walk of METHODS 6.5).
double face_void_area(const std::array<Vec3, 3>& c, const std::array<double, 3>& r);

} // namespace erodem::porenet
