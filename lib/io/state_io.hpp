#pragma once
// The state file kind (data-schema/state.md): a sample, compacted, sheared or
// eroded state, with its provenance, summary, time series and snapshots.
#include "core/state.hpp"
#include "io/h5.hpp"
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace erodem::io {

inline constexpr const char* state_schema = "erodem.state";
inline constexpr int state_schema_version = 1;

struct InputRef {
  std::string path;
  std::string sha256;
};

/// Provenance written with every file (DESIGN "Files").
struct Provenance {
  std::string tool;            ///< e.g. "generate"
  std::string project_version; ///< filled by the writer when empty
  std::string command_line;    ///< argv joined
  std::string parameters_json; ///< the full parameters as a JSON object
  std::optional<std::uint64_t> seed;
  std::vector<InputRef> inputs; ///< path + SHA-256 of every input file
  double wall_time_s = 0.0;
  std::string created; ///< ISO 8601 UTC; filled by the writer when empty
};

/// Named scalar results and error indicators of a stage (attributes of /summary).
struct Summary {
  std::map<std::string, double> values;
  std::map<std::string, std::string> text;
  void set(const std::string& k, double v) { values[k] = v; }
  void set(const std::string& k, const std::string& v) { text[k] = v; }
  bool has(const std::string& k) const { return values.count(k) != 0; }
  double get(const std::string& k) const; ///< throws InputError if missing
};

struct Snapshot {
  std::string label; ///< e.g. "peak", "end", "eps_0.05"
  State state;
};

/// Everything a state file holds.
struct StateFile {
  std::string kind = "sample"; ///< stage that wrote it: sample | compacted | sheared | eroded | ...
  State state;                 ///< the (final) state
  Summary summary;
  Series series; ///< optional time series, written under /observables
  std::vector<Snapshot> snapshots;
  Provenance provenance; ///< as written (when read)
  /// erosion: ids removed from the input, in removal order, and the step (1..) of each;
  /// written under /removed when non-empty
  std::vector<std::int64_t> removed_id, removed_step;
};

/// Writes atomically (temporary name, renamed when complete).
void write_state_file(const std::string& path, const StateFile& f);

struct ReadOptions {
  bool snapshots = true; ///< also read /snapshots/*
  /// when non-empty, the file's kind must be one of these (InputError otherwise)
  std::vector<std::string> accept_kinds;
};

/// Reads and validates (shapes, finite values, radii > 0, particles in the box,
/// schema name/version). Throws IoError / InputError naming the file and object.
StateFile read_state_file(const std::string& path, const ReadOptions& opt = {});

/// Validates an in-memory state (the checks of read_state_file); throws InputError
/// prefixed with `where`.
void validate_state(const State& s, const std::string& where);

/// Writes /provenance (the layout every erodem file kind shares, data-schema/README.md).
void write_provenance(h5::File& f, const Provenance& pv);

/// Reads /provenance (any erodem file kind).
Provenance read_provenance(const h5::File& f);

/// Provenance helpers for tools.
std::string now_iso8601();
std::string join_argv(int argc, char** argv);
InputRef input_ref(const std::string& path);

} // namespace erodem::io
