#pragma once
// METHODS 6: the pore network of a packing of spheres. Triangulation (6.1),
// inscribed void spheres (6.2), merging of tetrahedra into pores (6.3), pores,
// constrictions and distributions (6.4). Physics only: arrays in, arrays out.
//
// Boundary handling (our decision, METHODS 6.1): no mirror points. The network
// covers the convex hull of the particle centres. The box walls act as solid
// planes for every inscribed sphere (a void ball must not cross a wall). A
// tetrahedron with a face on the convex hull is a boundary tetrahedron; that hull
// face is a boundary constriction to the wall whose outward normal is closest to
// the face's outward normal; a pore holding a boundary tetrahedron is a boundary
// pore (bit w of `walls` set for wall w = 2*axis + side). Distributions use the
// interior pores and interior constrictions only (all of them if there are none).
#include "porenet/inscribed.hpp"
#include "porenet/triangulation.hpp"
#include <string>
#include <vector>

namespace erodem::porenet {

enum class Criterion {
  new_technique, ///< METHODS 6.3 rules 1-3 with recomputation (the study's, default)
  shire,         ///< Shire et al. 2016: union-find on gamma > gamma_th, no recomputation
  l1,            ///< Reboul 2008 / Seblany 2018: L'0 pre-pass, hosts absorb direct neighbours
};
Criterion parse_criterion(const std::string& s); ///< "new" | "shire" | "l1" (UsageError else)
std::string to_string(Criterion c);
Optimizer parse_optimizer(const std::string& s); ///< "constrained" | "study"
std::string to_string(Optimizer o);

struct Options {
  Criterion criterion = Criterion::new_technique;
  double gamma_th = 0.0; ///< METHODS 6.3 rule 3 / Shire threshold (-)
  Optimizer optimizer = Optimizer::constrained;
  double tol = 1e-6; ///< relative tolerance: optimizer xtol_rel, geometric tests (x R)
  bool walls = true; ///< box walls constrain the void balls
  Vec3 wall_lo = Vec3::Zero(), wall_hi = Vec3::Zero(); ///< the box's inner faces (m)
  int threads = 0; ///< OpenMP threads (0: the OpenMP default); the network is the same for any
};

struct Pore {
  Vec3 centre = Vec3::Zero(); ///< inscribed sphere centre (m)
  double radius = 0;          ///< inscribed sphere radius (m)
  double void_volume = 0;     ///< sum over tetrahedra of (volume - spherical sectors) (m3)
  double volume = 0;          ///< total tetrahedra volume (m3)
  int n_tets = 0;
  int host_tet = -1;      ///< L1: the host tetrahedron; else the tetrahedron of the largest seed
  std::uint8_t walls = 0; ///< bit w: has a hull face assigned to wall w (0 = interior pore)
  /// METHODS 6.4 equivalent diameter of a sphere of the void volume (m)
  double eq_diameter() const;
};

struct Constriction {
  int pore_a = -1;            ///< pore index
  int pore_b = -1;            ///< pore index, or wall_code(w) < 0 for a boundary constriction
  Vec3 centre = Vec3::Zero(); ///< centre of the largest sphere (m)
  double radius = 0; ///< METHODS 6.4 sphere definition: largest sphere centred on the faces (m)
  double radius_disk = 0; ///< Reboul 2010 reference: largest empty disk in the face plane (m)
  double area = 0;        ///< void area of the faces (triangle minus disk sectors) (m2)
  int n_faces = 0;
};

/// A cumulative distribution: sizes ascending and cumulative fraction (0..1].
struct Distribution {
  std::vector<double> size, cum;
  double quantile(double p) const; ///< size at cumulative fraction p (linear interpolation)
};

struct Timings {
  double triangulation = 0, inscribed = 0, merging = 0, pores = 0, constrictions = 0,
         distributions = 0, total = 0; ///< wall seconds per step
};

struct Stats {
  long particles_used = 0, hidden = 0, tets = 0;
  long closed_form = 0, closed_form_rejected = 0; ///< tetrahedra (METHODS 6.2)
  long merges_primary = 0, merges_gamma = 0, merges_l0 = 0, merge_rounds = 0;
  long fast_path = 0; ///< merged balls equal to a locked, feasible seed (no NLopt call)
  SolveStats solver, plane_solver;
  long overlap_tets = 0; ///< tetrahedra whose sphere pairs overlap or cross faces (volume warning)
  /// tetrahedra and pores whose maximal ball has radius 0: no void found (a solve whose
  /// every start ended inside a solid, or solids that cover the whole bounds)
  long zero_radius_tets = 0, zero_radius_pores = 0;
  long boundary_pores = 0, boundary_constrictions = 0;
  long centre_outside = 0; ///< pores whose inscribed centre lies outside them (new criterion)
};

struct Network {
  explicit Network(Triangulation t) : tri(std::move(t)) {}
  Triangulation tri;
  std::vector<Ball> tet_ball;  ///< inscribed void sphere per tetrahedron (METHODS 6.2)
  std::vector<int> tet_pore;   ///< pore of each tetrahedron
  std::vector<int> tet_group0; ///< L1 only: the L'0 group (pre-pass) of each tetrahedron
  std::vector<Pore> pores;
  std::vector<Constriction> constrictions;
  std::vector<double>
      face_radius; ///< per tet face (4t+k): sphere-definition radius, -1 if not computed
  Distribution psd_number, psd_volume, csd_number; ///< diameters (m)
  Timings time;
  Stats stats;
  /// pore containing point p (via the tetrahedron containing it; hull: nearest hull tet)
  int pore_of(const Vec3& p, int hint_tet = -1) const;
};

/// Builds the network of the spheres with use[i] != 0 (use empty = all).
/// Throws InputError on degenerate input (see Triangulation).
Network build_network(const std::vector<Vec3>& pos, const std::vector<double>& radius,
                      const std::vector<std::uint8_t>& use, const Options& opt);

} // namespace erodem::porenet
