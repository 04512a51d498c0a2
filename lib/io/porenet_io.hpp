#pragma once
#include <limits>
// The pore-network file kind (data-schema/porenet.md, root schema "erodem.porenet"):
// tetrahedra, pores, constrictions, distributions and timings of METHODS 6.
#include "io/state_io.hpp"
#include "porenet/flow.hpp"
#include "porenet/transport.hpp"
#include "porenet/transport_stage.hpp"
#include <string>
#include <vector>

namespace erodem::io {

inline constexpr const char* porenet_schema = "erodem.porenet";
inline constexpr int porenet_schema_version = 1;

/// The run's settings and the particles it was built from.
struct PorenetMeta {
  std::string criterion = "new", optimizer = "constrained";
  double gamma_th = 0.0, tol = 1e-6;
  bool skeleton_only = false;
  std::vector<std::int64_t> particle_id; ///< state ids, by particle index of the input state
  std::vector<std::uint8_t> used;        ///< 1: the particle is a vertex set member (network solid)
  Vec3 box_lo = Vec3::Zero(), box_hi = Vec3::Zero();
  /// largest radius of the network's particles (m); NaN when the file predates it
  double max_radius = std::numeric_limits<double>::quiet_NaN();
  Provenance provenance;
};

/// Writes atomically (temporary name, renamed when complete).
void write_porenet_file(const std::string& path, const porenet::Network& net,
                        const PorenetMeta& meta);

struct PorenetFile {
  porenet::PoreGraph graph;
  PorenetMeta meta;
};

/// Reads and checks shapes and index ranges; InputError naming file and object.
/// `tetrahedra` false: the graph's tet_* stay empty (the flow needs only pores and
/// constrictions; the tetrahedra are most of a large file)
PorenetFile read_porenet_file(const std::string& path, bool tetrahedra = true);

/// Refuses (InputError naming the files) a network that is not the skeleton network of the
/// state `s` (named `state_name`): built without --skeleton-only, from another state (the
/// particle ids differ), or on particles outside the skeleton (`in_skeleton`, from
/// measure::classify_skeleton of s). The network of transport-fines --network.
void check_skeleton_network(const PorenetMeta& meta, const std::string& network_name,
                            const State& s, const std::vector<std::uint8_t>& in_skeleton,
                            const std::string& state_name);

inline constexpr const char* transport_schema = "erodem.transport";
inline constexpr int transport_schema_version = 1;

/// Settings of a transport run (METHODS 6.5), data-schema/transport.md.
struct TransportMeta {
  int axis = 1;       ///< flow axis, 1-based (METHODS axis 1 = x)
  int direction = -1; ///< -1: towards the lower wall of the axis
  std::string weight = "area";
  bool clogging = false;
  std::uint64_t seed = 1;
  std::string network = "built"; ///< "built" (in memory) or the network file path
  double band = 0.0;             ///< --weight flux: the flow's end band used (m); 0 otherwise
  long reflow_every = 0;         ///< --weight flux with clogging: plugs between flow solves
  /// --gradients: per hydraulic gradient i (ascending) the fines detached and eroded, and mu_e
  using GradientRow = porenet::GradientRow; ///< one row per hydraulic gradient i
  std::vector<GradientRow> gradients;
  Provenance provenance;
};

/// Per-particle fates, with the input state's ids and diameters, and a summary.
void write_transport_file(const std::string& path, const porenet::TransportResult& res,
                          const std::vector<std::uint8_t>& placement, const State& input,
                          const Summary& summary, const TransportMeta& meta);

inline constexpr const char* flow_schema = "erodem.flow";
inline constexpr int flow_schema_version = 1;

/// One flow solve per axis of a pore network (data-schema/flow.md).
struct FlowFileEntry {
  porenet::FlowOptions options;
  porenet::FlowResult result;
};

/// Writes atomically: per solved axis /axis<k>/ with pore pressures, constriction fluxes and
/// conductances and the Darcy permeability; the network file is named in the provenance.
void write_flow_file(const std::string& path, const std::vector<FlowFileEntry>& flows,
                     const Provenance& provenance);

} // namespace erodem::io
