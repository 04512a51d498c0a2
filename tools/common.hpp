#pragma once
// Shared shell of every tool's main: maps errors to exit codes (README "Exit codes"),
// times the run and fills the provenance of its outputs. Usage:
//   int main(int argc, char** argv) {
//     return erodem::tool_main("generate", argc, argv, [&](CLI::App& app, const ToolRun& run) {
//       ...add options...;
//       return [&]() -> int { ...work; f.provenance = run.provenance({io::input_ref(in)});
//                             ...write, report; return 0; };
//     });
//   }
#include "core/error.hpp"
#include "core/version.hpp"
#include "io/json.hpp"
#include "io/state_io.hpp"
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#if defined(__GLIBC__)
#include <gnu/libc-version.h>
#endif
#if __has_include(<valgrind/valgrind.h>)
#include <valgrind/valgrind.h>
#endif
#include <utility>
#include <vector>

namespace erodem {

/// A CLI11 check that a number lies in an interval: `--help` shows it after the type ("in
/// [0, 90)", "> 0", ">= 1") and a value outside, NaN included, is a parse error (exit 2,
/// "<tool>: error: --phi: 95 is not in [0, 90)"). lo_open / hi_open leave that end out; an
/// infinite end is no bound. The tools keep their own checks (NaN, combinations of options).
inline CLI::Validator interval(double lo, double hi, bool lo_open = false, bool hi_open = false) {
  auto num = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  const std::string desc = std::isinf(hi) ? std::string(lo_open ? "> " : ">= ") + num(lo)
                                          : std::string("in ") + (lo_open ? "(" : "[") + num(lo) +
                                                ", " + num(hi) + (hi_open ? ")" : "]");
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(s, v) || !(lo_open ? v > lo : v >= lo) ||
            !(hi_open ? v < hi : v <= hi))
          return s + " is not " + desc;
        return {};
      },
      desc);
}
/// x >= lo
inline CLI::Validator at_least(double lo) {
  return interval(lo, std::numeric_limits<double>::infinity());
}
/// x > lo
inline CLI::Validator above(double lo) {
  return interval(lo, std::numeric_limits<double>::infinity(), true);
}

/// The input file of a tool: `-i FILE`, `--input FILE` or the positional FILE, exactly one of
/// them (README "The tools"); a parse error (exit 2) when none is given.
inline void add_input(CLI::App& app, std::string& in, const std::string& doc) {
  CLI::Option* i = app.add_option("-i,--input", in, doc);
  CLI::Option* p = app.add_option("file", in, "the same as -i");
  p->excludes(i);
  i->excludes(p);
  app.parse_complete_callback([&in]() {
    if (in.empty())
      throw CLI::RequiredError("-i,--input (or the positional file)");
  });
}

/// Which option sets each quantity the library names in its errors: a UsageError of the
/// work whose message begins with a quantity ("strain rate must be > 0") is reported under
/// the option ("--strain-rate must be > 0"). Longer quantities first where one begins another.
using OptionNames = std::vector<std::pair<std::string, std::string>>;

inline std::function<int()> naming_options(OptionNames names, std::function<int()> work) {
  return [names = std::move(names), work = std::move(work)]() -> int {
    try {
      return work();
    } catch (const UsageError& e) {
      const std::string m = e.what();
      for (const auto& [quantity, option] : names)
        if (m.rfind(quantity, 0) == 0 &&
            (m.size() == quantity.size() || m[quantity.size()] == ' ' || m[quantity.size()] == ':'))
          throw UsageError(option + m.substr(quantity.size()));
      throw;
    }
  };
}

/// A file named on the command line: the option that named it, and the name.
struct PathArg {
  std::string option, path;
};

/// Whether two names denote the same file: the same inode when both exist (hard or symbolic
/// links, `./x`, `d/../x`), else the same normalised absolute path (an output not written yet).
inline bool same_file(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ea, eb;
  if (fs::exists(a, ea) && fs::exists(b, eb)) {
    std::error_code ec;
    if (fs::equivalent(a, b, ec))
      return true;
  }
  // weakly_canonical leaves a name relative when no prefix of it exists: absolute first
  const fs::path pa = fs::absolute(a, ea), pb = fs::absolute(b, eb);
  if (ea || eb)
    return fs::path(a).lexically_normal() == fs::path(b).lexically_normal();
  const fs::path ca = fs::weakly_canonical(pa, ea), cb = fs::weakly_canonical(pb, eb);
  if (!ea && !eb)
    return ca == cb;
  return pa.lexically_normal() == pb.lexically_normal();
}

/// Refuse, before any work (UsageError, exit 2), a run whose outputs would overwrite one of
/// its inputs or each other: a tool never modifies an input and never loses one of its own
/// outputs. Empty names (options not given) are skipped.
inline void check_distinct_files(const std::vector<PathArg>& inputs,
                                 const std::vector<PathArg>& outputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const PathArg& o = outputs[i];
    if (o.path.empty())
      continue;
    for (const PathArg& in : inputs)
      if (!in.path.empty() && same_file(o.path, in.path))
        throw UsageError(o.option + " " + o.path + " is the input " + in.option + " " + in.path +
                         ": an output must not overwrite an input (choose another name)");
    for (std::size_t j = 0; j < i; ++j)
      if (!outputs[j].path.empty() && same_file(o.path, outputs[j].path))
        throw UsageError(outputs[j].option + " and " + o.option + " name the same file " + o.path +
                         ": one of the two outputs would be lost");
  }
}

/// wall-clock seconds since construction
struct WallTimer {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

/// Every option of the app (given or default) as a JSON object of strings, in the order the
/// options were added: the full parameters of the run, written into the provenance of each
/// output file (/provenance@parameters).
inline std::string params_json(const CLI::App& app) {
  io::Json j = io::Json::object();
  for (const CLI::Option* o : app.get_options()) {
    // the key: the option's first long name without dashes (--output, -o: "output"), else
    // its short one, else the positional's name
    std::string name = !o->get_lnames().empty()   ? o->get_lnames().front()
                       : !o->get_snames().empty() ? o->get_snames().front()
                                                  : o->get_name();
    if (name.empty() || name == "help")
      continue;
    std::string val;
    if (o->count() > 0) {
      auto r = o->results();
      for (std::size_t i = 0; i < r.size(); ++i)
        val += (i ? " " : "") + r[i];
    } else {
      val = o->get_default_str();
    }
    j[name] = val;
  }
  return io::dump_json(j);
}

/// What tool_main knows of a run, for the work: the provenance of every file a tool writes
/// (one home: the tool's name, its command line, every option's value, the wall time).
class ToolRun {
public:
  ToolRun(std::string name, int argc, char** argv, const CLI::App& app)
      : name_(std::move(name)), command_line_(io::join_argv(argc, argv)), app_(&app) {}
  /// The provenance of an output written now: the tool, the command line, the parameters
  /// (params_json, read after parsing) and the wall time since the run started; `inputs`
  /// (io::input_ref of each input file) and the seed are the tool's.
  io::Provenance provenance(std::vector<io::InputRef> inputs = {},
                            std::optional<std::uint64_t> seed = {}) const {
    io::Provenance p;
    p.tool = name_;
    p.command_line = command_line_;
    p.parameters_json = params_json(*app_);
    p.seed = seed;
    p.inputs = std::move(inputs);
    p.wall_time_s = timer_.seconds();
    return p;
  }
  /// wall-clock seconds since the run started
  double seconds() const { return timer_.seconds(); }

private:
  std::string name_, command_line_;
  const CLI::App* app_;
  WallTimer timer_;
};

// a sanitizer's allocator replaces malloc (the tunable would do nothing): gcc says so with
// __SANITIZE_*__, clang with __has_feature
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ERODEM_SANITIZER_MALLOC 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) ||                         \
    __has_feature(memory_sanitizer)
#define ERODEM_SANITIZER_MALLOC 1
#endif
#endif

/// true when /proc/self/exe is the file this code was loaded from: not when the dynamic
/// loader was run directly (`ld.so ./tool ...`: /proc/self/exe is the loader) nor under a
/// launcher that maps the program itself (valgrind: its tool binary), where running
/// /proc/self/exe again would not run the tool. Any doubt (a path with a space, a file
/// replaced since) answers false.
inline bool exe_is_this_image() {
  struct stat exe {};
  if (stat("/proc/self/exe", &exe) != 0)
    return false;
  const auto here = reinterpret_cast<std::uintptr_t>(&exe_is_this_image);
  std::FILE* maps = std::fopen("/proc/self/maps", "r");
  if (maps == nullptr)
    return false;
  char line[4200];
  bool same = false;
  while (std::fgets(line, sizeof line, maps) != nullptr) {
    unsigned long lo = 0, hi = 0;
    char path[4096] = {};
    if (std::sscanf(line, "%lx-%lx %*s %*s %*s %*s %4095s", &lo, &hi, path) < 2)
      continue;
    if (here >= lo && here < hi) {
      struct stat img {};
      same = path[0] == '/' && stat(path, &img) == 0 && img.st_dev == exe.st_dev &&
             img.st_ino == exe.st_ino;
      break;
    }
  }
  std::fclose(maps);
  return same;
}

/// Transparent huge pages for the heap (a process setting, not a result: the outputs are the
/// same bytes). glibc (2.35+) backs malloc's memory with 2 MB pages when GLIBC_TUNABLES holds
/// glibc.malloc.hugetlb=1, and reads that only at start, so a tool that asks for it runs
/// itself again once with it set (execv of /proc/self/exe, the same arguments). It does not
/// when GLIBC_TUNABLES is already set (the user's setting is kept; this also ends the
/// re-run), when ERODEM_HUGE_PAGES=0, when the kernel's THP mode is not "madvise" ("always"
/// needs nothing, "never" gives nothing), under a sanitizer's allocator, off glibc, or when
/// /proc/self/exe is not this program (exe_is_this_image: valgrind, the loader run
/// directly); if execv fails the tool goes on as it is. build-porenet on this project's
/// 2-core VM: 26,956 -> 1,851 page faults and 2.38 -> 2.13 s on a 25k-sphere state (README
/// "Pore network").
inline void prefer_huge_pages(char** argv) {
#if defined(__GLIBC__) && !defined(ERODEM_SANITIZER_MALLOC)
  if (std::getenv("GLIBC_TUNABLES") != nullptr)
    return;
  if (const char* e = std::getenv("ERODEM_HUGE_PAGES"); e != nullptr && std::string(e) == "0")
    return;
#if defined(RUNNING_ON_VALGRIND)
  if (RUNNING_ON_VALGRIND)
    return;
#endif
  int major = 0, minor = 0;
  if (std::sscanf(gnu_get_libc_version(), "%d.%d", &major, &minor) != 2 ||
      major * 1000 + minor < 2035)
    return;
  std::FILE* f = std::fopen("/sys/kernel/mm/transparent_hugepage/enabled", "r");
  if (f == nullptr)
    return;
  char mode[128] = {};
  const bool read = std::fgets(mode, sizeof mode, f) != nullptr;
  std::fclose(f);
  if (!read || std::string(mode).find("[madvise]") == std::string::npos)
    return;
  if (!exe_is_this_image())
    return;
  if (setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1) != 0)
    return;
  execv("/proc/self/exe", argv);
  unsetenv("GLIBC_TUNABLES"); // execv failed: run as we are
#else
  (void)argv;
#endif
}

/// `setup` adds options to the app and returns the work to run after parsing; the work gets
/// its provenance from `run` (ToolRun::provenance).
inline int tool_main(const std::string& name, int argc, char** argv,
                     const std::function<std::function<int()>(CLI::App&, const ToolRun&)>& setup) {
  CLI::App app;
  app.name(name);
  app.set_version_flag("--version", std::string(name) + " (erodem) " + version());
  const ToolRun run(name, argc, argv, app);
  std::function<int()> work;
  try {
    work = setup(app, run);
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) { // every error says which tool: "<tool>: error: ..."
    std::cerr << name << ": error: " << e.what() << "\nRun with --help for more information.\n";
    return static_cast<int>(Exit::usage);
  } catch (const Error& e) { // an option's own check (a callback) while parsing
    std::cerr << name << ": error: " << e.what() << "\n";
    return static_cast<int>(e.code());
  } catch (const std::exception& e) { // a bug in the options (CLI::ConstructionError, ...)
    std::cerr << name << ": internal error: " << e.what() << "\n";
    return static_cast<int>(Exit::internal);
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

/// A tool that writes no provenance (its outputs are not erodem files).
inline int tool_main(const std::string& name, int argc, char** argv,
                     const std::function<std::function<int()>(CLI::App&)>& setup) {
  return tool_main(name, argc, argv, [&](CLI::App& app, const ToolRun&) { return setup(app); });
}

/// --density-scaling F (METHODS 2.2, dem::Options::density_scaling), one text for every
/// DEM tool; F outside [1, 1e6) is refused when the options are parsed (exit code 2).
inline CLI::Option* add_density_scaling(CLI::App& app, double& f) {
  return app
      .add_option("--density-scaling", f,
                  "density scaling F >= 1 (1: off): particles smaller than F x the smallest "
                  "radius get the inertia of that radius's time step (dt grows up to F x); "
                  "statics unchanged, dynamics not (see `make accuracy`)")
      ->check(interval(1, 1e6, false, true))
      ->capture_default_str();
}

/// --servo-inertia I (dem::Options::servo_max_inertia): the quasi-static cap on the servo
/// walls' speed (METHODS 2.3, 2.4; README "DEM decisions")
inline CLI::Option* add_servo_inertia(CLI::App& app, double& i) {
  return app
      .add_option("--servo-inertia", i,
                  "quasi-static cap of the servo walls: their strain rate stays below the one "
                  "of this inertia number at the target stress, or twice the fastest imposed "
                  "strain rate (METHODS 2.4); 0: no cap (-)")
      ->check(interval(0, 1, false, true))
      ->capture_default_str();
}

/// progress lines: on a terminal a rewritten line, otherwise plain log lines
inline bool stderr_is_tty() {
  return ::isatty(2) != 0;
}

} // namespace erodem
