#pragma once
// Errors with distinct exit codes (README "Exit codes"). Every tool maps an
// uncaught erodem::Error to its code; nothing partial is left behind.
#include <stdexcept>
#include <string>

namespace erodem {

enum class Exit : int {
  ok = 0,
  internal = 1,  // a bug or an unexpected library failure
  usage = 2,     // bad or inconsistent command-line options
  bad_input = 3, // an input file exists but is wrong: not HDF5, truncated, other kind, newer
                 // schema, bad values
  io = 4,        // cannot open/read/write a file (missing, permission, disk full)
  numerical = 5, // the simulation became unhealthy (NaN, blow-up, excessive overlap)
};

class Error : public std::runtime_error {
public:
  Error(Exit code, const std::string& what) : std::runtime_error(what), code_(code) {}
  Exit code() const noexcept { return code_; }

private:
  Exit code_;
};

struct UsageError : Error {
  explicit UsageError(const std::string& w) : Error(Exit::usage, w) {}
};
struct InputError : Error {
  explicit InputError(const std::string& w) : Error(Exit::bad_input, w) {}
};
struct IoError : Error {
  explicit IoError(const std::string& w) : Error(Exit::io, w) {}
};
struct NumericalError : Error {
  explicit NumericalError(const std::string& w) : Error(Exit::numerical, w) {}
};
/// an equilibrium phase used up its step budget (a NumericalError: the same exit code); the
/// tool says how to go on (a larger budget, from its checkpoint)
struct BudgetError : NumericalError {
  explicit BudgetError(const std::string& w) : NumericalError(w) {}
};

} // namespace erodem
