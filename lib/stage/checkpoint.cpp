#include "stage/checkpoint.hpp"
#include "core/error.hpp"

namespace erodem::stage {

double Checkpoint::get(const std::string& name) const {
  const auto it = progress.find(name);
  if (it == progress.end())
    throw InputError("checkpoint of " + stage + ": no progress value " + name);
  return it->second;
}

std::string key_difference(const ParameterKey& a, const ParameterKey& b) {
  const std::map<std::string, double> ma(a.begin(), a.end()), mb(b.begin(), b.end());
  for (const auto& [k, v] : ma) {
    const auto it = mb.find(k);
    // bit for bit: a resume must give the same bytes (NaN does not occur: -1 or 0 for unset)
    if (it == mb.end() || !(it->second == v))
      return k;
  }
  for (const auto& [k, v] : mb)
    if (ma.count(k) == 0)
      return k;
  return "";
}

} // namespace erodem::stage
