#pragma once
// JSON through nlohmann-json (Debian nlohmann-json3-dev), the one writer and reader of every
// JSON text erodem writes: provenance parameters, analysis summaries, checkpoint tags.
// io and tools only; no physics module includes it.
#include <nlohmann/json.hpp>
#include <string>

namespace erodem::io {

/// A JSON value whose objects keep their keys in insertion order (files read in that order).
using Json = nlohmann::ordered_json;

/// The text of j: compact on one line (indent < 0) or pretty-printed with `indent` spaces.
/// Doubles are written with the digits that round-trip; NaN and infinities as null (JSON has
/// neither); a byte sequence that is not UTF-8 (a path, an argument) as U+FFFD instead of
/// throwing, so the text is always valid JSON.
inline std::string dump_json(const Json& j, int indent = -1) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

/// Whether two JSON texts hold the same value (key order, spacing and number spelling aside:
/// 1, 1.0 and 1e0 agree). A text that is not JSON equals only the identical text.
inline bool same_json(const std::string& a, const std::string& b) {
  const nlohmann::json ja = nlohmann::json::parse(a, nullptr, false);
  const nlohmann::json jb = nlohmann::json::parse(b, nullptr, false);
  if (ja.is_discarded() || jb.is_discarded())
    return a == b;
  return ja == jb;
}

} // namespace erodem::io
