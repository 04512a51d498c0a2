#pragma once
// Helpers for tool tests, the one copy: run a built tool (or any command line) and get its exit
// code and output; the schema validator; per-test temp dirs; a file's bytes.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <system_error>
#include <unistd.h>
#include <vector>

namespace erodem::test {

/// runs a shell command line, returns its exit code (-1 when it did not exit normally)
inline int run_command(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// runs "<bin>/<tool> <args>" (stdout and stderr to <log>), returns the exit code
inline int run_tool(const std::string& tool, const std::string& args,
                    const std::string& log = "/dev/null") {
  return run_command(std::string(ERODEM_BIN_DIR) + "/" + tool + " " + args + " > " + log + " 2>&1");
}

/// runs "<bin>/<tool> <args>" inside `dir` (relative names are resolved there; a relative
/// `log` is a name inside `dir`), returns the exit code
inline int run_tool_in(const std::string& dir, const std::string& tool, const std::string& args,
                       const std::string& log = "/dev/null") {
  return run_command("cd '" + dir + "' && " + std::string(ERODEM_BIN_DIR) + "/" + tool + " " +
                     args + " > " + log + " 2>&1");
}

/// the exit code of data-schema/validate.py on `file` (0: valid), its report to `log`
inline int validate(const std::string& file, const std::string& log = "/dev/null") {
  return run_command("/usr/bin/python3 " + std::string(ERODEM_SOURCE_DIR) +
                     "/data-schema/validate.py " + file + " > " + log + " 2>&1");
}

/// the temp dirs of this process, removed when it exits (ERODEM_KEEP_TMP=1 keeps them, to
/// look at a failed test's files): the fixtures shared between test cases live in them
struct TempDirRegistry {
  std::vector<std::filesystem::path> dirs;
  pid_t owner = ::getpid(); // a forked child that exits normally leaves them to its parent
  ~TempDirRegistry() {
    const char* keep = std::getenv("ERODEM_KEEP_TMP");
    if ((keep && std::string(keep) == "1") || ::getpid() != owner)
      return;
    for (const auto& d : dirs) {
      std::error_code ec;
      std::filesystem::remove_all(d, ec);
    }
  }
};
inline TempDirRegistry& temp_dir_registry() {
  static TempDirRegistry r;
  return r;
}

/// a fresh directory under the system temp dir, unique to this process and name, removed
/// when the process exits
inline std::string temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() /
           ("erodem_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  temp_dir_registry().dirs.push_back(p);
  return p.string();
}

/// a fresh temp dir (temp_dir) removed with the object; `d / "name"` is a path inside it
struct TempDir {
  std::filesystem::path p;
  explicit TempDir(const std::string& name) : p(temp_dir(name)) {}
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(p, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string operator/(const std::string& f) const { return (p / f).string(); }
  std::string str() const { return p.string(); }
};

/// whole file as a string ("" when it cannot be read)
inline std::string slurp(const std::string& path) {
  std::string s;
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
      s.append(buf, n);
    std::fclose(f);
  }
  return s;
}

} // namespace erodem::test
