// Every tool refuses outputs that would overwrite one of its inputs or each other (README "Exit codes";
// tools/common.hpp check_distinct_files): exit 2 (usage), the input byte for byte unchanged,
// nothing new in the directory. Names that differ but denote the same file (./x, d/../x, a
// symbolic or a hard link) are caught too.
#include "tool_runner.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sys/wait.h>

using erodem::test::slurp;
using erodem::test::temp_dir;
namespace fs = std::filesystem;

namespace {
std::set<std::string> listing(const std::string& dir) {
  std::set<std::string> s;
  for (const auto& e : fs::directory_iterator(dir))
    s.insert(e.path().filename().string());
  return s;
}

} // namespace

// run a command line inside `dir` (relative names are part of what is tested)
static int run_in(const std::string& dir, const std::string& tool, const std::string& args) {
  const std::string cmd = "cd '" + dir + "' && " + std::string(ERODEM_BIN_DIR) + "/" + tool + " " +
                          args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

static void expect_refused(const std::string& dir, const std::string& tool, const std::string& args,
                           const std::vector<std::string>& unchanged) {
  std::vector<std::string> before;
  for (const auto& f : unchanged)
    before.push_back(slurp(dir + "/" + f));
  const auto names = listing(dir);
  INFO(tool << " " << args);
  CHECK(run_in(dir, tool, args) == 2);
  for (std::size_t i = 0; i < unchanged.size(); ++i) {
    INFO("file " << unchanged[i]);
    CHECK(slurp(dir + "/" + unchanged[i]) == before[i]);
  }
  CHECK(listing(dir) == names);
}

TEST_CASE("every tool refuses an output that is one of its inputs or another output",
          "[cli][generate][compact][shear][extract][analyze-micro][build-porenet][transport-fines]"
          "[rev-stats]") {
  const auto d = temp_dir("cli_files");
  REQUIRE(run_in(d, "generate", "-o s.h5 --fc 0.3 --coarse 4 --seed 1") == 0);
  REQUIRE(run_in(d, "generate", "-o t.h5 --fc 0.3 --coarse 4 --seed 2") == 0);
  fs::create_directory(d + "/sub");
  fs::create_symlink("s.h5", d + "/link.h5");
  fs::create_hard_link(d + "/s.h5", d + "/hard.h5");
  {
    std::ofstream(d + "/cloud.txt") << "0.001 0.001 0.001 0.0005\n0.003 0.003 0.003 0.0005\n";
    std::ofstream(d + "/psd.txt") << "0.5 0\n1.0 100\n";
  }
  const std::vector<std::string> all = {"s.h5", "t.h5", "cloud.txt", "psd.txt"};

  // generate: its text inputs
  expect_refused(d, "generate", "--from-text cloud.txt --fine-below-mm 0.1 -o cloud.txt", all);
  expect_refused(d, "generate", "--psd psd.txt --fine-below-mm 0.6 --total 100 -o ./psd.txt", all);
  // compact: the input, the e_max / e_min files, other spellings of the same file
  expect_refused(d, "compact", "s.h5 -o s.h5 --phi 0", all);
  expect_refused(d, "compact", "s.h5 -o sub/../s.h5 --phi 0", all);
  expect_refused(d, "compact", "link.h5 -o s.h5 --phi 0", all);
  expect_refused(d, "compact", "s.h5 -o hard.h5 --phi 0", all);
  expect_refused(d, "compact",
                 "s.h5 -o t.h5 --relative-density 0.5 --emax-file t.h5 --emin-file s.h5", all);
  // shear, extract-*, build-porenet, analyze-micro
  expect_refused(d, "shear", "-i s.h5 -o s.h5", all);
  expect_refused(d, "shear", "-i s.h5 -o ./hard.h5", all);
  expect_refused(d, "extract-random", "-i s.h5 -o s.h5 --mu-e 0.01", all);
  expect_refused(d, "extract-forcechain", "-i s.h5 -o link.h5 --mu-e 0.01", all);
  expect_refused(d, "build-porenet", "-i s.h5 -o s.h5", all);
  expect_refused(d, "analyze-micro", "s.h5 -o s.h5", all);
  expect_refused(d, "analyze-micro", "s.h5 -o a.h5 --summary s.h5", all);
  expect_refused(d, "analyze-micro", "s.h5 -o a.h5 --summary a.h5", all);
  // transport-fines: the state, the network, and its two outputs
  expect_refused(d, "transport-fines", "-i s.h5 -o s.h5 --fates f.h5", all);
  expect_refused(d, "transport-fines", "-i s.h5 --network t.h5 -o o.h5 --fates t.h5", all);
  expect_refused(d, "transport-fines", "-i s.h5 -o o.h5 --fates o.h5", all);
  expect_refused(d, "transport-fines", "-i s.h5 -o o.h5 --fates sub/../o.h5", all);
  // rev-stats: any file of any set
  expect_refused(d, "rev-stats", "--set s.h5 t.h5 --set t.h5 s.h5 -o t.h5", all);
  fs::remove_all(d);
}

TEST_CASE("every tool answers --version with the version its files carry", "[cli]") {
  const auto d = temp_dir("cli_version");
  REQUIRE(run_in(d, "generate", "-o s.h5 --coarse 2 --seed 1") == 0);
  const std::string py = "/usr/bin/python3 -c \"import h5py; f = h5py.File('" + d +
                         "/s.h5', 'r'); print(f['provenance'].attrs['project_version'])\" > " + d +
                         "/v.txt";
  REQUIRE(std::system(py.c_str()) == 0);
  std::string written = slurp(d + "/v.txt");
  while (!written.empty() && (written.back() == '\n' || written.back() == ' '))
    written.pop_back();
  CHECK(written.rfind("0.1.0", 0) == 0); // project version, then +g<commit> in a checkout
  for (const char* tool : {"generate", "compact", "shear", "extract-random", "extract-forcechain",
                           "analyze-micro", "build-porenet", "transport-fines", "rev-stats"}) {
    INFO(tool);
    const std::string cmd =
        std::string(ERODEM_BIN_DIR) + "/" + tool + " --version > " + d + "/" + tool + ".txt 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
    CHECK(slurp(d + "/" + tool + ".txt") == std::string(tool) + " (erodem) " + written + "\n");
  }
  fs::remove_all(d);
}
