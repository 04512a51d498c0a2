#pragma once
// Geometry and forces of the contacts of a state (METHODS 4), the wall stress
// (METHODS 2.3) and the stress invariants p, q (METHODS 2.3).
//
// Conventions (lib/core/state.hpp): contact k joins particle a and partner b
// (b >= 0 a particle, b < 0 a wall code). The force on a is
// F_a = -fn n_ab + ft, n_ab the unit normal from a towards b (for a wall: the
// outward normal of the box at that wall).
// Decisions written here (and in data-schema/analysis.md):
// - particle-particle contact point: on the line of centres at the middle of the
//   overlap, x_a + (R_a - delta/2) n_ab with delta = R_a + R_b - |x_b - x_a|;
// - wall contact point: the projection of the centre onto the wall's inner face,
//   so the branch vector is centre -> face (length R - delta); with this choice the
//   homogenised stress equals the boundary stress exactly at equilibrium.
#include "core/state.hpp"
#include <cstdint>
#include <vector>

namespace erodem::measure {

/// Contact category (METHODS 4): coarse-coarse, coarse-fine, fine-fine, particle-wall.
enum class Category : std::uint8_t { cc = 0, cf = 1, ff = 2, wall = 3 };
inline constexpr int n_categories = 4;
inline const char* category_name(Category c) {
  switch (c) {
  case Category::cc:
    return "CC";
  case Category::cf:
    return "CF";
  case Category::ff:
    return "FF";
  default:
    return "wall";
  }
}

/// Outward unit normal of the box at wall w = 2*axis + side.
Vec3 wall_normal(int w);

/// Per-contact geometry in structure-of-arrays form, indexed like State::contacts.
struct ContactGeometry {
  std::vector<Vec3> normal; ///< unit normal n_ab, a -> b (wall: outward box normal)
  std::vector<Vec3> branch; ///< l: x_b - x_a; wall: contact point - x_a (m)
  std::vector<Vec3> point;  ///< contact point (m)
  std::vector<Vec3> force;  ///< total force on a: -fn n_ab + ft (N)
  std::vector<Category> category;
  std::size_t size() const { return normal.size(); }
};

/// Category of contact c of state s (checks nothing; see contact_geometry()).
Category category_of(const State& s, const Contact& c);

/// Geometry of every contact. Throws InputError for a contact naming a missing
/// particle or wall, a self-contact, or coincident centres.
ContactGeometry contact_geometry(const State& s);

/// Checks the contact list's indices (InputError naming the contact).
void check_contacts(const State& s);

/// METHODS 2.3: stress on axis i = total normal force on the two walls of
/// axis i / (2 * wall area), wall area from the current box size. Compression positive (Pa).
Vec3 wall_stress(const State& s);

/// METHODS 2.3: p = (s1 + s2 + s3)/3.
inline double mean_stress(const Vec3& s) {
  return (s[0] + s[1] + s[2]) / 3.0;
}
/// METHODS 2.3: q = s1 - (s2 + s3)/2 (axis 1 = x = axial direction).
inline double deviator_stress(const Vec3& s) {
  return s[0] - 0.5 * (s[1] + s[2]);
}
/// p of a stress tensor: tr(sigma)/3.
inline double mean_stress(const Mat3& m) {
  return m.trace() / 3.0;
}
/// q of a stress tensor with the axis-1 convention of METHODS 2.3:
/// sigma_11 - (sigma_22 + sigma_33)/2.
inline double deviator_stress(const Mat3& m) {
  return m(0, 0) - 0.5 * (m(1, 1) + m(2, 2));
}

} // namespace erodem::measure
