#include "io/checkpoint.hpp"
#include "core/error.hpp"
#include "io/json.hpp"
#include "io/state_io.hpp"

namespace erodem::io {

namespace {
const std::string progress_prefix = "checkpoint_progress_";
}

std::string parameter_key_json(const stage::ParameterKey& key) {
  Json j = Json::object();
  for (const auto& [k, v] : key)
    j[k] = v;
  return dump_json(j);
}

void write_checkpoint(const std::string& path, const stage::Checkpoint& ck,
                      const std::string& input_path) {
  StateFile f;
  f.kind = "checkpoint";
  f.state = ck.state;
  f.series = ck.series;
  for (const auto& sn : ck.snapshots)
    f.snapshots.push_back({sn.label, sn.state});
  const std::string key = parameter_key_json(ck.parameters);
  f.summary.set("checkpoint_format", double(checkpoint_format));
  f.summary.set("checkpoint_stage", ck.stage);
  f.summary.set("checkpoint_params", key);
  f.summary.set("checkpoint_input_sha256", ck.input_sha256);
  for (const auto& [k, v] : ck.progress)
    f.summary.set(progress_prefix + k, v);
  f.provenance.tool = ck.stage;
  f.provenance.parameters_json = key;
  f.provenance.inputs.push_back({input_path, ck.input_sha256});
  write_state_file(path, f);
}

stage::Checkpoint read_checkpoint(const std::string& path, const stage::Checkpoint& tags,
                                  bool snapshots) {
  ReadOptions ro;
  ro.snapshots = snapshots;
  ro.accept_kinds = {"checkpoint"};
  StateFile f = read_state_file(path, ro);
  const auto& t = f.summary.text;
  if (!f.summary.has("checkpoint_format") ||
      f.summary.get("checkpoint_format") != double(checkpoint_format) ||
      t.count("checkpoint_stage") == 0 || t.count("checkpoint_params") == 0 ||
      t.count("checkpoint_input_sha256") == 0)
    throw UsageError("checkpoint " + path +
                     " is in an older checkpoint format (before the one format of every "
                     "stage) and cannot be resumed: remove it, or run without resuming");
  stage::Checkpoint ck;
  ck.stage = t.at("checkpoint_stage");
  ck.input_sha256 = t.at("checkpoint_input_sha256");
  const Json j = Json::parse(t.at("checkpoint_params"), nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw InputError("checkpoint " + path + ": /summary@checkpoint_params is not a JSON object");
  for (const auto& [k, v] : j.items()) {
    if (!v.is_number())
      throw InputError("checkpoint " + path + ": parameter " + k + " is not a number");
    ck.parameters.emplace_back(k, v.get<double>());
  }
  if (ck.stage != tags.stage)
    throw UsageError("checkpoint " + path + " was written by " + ck.stage + ", not " + tags.stage);
  if (ck.input_sha256 != tags.input_sha256)
    throw UsageError("checkpoint " + path + " was written for another input (SHA-256 differs)");
  const std::string diff = stage::key_difference(ck.parameters, tags.parameters);
  if (!diff.empty())
    throw UsageError("checkpoint " + path + " was written with other parameters (" + diff +
                     " differs)");
  for (const auto& [k, v] : f.summary.values)
    if (k.rfind(progress_prefix, 0) == 0)
      ck.progress[k.substr(progress_prefix.size())] = v;
  ck.state = std::move(f.state);
  ck.series = std::move(f.series);
  for (auto& sn : f.snapshots)
    ck.snapshots.push_back({sn.label, std::move(sn.state)});
  return ck;
}

} // namespace erodem::io
