#pragma once
// --checkpoint-every and --resume of the long tools (compact, shear; README "Checkpoints"):
// <output>.checkpoint in the one checkpoint format (stage/checkpoint.hpp, io/checkpoint.hpp).
#include "io/checkpoint.hpp"
#include "io/h5.hpp"
#include "stage/checkpoint.hpp"
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

namespace erodem {

/// The checkpointing of a stage run by `tool` writing `output` from `input`: every `every`
/// DEM steps (0: never) to <output>.checkpoint; with `resume`, from that file when present.
/// `snapshots`: the stage keeps snapshots in its checkpoints (read them back).
inline stage::Checkpointing checkpointing(const std::string& tool, const std::string& output,
                                          const std::string& input, std::int64_t every, bool resume,
                                          bool snapshots) {
  stage::Checkpointing c;
  const std::string path = io::checkpoint_path(output);
  c.every = every;
  if (every > 0)
    c.write = [path, input](const stage::Checkpoint& ck) { io::write_checkpoint(path, ck, input); };
  if (resume) {
    c.resume = [=](const stage::Checkpoint& tags) -> std::optional<stage::Checkpoint> {
      if (!std::filesystem::exists(path)) {
        std::fprintf(stderr, "%s: no checkpoint %s, starting from the input\n", tool.c_str(),
                     path.c_str());
        return std::nullopt;
      }
      stage::Checkpoint ck = io::read_checkpoint(path, tags, snapshots);
      std::fprintf(stderr, "%s: resuming from %s at step %lld\n", tool.c_str(), path.c_str(),
                   (long long)ck.state.step);
      return ck;
    };
  } else if (every > 0) {
    h5::check_writable(path, "--checkpoint-every");
  }
  return c;
}

} // namespace erodem
