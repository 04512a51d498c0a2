#pragma once
// The one checkpoint of every resumable stage (compaction and its phi_c search, triaxial
// shear; README "Checkpoints"): the state where the run stands, the series and snapshots
// recorded so far, the stage's progress as named numbers, tagged with the parameter key
// (the stage parameters that must match to resume, one format for every stage) and the
// SHA-256 of the input. A run resumed from it ends in the bytes of an uninterrupted one.
// The file (kind "checkpoint") is written and read by io/checkpoint.hpp.
#include "core/state.hpp"
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace erodem::stage {

/// A full state with a name ("peak", "eps_0.0050", ...).
struct LabelledState {
  std::string label;
  State state;
};

/// The parameters that must match to resume, in a fixed order (names and values).
using ParameterKey = std::vector<std::pair<std::string, double>>;

struct Checkpoint {
  std::string stage;        ///< the stage (tool) that wrote it: "compact", "shear"
  ParameterKey parameters;  ///< what must match to resume
  std::string input_sha256; ///< of the input the run started from
  State state;              ///< where the run stands
  Series series;            ///< rows recorded so far
  std::vector<LabelledState> snapshots;
  std::map<std::string, double> progress; ///< the stage's own counters (named)
  /// a progress value; InputError naming the quantity when missing
  double get(const std::string& name) const;
};

/// How a stage checkpoints: every `every` DEM steps (0: never) it hands a checkpoint to
/// `write`; at its start it asks `resume` (when set) for the checkpoint of a run with the
/// same stage, parameter key and input (the tags of the argument), and continues from it
/// when one is returned. A checkpoint with other tags is refused there.
struct Checkpointing {
  std::int64_t every = 0;
  std::function<void(const Checkpoint&)> write;
  std::function<std::optional<Checkpoint>(const Checkpoint& tags)> resume;
};

/// The first parameter whose value differs between two keys, or whose name is in one
/// only ("" when the keys hold the same parameters and values).
std::string key_difference(const ParameterKey& a, const ParameterKey& b);

} // namespace erodem::stage
