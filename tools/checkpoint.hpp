#pragma once
// Checkpoints of the long tools (compact, shear; README "Checkpoints"): <output>.checkpoint,
// a state file of kind "checkpoint" tagged with the parameters that must match to resume and
// the SHA-256 of the input; a checkpoint with other tags is refused.
#include "core/error.hpp"
#include "io/json.hpp"
#include "io/state_io.hpp"
#include <string>

namespace erodem {

inline std::string checkpoint_path(const std::string& output) {
  return output + ".checkpoint";
}

/// Tags a checkpoint with what must match on --resume.
inline void tag_checkpoint(io::StateFile& f, const std::string& params, const std::string& sha) {
  f.kind = "checkpoint";
  f.summary.set("checkpoint_params", params);
  f.summary.set("checkpoint_input_sha256", sha);
}

/// Reads a checkpoint; UsageError when it was written for another input or other options.
/// Parameters that are JSON (compact's) match when they hold the same values, however
/// spelled (a checkpoint of the hand-written JSON of before resumes); others match as text.
inline io::StateFile read_checkpoint(const std::string& path, const std::string& params,
                                     const std::string& sha, bool snapshots) {
  io::ReadOptions rc;
  rc.snapshots = snapshots;
  rc.accept_kinds = {"checkpoint"};
  io::StateFile ck = io::read_state_file(path, rc);
  const auto& t = ck.summary.text;
  if (t.count("checkpoint_params") == 0 || !io::same_json(t.at("checkpoint_params"), params) ||
      t.count("checkpoint_input_sha256") == 0 || t.at("checkpoint_input_sha256") != sha)
    throw UsageError("--resume: " + path + " was written for another input or other options");
  return ck;
}

} // namespace erodem
