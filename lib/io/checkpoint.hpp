#pragma once
// The checkpoint file (README "Checkpoints"): <output>.checkpoint, a state file of kind
// "checkpoint" holding a stage::Checkpoint (stage/checkpoint.hpp), the one format of every
// resumable tool. Its parameter key is a JSON object (/summary@checkpoint_params).
#include "stage/checkpoint.hpp"
#include <string>

namespace erodem::io {

/// 2: the one format of every stage (before: compact's and shear's own, refused)
inline constexpr int checkpoint_format = 2;

inline std::string checkpoint_path(const std::string& output) {
  return output + ".checkpoint";
}

/// The parameter key as JSON text, the doubles in the digits that round-trip.
std::string parameter_key_json(const stage::ParameterKey& key);

/// Writes atomically (temporary name, renamed when complete); `input_path` goes into the
/// provenance with the checkpoint's input SHA-256.
void write_checkpoint(const std::string& path, const stage::Checkpoint& ck,
                      const std::string& input_path);

/// Reads a checkpoint; UsageError naming the file when it is in an older format or was
/// written by another stage, for another input or with other parameters than `tags`.
stage::Checkpoint read_checkpoint(const std::string& path, const stage::Checkpoint& tags,
                                  bool snapshots);

} // namespace erodem::io
