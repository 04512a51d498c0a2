#pragma once
// Helpers for tool tests: run a built tool, get its exit code; per-test temp dirs.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace erodem::test {

/// runs "<bin>/<tool> <args>" (output to <log>), returns the exit code
inline int run_tool(const std::string& tool, const std::string& args,
                    const std::string& log = "/dev/null") {
  std::string cmd = std::string(ERODEM_BIN_DIR) + "/" + tool + " " + args + " > " + log + " 2>&1";
  int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// a fresh directory under the system temp dir, unique to this process and name
inline std::string temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() /
           ("erodem_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

/// whole file as a string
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
