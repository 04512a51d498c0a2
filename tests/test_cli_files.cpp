// Every tool refuses outputs that would overwrite one of its inputs or each other (README "Exit
// codes"; tools/common.hpp check_distinct_files): exit 2 (usage), the input byte for byte
// unchanged, nothing new in the directory. Names that differ but denote the same file (./x, d/../x,
// a symbolic or a hard link) are caught too.
#include "tool_runner.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>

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
  return erodem::test::run_tool_in(dir, tool, args);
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
  REQUIRE(erodem::test::run_command(py) == 0);
  std::string written = slurp(d + "/v.txt");
  while (!written.empty() && (written.back() == '\n' || written.back() == ' '))
    written.pop_back();
  CHECK(written.rfind("0.1.0", 0) == 0); // project version, then +g<commit> in a checkout
  for (const char* tool :
       {"generate", "compact", "shear", "extract-random", "extract-forcechain", "analyze-micro",
        "build-porenet", "transport-fines", "flow-porenet", "erodem-export", "rev-stats"}) {
    INFO(tool);
    REQUIRE(erodem::test::run_tool(tool, "--version", d + "/" + tool + ".txt") == 0);
    CHECK(slurp(d + "/" + tool + ".txt") == std::string(tool) + " (erodem) " + written + "\n");
  }
  fs::remove_all(d);
}

namespace {
/// run a command line inside `dir`, stdout and stderr into `log` (a name inside `dir`)
int run_log(const std::string& dir, const std::string& tool, const std::string& args,
            const std::string& log) {
  return erodem::test::run_tool_in(dir, tool, args, log);
}
bool starts_with(const std::string& s, const std::string& p) {
  return s.rfind(p, 0) == 0;
}
const std::vector<std::string> all_tools = {
    "generate",           "compact",       "shear",         "extract-random",
    "extract-forcechain", "analyze-micro", "build-porenet", "transport-fines",
    "flow-porenet",       "erodem-export", "rev-stats"};
} // namespace

TEST_CASE("every tool prefixes every error with '<tool>: error:', CLI11's parse errors included",
          "[cli]") {
  const auto d = temp_dir("cli_prefix");
  for (const auto& tool : all_tools) {
    INFO(tool);
    // CLI11's errors: an unknown option (after a missing required one, for the tools that
    // have one), a value that is not a number
    CHECK(run_log(d, tool, "--no-such-option 1", "log") == 2);
    CHECK(starts_with(slurp(d + "/log"), tool + ": error: "));
    CHECK(slurp(d + "/log").find("Run with --help for more information.") != std::string::npos);
  }
  CHECK(run_log(d, "generate", "-o x.h5 --coarse 2 --no-such-option", "log") == 2);
  CHECK(starts_with(slurp(d + "/log"),
                    "generate: error: The following argument was not expected: --no-such-option"));
  CHECK(run_log(d, "generate", "-o x.h5 --coarse two", "log") == 2);
  CHECK(starts_with(slurp(d + "/log"), "generate: error: --coarse: "));
  // an input of the wrong kind (exit 3) and a missing one (exit 4) go through the same prefix
  REQUIRE(run_in(d, "generate", "-o s.h5 --fc 0.3 --coarse 2 --seed 1") == 0);
  CHECK(run_log(d, "shear", "-i s.h5 -o x.h5", "log") == 3);
  CHECK(starts_with(slurp(d + "/log"), "shear: error: "));
  CHECK(run_log(d, "build-porenet", "-i nothing.h5 -o x.h5", "log") == 4);
  CHECK(starts_with(slurp(d + "/log"), "build-porenet: error: nothing.h5"));
  fs::remove_all(d);
}

TEST_CASE("every state reader takes its input as -i, --input or the positional file", "[cli]") {
  const auto d = temp_dir("cli_input");
  const std::vector<std::pair<std::string, std::string>> readers = {
      {"compact", "-o x.h5 --phi 10"},
      {"shear", "-o x.h5"},
      {"extract-random", "-o x.h5 --mu-e 0.01"},
      {"extract-forcechain", "-o x.h5 --mu-e 0.01"},
      {"analyze-micro", "-o x.h5"},
      {"build-porenet", "-o x.h5"},
      {"transport-fines", "-o x.h5 --fates f.h5"},
      {"flow-porenet", "-o x.h5"},
      {"erodem-export", "-o x.xdmf"}};
  for (const auto& [tool, rest] : readers) {
    INFO(tool);
    // the three spellings name the same input: a missing one is reported by its name (exit 4)
    for (const std::string form : {"-i missing.h5", "--input missing.h5", "missing.h5"}) {
      INFO(form);
      CHECK(run_log(d, tool, form + " " + rest, "log") == 4);
      const std::string log = slurp(d + "/log");
      CHECK(starts_with(log, tool + ": error: "));
      CHECK(log.find("missing.h5") != std::string::npos);
    }
    // none, or two of them: a usage error
    CHECK(run_log(d, tool, rest, "log") == 2);
    CHECK(starts_with(slurp(d + "/log"),
                      tool + ": error: -i,--input (or the positional file) is required"));
    CHECK(run_log(d, tool, "-i a.h5 b.h5 " + rest, "log") == 2);
    CHECK(starts_with(slurp(d + "/log"), tool + ": error: "));
    CHECK(!fs::exists(d + "/x.h5"));
  }
  fs::remove_all(d);
}

TEST_CASE("every tool exits 4 for an output it cannot write, before any work", "[cli]") {
  const auto d = temp_dir("cli_unwritable");
  REQUIRE(run_in(d, "generate", "-o s.h5 --fc 0.3 --coarse 2 --seed 1") == 0);
  fs::create_directory(d + "/outdir");
  // each tool with an input it accepts (or would read only after the outputs are checked)
  const std::vector<std::pair<std::string, std::string>> runs = {
      {"generate", "--coarse 2 -o OUT"},
      {"compact", "s.h5 --phi 10 -o OUT"},
      {"shear", "-i s.h5 -o OUT"},
      {"extract-random", "-i s.h5 --mu-e 0.01 -o OUT"},
      {"extract-forcechain", "-i s.h5 --mu-e 0.01 -o OUT"},
      {"analyze-micro", "s.h5 -o OUT"},
      {"build-porenet", "-i s.h5 -o OUT"},
      {"transport-fines", "-i s.h5 -o OUT --fates f.h5"},
      {"transport-fines", "-i s.h5 -o o.h5 --fates OUT"},
      {"flow-porenet", "-i s.h5 -o OUT"},
      {"erodem-export", "-i s.h5 --format text -o OUT"},
      {"rev-stats", "--set s.h5 s.h5 -o OUT"}};
  const auto before = listing(d);
  for (const auto& [tool, args] : runs)
    for (const std::string out : {"nodir/x.h5", "outdir"}) { // a missing directory, a directory
      std::string a = args;
      a.replace(a.find("OUT"), 3, out);
      INFO(tool << " " << a);
      CHECK(run_log(d, tool, a, "log") == 4);
      CHECK(starts_with(slurp(d + "/log"), tool + ": error: "));
      CHECK(slurp(d + "/log").find(out) != std::string::npos);
      fs::remove(d + "/log");
      CHECK(listing(d) == before);
      CHECK(fs::is_empty(d + "/outdir"));
    }
  fs::remove_all(d);
}

TEST_CASE("numeric options are range-checked by CLI11: --help shows the range, a value outside "
          "is a parse error",
          "[cli]") {
  const auto d = temp_dir("cli_ranges");
  struct Case {
    std::string tool, args, error, help;
  };
  const std::vector<Case> cases = {
      {"generate", "-o x.h5 --coarse 2 --fc 1.5", "--fc: 1.5 is not in [0, 1]", "in [0, 1]"},
      {"generate", "-o x.h5 --coarse 0", "--coarse: 0 is not >= 1", ">= 1"},
      {"generate", "-o x.h5 --coarse 2 --friction 90", "--friction: 90 is not in [0, 90)",
       "in [0, 90)"},
      {"compact", "s.h5 -o x.h5 --phi 90", "--phi: 90 is not in [0, 90)", "in [0, 90)"},
      {"compact", "s.h5 -o x.h5 --phi 10 --stress -5", "--confining: -5 is not > 0", "> 0"},
      {"shear", "-i s.h5 -o x.h5 --final-strain 0.9", "--final-strain: 0.9 is not in (0, 0.9)",
       "in (0, 0.9)"},
      {"shear", "-i s.h5 -o x.h5 --strain-rate 0", "--strain-rate: 0 is not > 0", "> 0"},
      {"extract-random", "-i s.h5 -o x.h5 --mu-e 0", "--mu-e: 0 is not in (0, 1)", "in (0, 1)"},
      {"extract-forcechain", "-i s.h5 -o x.h5 --mu-e 0.1 --stress-target 1 2 -3",
       "--stress-target: -3 is not > 0", "> 0"},
      // the old name is the same option
      {"extract-random", "-i s.h5 -o x.h5 --mu-e 0.1 --hold-stress 1 -2 3",
       "--stress-target: -2 is not > 0", "> 0"},
      {"analyze-micro", "s.h5 -o x.h5 --pdf-bins 0", "--pdf-bins: 0 is not in [1, 1e+06]",
       "in [1, 1e+06]"},
      {"build-porenet", "-i s.h5 -o x.h5 --tol 0.1", "--tol: 0.1 is not in (0, 0.1)",
       "in (0, 0.1)"},
      {"transport-fines", "-i s.h5 -o x.h5 --fates f.h5 --axis 4", "--axis: 4 is not in [1, 3]",
       "in [1, 3]"},
      {"rev-stats", "--set a.h5 b.h5 --cv-admissible 0", "--cv-admissible: 0 is not > 0", "> 0"},
      {"flow-porenet", "-i s.h5 -o x.h5 --viscosity 0", "--viscosity: 0 is not > 0", "> 0"},
      {"flow-porenet", "-i s.h5 -o x.h5 --tolerance 0.01",
       "--tolerance: 0.01 is not in [1e-15, 0.001]", "in [1e-15, 0.001]"},
      {"erodem-export", "-i s.h5 -o x.h5 --axis 0", "--axis: 0 is not in [1, 3]", "in [1, 3]"},
      {"shear", "-i s.h5 -o x.h5 --density-scaling 0.5",
       "--density-scaling: 0.5 is not in [1, 1e+06)", "in [1, 1e+06)"},
      {"compact", "s.h5 -o x.h5 --phi 10 --servo-inertia 1", "--servo-inertia: 1 is not in [0, 1)",
       "in [0, 1)"}};
  for (const auto& c : cases) {
    INFO(c.tool << " " << c.args);
    CHECK(run_log(d, c.tool, c.args, "log") == 2);
    CHECK(starts_with(slurp(d + "/log"), c.tool + ": error: " + c.error));
    // --help: the option's line shows the range after the type ("--fc FLOAT:in [0, 1] ...")
    REQUIRE(run_log(d, c.tool, "--help", "help") == 0);
    const std::string help = slurp(d + "/help"), opt = c.error.substr(0, c.error.find(':'));
    std::size_t at = help.find("\n  " + opt);
    while (at != std::string::npos && help[at + 3 + opt.size()] != ' ' &&
           help[at + 3 + opt.size()] != ',')
      at = help.find("\n  " + opt, at + 1);
    REQUIRE(at != std::string::npos);
    ++at;
    const std::string line = help.substr(at, help.find('\n', at) - at);
    INFO(line);
    CHECK(line.find(":" + c.help) != std::string::npos);
  }
  CHECK(!fs::exists(d + "/x.h5"));
  fs::remove_all(d);
}
