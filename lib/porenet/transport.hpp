#pragma once
// METHODS 6.5: transport and blockage of detached fines through the pore network
// of the skeleton (the study's unfinished level 3). Physics only: a pore graph and
// particle arrays in, fates out.
#include "porenet/network.hpp"
#include <cstdint>
#include <vector>

namespace erodem::porenet {

/// What the transport needs of a network (built in memory or read from a file).
struct PoreGraph {
  std::vector<std::array<int, 4>> tet_vert, tet_nbr; ///< as Triangulation::vert / nbr
  std::vector<int> tet_pore;
  std::vector<Pore> pores;
  std::vector<Constriction> constrictions;
};
PoreGraph graph_of(const Network& n);

/// Tetrahedron containing p by a visibility walk on (tet_vert, tet_nbr) from `start`
/// (orientation tests on pos); a point outside the hull gets the hull tetrahedron
/// the walk ends in. Falls back to a scan (largest minimal barycentric) if the walk
/// does not end. -1 when there is no tetrahedron.
int locate_walk(const PoreGraph& g, const std::vector<Vec3>& pos, const Vec3& p, int start = 0);

/// The pore each masked particle starts in (METHODS 6.5: the pore of the tetrahedron containing
/// its centre, by locate_walk from the previous masked particle's tetrahedron, in index
/// order); -1 elsewhere. transport_fines and detachment_gradient start from these.
std::vector<int> start_pores(const PoreGraph& g, const std::vector<Vec3>& pos,
                             const std::vector<std::uint8_t>& mask);

/// Random-walk weight of a constriction (METHODS 6.5; Shire & O'Sullivan's
/// area-biased walk is the anchor).
enum class Weight {
  area,  ///< void area of the constriction faces (default)
  size2, ///< constriction diameter squared
  /// the flux through the constriction of the steady flow (porenet/flow.hpp) driven towards
  /// the outlet wall; downstream = the constrictions the flux leaves the pore through
  flux,
};

struct TransportOptions {
  int axis = 0;       ///< flow axis 0..2 (METHODS axis 1 = x = 0)
  int direction = -1; ///< -1: flow towards the lower wall of `axis` (outlet), +1: upper
  Weight weight = Weight::area;
  bool clogging = false; ///< a blocked particle plugs a constriction; full pores refuse entry
  std::uint64_t seed = 1;
  int max_moves =
      100000; ///< safety cap on moves per particle (a cycle is impossible: moves go downstream)
  /// Weight::flux: the walls, and the width of the flow's end bands (FlowBoundary::band, > 0);
  /// a fine that reaches (or starts in) a pore of the outlet band is eroded
  Vec3 box_lo = Vec3::Zero(), box_hi = Vec3::Zero();
  double band = 0.0;
  /// Weight::flux with clogging: the flow is solved again, plugged constrictions closed, after
  /// every `reflow_every` new plugs (0: never), so the fluxes and k follow the clogging
  long reflow_every = 100;
  /// the particles' ids (or null): the random order of the fines is drawn over them taken by
  /// ascending id, so that it does not depend on the storage order (compact writes Morton
  /// order); null: storage order
  const std::vector<std::int64_t>* ids = nullptr;
};

enum Fate : std::uint8_t { blocked = 0, eroded = 1 };

struct ParticleFate {
  int particle = -1; ///< index in the state
  std::uint8_t fate = blocked;
  int start_pore = -1, final_pore = -1;
  int moves = 0;
  double path_length = 0; ///< sum of the centre-to-centre distances travelled (m)
  /// eroded: the outlet constriction used (Weight::flux: the one into the outlet band, -1 when
  /// it started there); blocked: -1
  int exit_constriction = -1;
};

struct TransportResult {
  std::vector<ParticleFate> fates; ///< one per detachable particle, in processing order
  long n_eroded = 0, n_blocked = 0, n_blocked_first_pore = 0;
  double eroded_mass = 0; ///< in units of density (sum of r^3 * 4 pi / 3) (m3)
  long plugged_constrictions = 0, filled_pores = 0; ///< clogging indicators
  /// Weight::flux: k along the axis (m2, 0 once no open path is left) after `processed`
  /// particles, first entry the unclogged sample (processed 0)
  struct FlowPoint {
    long processed = 0, plugged = 0;
    double permeability = 0.0;
  };
  std::vector<FlowPoint> flow;
};

/// METHODS 6.5. Each detachable particle (mask) starts in the pore containing its
/// centre; particles are processed one by one in a seeded random order. At each move
/// the particle chooses among its pore's downstream constrictions (the other pore's
/// centre further along the flow, or a boundary constriction of the outlet wall) whose
/// diameter exceeds the particle's, with probability proportional to the weight; none:
/// blocked; an outlet constriction: eroded. With clogging, a blocked particle plugs the
/// downstream constriction drawn by weight among those it could not pass (closed to
/// every follower) and adds its volume to the pore, which refuses entry to a particle
/// whose volume would make the filled volume exceed the pore's void volume.
TransportResult transport_fines(const PoreGraph& g, const std::vector<Vec3>& pos,
                                const std::vector<double>& radius,
                                const std::vector<std::uint8_t>& detachable,
                                const TransportOptions& opt);

/// Where each blocked particle ends (METHODS 6.5 eroded sample).
enum Placement : std::uint8_t {
  gone = 0,     ///< eroded (removed from the sample)
  in_place = 1, ///< blocked in its first pore: not moved
  moved = 2,    ///< moved to its final pore's centre (fits without overlap)
  flagged = 3,  ///< did not fit at its final pore's centre: left in place and flagged
};

/// Moves every blocked particle that travelled to its final pore's inscribed centre
/// if a sphere of its radius there overlaps no remaining particle (eroded ones are
/// gone; already moved ones at their new place) and no wall; else flags it. Processed
/// in the order of the fates. new_pos = positions after the moves.
std::vector<std::uint8_t> place_blocked(const PoreGraph& g, const std::vector<Vec3>& pos,
                                        const std::vector<double>& radius,
                                        const TransportResult& res, const Vec3& wall_lo,
                                        const Vec3& wall_hi, std::vector<Vec3>& new_pos);

/// METHODS 6.5 level-3 erosion of a state: the eroded sample and its indicators.
struct ErodedSample {
  State state; ///< eroded particles removed; moved ones at their new place (no contacts)
  std::vector<std::int64_t> removed_id; ///< ids of the eroded particles, in fate order
  std::vector<std::uint8_t> placement;  ///< Placement of each fate
  double eroded_mass = 0;               ///< kg
  double reference_mass = 0; ///< original_solid_mass of the input (current solid mass if 0) (kg)
  double mu_e = 0;           ///< eroded_mass / reference_mass
  long n_moved = 0, n_flagged = 0;
};

/// Applies a transport result to the state it was computed on: removes the eroded
/// particles (and their contacts), moves or flags the blocked ones (place_blocked),
/// dropping the contacts of moved ones and zeroing their velocities. Sets
/// original_solid_mass to the current solid mass if it was 0.
ErodedSample erode(const State& s, const PoreGraph& g, const TransportResult& res);

/// Detachable particles of METHODS 6.5: fines of the loose fraction (loose[i] != 0).
std::vector<std::uint8_t> detachable_fines(const State& s, const std::vector<std::uint8_t>& loose);

} // namespace erodem::porenet
