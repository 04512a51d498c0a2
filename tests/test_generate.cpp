// Tests of the generate tool: outputs, determinism, bad options leave no file.
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include "tool_runner.hpp"
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

using namespace erodem;
using erodem::test::run_tool;
namespace fs = std::filesystem;

TEST_CASE("generate writes a valid sample with its provenance", "[generate]") {
  auto d = test::temp_dir("gen1");
  REQUIRE(run_tool("generate", "-o " + d + "/s.h5 --coarse 20 --fc 0.2 --seed 4") == 0);
  auto sf = io::read_state_file(d + "/s.h5", {true, {"sample"}});
  CHECK(sf.provenance.tool == "generate");
  CHECK(sf.provenance.seed == std::optional<std::uint64_t>(4));
  // every option as a string, in the order generate adds them
  const auto pj = nlohmann::ordered_json::parse(sf.provenance.parameters_json);
  CHECK(pj.at("fc") == "0.2");
  CHECK(pj.at("coarse") == "20");
  CHECK(pj.at("seed") == "4");
  CHECK(pj.at("output") == d + "/s.h5"); // -o,--output: its long name
  CHECK_FALSE(pj.contains("help"));
  for (const auto& [k, x] : pj.items())
    CHECK(x.is_string());
  CHECK(sf.summary.get("n_coarse") == 20);
  CHECK(sf.summary.get("fc") == Approx(0.2).margin(0.01));
  CHECK(sf.summary.get("radius_factor") == 0.5);
  CHECK(sf.state.contacts.empty());
}

TEST_CASE("same seed gives identical datasets, another seed differs", "[generate]") {
  auto d = test::temp_dir("gen2");
  REQUIRE(run_tool("generate", "-o " + d + "/a.h5 --coarse 15 --seed 9") == 0);
  REQUIRE(run_tool("generate", "-o " + d + "/b.h5 --coarse 15 --seed 9") == 0);
  REQUIRE(run_tool("generate", "-o " + d + "/c.h5 --coarse 15 --seed 10") == 0);
  auto a = io::read_state_file(d + "/a.h5"), b = io::read_state_file(d + "/b.h5"),
       c = io::read_state_file(d + "/c.h5");
  CHECK(a.state.radius == b.state.radius);
  CHECK(a.state.pos == b.state.pos);
  CHECK(a.state.fraction == b.state.fraction);
  CHECK(a.state.radius != c.state.radius);
}

TEST_CASE("bad options give exit code 2 and no file", "[generate]") {
  auto d = test::temp_dir("gen3");
  const std::string o = " -o " + d + "/x.h5";
  CHECK(run_tool("generate", "--fc 1.5 --coarse 10" + o) == 2);
  CHECK(run_tool("generate", "--fc -0.1 --coarse 10" + o) == 2);
  CHECK(run_tool("generate", "--gap-ratio 0.5 --coarse 10" + o) == 2);
  CHECK(run_tool("generate", "--coarse 0" + o) == 2);
  CHECK(run_tool("generate", "--total 0" + o) == 2);
  CHECK(run_tool("generate", "--coarse 5 --total 10" + o) == 2); // two sizings
  // a library error names the quantity; generate reports it under its option
  const std::string log = test::temp_dir("gen3_log") + "/log";
  CHECK(run_tool("generate", "--fc 1 --coarse 5" + o, log) == 2);
  CHECK(test::slurp(log).find("generate: error: --coarse: fc = 1 leaves no coarse") !=
        std::string::npos);
  fs::remove_all(fs::path(log).parent_path());
  CHECK(run_tool("generate", "--coarse 5 --no-such-option" + o) == 2);
  CHECK(run_tool("generate", "--coarse 5 -o /nonexistent_dir_q/x.h5") == 4); // I/O failure
  CHECK(run_tool("generate", "--coarse 5 --friction 95" + o) == 2);
  // too large: refused from the size estimate, before any particle is drawn (it took
  // 6 minutes and 9.4 GB before); the test would time out otherwise
  CHECK(run_tool("generate", "--total 50000000" + o) == 2);
  CHECK(run_tool("generate", "--coarse 30000000" + o) == 2);
  CHECK(fs::is_empty(d));
}

TEST_CASE("PSD tables and text import", "[generate]") {
  auto d = test::temp_dir("gen4");
  const std::string src = ERODEM_SOURCE_DIR;
  REQUIRE(run_tool("generate", "-o " + d + "/gg.h5 --psd " + src +
                                   "/pipeline/psd/GG.txt --fine-below-mm 2 --total 3000") == 0);
  auto gg = io::read_state_file(d + "/gg.h5");
  CHECK(gg.summary.get("fc") == Approx(0.2).margin(0.03));
  REQUIRE(run_tool("generate", "-o " + d + "/ug.h5 --psd " + src +
                                   "/pipeline/psd/UG.txt --fine-below-mm 1 --total 500") == 0);
  {
    std::ofstream t(d + "/pack.txt");
    t << "# x y z r\n0.01 0.01 0.01 0.005\n0.02 0.01 0.01 0.0005\n";
  }
  REQUIRE(run_tool("generate",
                   "-o " + d + "/imp.h5 --from-text " + d + "/pack.txt --fine-below-mm 2") == 0);
  auto imp = io::read_state_file(d + "/imp.h5");
  CHECK(imp.state.size() == 2);
  CHECK(imp.state.fraction[1] == fine);
  CHECK(imp.provenance.inputs.size() == 1);
  {
    std::ofstream t(d + "/bad.txt");
    t << "0.01 0.01 0.01 -0.005\n";
  }
  CHECK(run_tool("generate",
                 "-o " + d + "/bad.h5 --from-text " + d + "/bad.txt --fine-below-mm 2") == 3);
  CHECK_FALSE(fs::exists(d + "/bad.h5"));
  CHECK(run_tool("generate",
                 "-o " + d + "/bad.h5 --from-text " + d + "/missing.txt --fine-below-mm 2") == 4);
}
