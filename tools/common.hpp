#pragma once
// Shared shell of every tool's main: maps errors to exit codes (README "Exit codes"),
// times the run. Usage:
//   int main(int argc, char** argv) {
//     return erodem::tool_main("generate", argc, argv, [&](CLI::App& app) {
//       ...add options...;  return [&]() -> int { ...work...; return 0; };
//     });
//   }
#include "core/error.hpp"
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <functional>
#include <iostream>
#include <string>
#include <unistd.h>

namespace erodem {

/// `setup` adds options to the app and returns the work to run after parsing.
inline int tool_main(const std::string& name, int argc, char** argv,
                     const std::function<std::function<int()>(CLI::App&)>& setup) {
  CLI::App app;
  app.name(name);
  std::function<int()> work;
  try {
    work = setup(app);
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return static_cast<int>(Exit::usage);
  }
  try {
    return work();
  } catch (const Error& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return static_cast<int>(e.code());
  } catch (const std::bad_alloc&) {
    std::cerr << name << ": error: out of memory\n";
    return static_cast<int>(Exit::internal);
  } catch (const std::exception& e) {
    std::cerr << name << ": internal error: " << e.what() << "\n";
    return static_cast<int>(Exit::internal);
  }
}

/// wall-clock seconds since construction
struct WallTimer {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

/// progress lines: on a terminal a rewritten line, otherwise plain log lines
inline bool stderr_is_tty() { return ::isatty(2) != 0; }

} // namespace erodem
