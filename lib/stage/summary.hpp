#pragma once
// What a stage reports: its summary (the named results and error indicators of the file it
// ends in, data-schema/*.md; io writes it as /summary) and its messages on the way.
#include <functional>
#include <map>
#include <string>

namespace erodem::stage {

struct Summary {
  std::map<std::string, double> values;
  std::map<std::string, std::string> text;
  void set(const std::string& k, double v) { values[k] = v; }
  void set(const std::string& k, const std::string& v) { text[k] = v; }
  double at(const std::string& k) const { return values.at(k); }
};

/// Messages of a stage while it runs (the tool prints them): warnings (a run that goes on
/// but may not be what was meant) and notes (where it stands).
struct Log {
  std::function<void(const std::string&)> warn, note;
  void warning(const std::string& m) const {
    if (warn)
      warn(m);
  }
  void info(const std::string& m) const {
    if (note)
      note(m);
  }
};

} // namespace erodem::stage
