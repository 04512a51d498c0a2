#pragma once
// The level-3 erosion stage (METHODS 6.5): the skeleton and its detachable loose fines, the
// pore network of the skeleton, the transport of the fines through it (once, or once per
// hydraulic gradient), and the eroded sample with its summary. The tool reads the state (and
// a network file, checked against the scene), calls these and writes the two files.
#include "core/state.hpp"
#include "porenet/network.hpp"
#include "porenet/transport.hpp"
#include "stage/summary.hpp"
#include <cstdint>
#include <vector>

namespace erodem::porenet {

/// The scene of a transport: the skeleton (METHODS 4) and the fines free to move.
struct TransportScene {
  std::vector<std::uint8_t> in_skeleton; ///< 1: particle of the skeleton (the network's solids)
  std::vector<std::uint8_t> detachable;  ///< 1: loose fine that the transport moves
  long n_skeleton = 0, n_detachable = 0;
};

/// Classifies the state; InputError when it has no contacts (the skeleton cannot be found)
/// or a skeleton of fewer than 4 particles (no triangulation).
TransportScene transport_scene(const State& s);

struct TransportStageSettings {
  /// the walk: axis, direction, weight, clogging, seed, reflow_every; the box is the state's;
  /// band <= 0: one largest skeleton grain diameter (flux weight), refused when the sample
  /// is not longer than the two end bands
  TransportOptions transport;
  /// the network built from the skeleton when none is given (walls: the state's box)
  Options network;
  /// hydraulic gradients i: empty for one transport of every detachable fine, else one
  /// transport per i of the fines that detach at or below it (flux weight only)
  std::vector<double> gradients;
};

struct GradientRow {
  double i = 0;
  long n_detached = 0, n_eroded = 0;
  double mu_e = 0;
};

struct TransportStageResult {
  PoreGraph graph;
  TransportResult result; ///< the last transport (the largest gradient)
  ErodedSample eroded;    ///< its eroded sample
  TransportOptions walk;  ///< the options used (band resolved)
  std::vector<GradientRow> gradients;
  stage::Summary summary; ///< data-schema/transport.md, the eroded state's /summary
};

/// Runs the stage on `s` (`scene` from transport_scene(s)); `network`: a network of the
/// scene's skeleton read from a file (nullptr: built here with st.network).
TransportStageResult run_transport_stage(const State& s, const TransportScene& scene,
                                         const TransportStageSettings& st,
                                         const PoreGraph* network);

} // namespace erodem::porenet
