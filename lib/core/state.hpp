#pragma once
// The in-memory sample state shared by every stage (the content of a state file,
// data-schema/state.md). Plain data: physics lives in sample/, dem/, measure/ ...
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace erodem {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Particle fraction (METHODS 1.1): coarse or fine.
enum Fraction : std::uint8_t { coarse = 0, fine = 1 };

/// Material parameters, METHODS 1.3 (defaults are the study's).
struct Material {
  double density = 2600.0;    ///< solid density rho (kg/m3)
  double kn_over_d = 250e6;   ///< k_n/D (Pa): particle normal stiffness k_n = kn_over_d * diameter
  double kt_over_kn = 0.5;    ///< k_t/k_n
  double friction_deg = 35.0; ///< current inter-particle friction angle phi (deg)
  double damping = 0.3;       ///< Cundall local damping zeta
  double dt_safety = 0.8;     ///< time-step safety factor alpha
};

/// Walls: index w = 2*axis + side, side 0 = lower face, 1 = upper face.
/// Wall w as a contact partner is encoded b = wall_code(w) = -1 - w.
constexpr int n_walls = 6;
constexpr std::int64_t wall_code(int w) {
  return -1 - w;
}
constexpr int wall_of_code(std::int64_t b) {
  return static_cast<int>(-1 - b);
}

enum class AxisControl : std::uint8_t { fixed = 0, strain = 1, stress = 2 };

/// The cuboid box of six rigid frictionless walls (METHODS 2.3).
struct Box {
  Vec3 lo = Vec3::Zero();             ///< positions of the lower walls' inner faces (m)
  Vec3 hi = Vec3::Zero();             ///< positions of the upper walls' inner faces (m)
  Vec3 reference_size = Vec3::Zero(); ///< L_i0 for strains eps_i = (L_i0 - L_i)/L_i0
  std::array<AxisControl, 3> control{AxisControl::fixed, AxisControl::fixed, AxisControl::fixed};
  Vec3 strain_rate = Vec3::Zero();   ///< imposed eps_dot_i (1/s, compression positive)
  Vec3 stress_target = Vec3::Zero(); ///< servo goal sigma_i (Pa, compression positive)
  /// integral term of each servo wall w (outward speed, m/s; METHODS 2.3): the servo's
  /// memory, carried in files so that a resumed run continues exactly
  std::array<double, 6> servo_velocity{};
  Vec3 size() const { return hi - lo; }
  double volume() const {
    Vec3 s = size();
    return s.x() * s.y() * s.z();
  }
};

/// A contact between particle index a and b (b >= 0: particle index; b < 0: wall_code).
/// Force on a: F_a = -fn * n_ab + ft, with n_ab the unit normal from a towards b
/// (for a wall: the outward normal of the box at that wall). ft is the stored
/// tangential force on a (global frame), the contact's history (METHODS 2.1).
struct Contact {
  std::int64_t a = 0;
  std::int64_t b = 0;
  double fn = 0.0;        ///< normal force magnitude, >= 0 (N)
  Vec3 ft = Vec3::Zero(); ///< tangential force on a (N)
};

/// The sample state. Arrays are indexed by particle index 0..N-1; `id` is the
/// stable identity across stages (erosion removes particles, ids never reused).
struct State {
  std::vector<std::int64_t> id;
  std::vector<double> radius;         ///< m
  std::vector<Vec3> pos;              ///< m
  std::vector<Vec3> vel;              ///< m/s
  std::vector<Vec3> angvel;           ///< rad/s
  std::vector<std::uint8_t> fraction; ///< Fraction
  Box box;
  Material material;
  std::vector<Contact> contacts;
  double time = 0.0;                ///< simulated time (s)
  std::int64_t step = 0;            ///< DEM steps done so far (all stages)
  double dt = 0.0;                  ///< last time step used (0 = none yet)
  double original_solid_mass = 0.0; ///< solid mass of the sample before any erosion (kg)

  std::size_t size() const { return radius.size(); }
  /// resize every per-particle array to n (new entries zero)
  void resize(std::size_t n) {
    id.resize(n, 0);
    radius.resize(n, 0.0);
    pos.resize(n, Vec3::Zero());
    vel.resize(n, Vec3::Zero());
    angvel.resize(n, Vec3::Zero());
    fraction.resize(n, coarse);
  }
};

/// A table of named columns of equal length (a stage's time series, METHODS 3.3).
struct Series {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  /// index of a column, adding it if new
  std::size_t column(const std::string& name) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name)
        return i;
    names.push_back(name);
    columns.emplace_back();
    return names.size() - 1;
  }
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  void push(const std::string& name, double v) { columns[column(name)].push_back(v); }
  /// the strain and wall-stress columns of the triaxial and extraction series (one layout):
  /// eps_1 eps_2 eps_3 eps_v (compression positive), s1 s2 s3 (Pa)
  void push_strain_stress(const Vec3& eps, const Vec3& sig) {
    push("eps_1", eps[0]);
    push("eps_2", eps[1]);
    push("eps_3", eps[2]);
    push("eps_v", eps.sum());
    push("s1", sig[0]);
    push("s2", sig[1]);
    push("s3", sig[2]);
  }
};

} // namespace erodem
