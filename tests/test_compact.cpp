// The compact tool: bad inputs are refused (exit code, nothing written); a small
// sample compacts to equilibrium at 100 kPa; an interrupted run resumes exactly.
#include "io/json.hpp"
#include "io/state_io.hpp"
#include "measure/stress.hpp"
#include "tool_runner.hpp"
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

using namespace erodem;
namespace fs = std::filesystem;

namespace {
using test::slurp;
using Dir = test::TempDir;

int run(const std::string& args, const std::string& log = "/dev/null") {
  return test::run_tool("compact", args, log);
}

/// a generated sample (150 coarse spheres, 6-12 mm)
std::string sample(const Dir& d) {
  const std::string path = d / "sample.h5";
  REQUIRE(test::run_tool("generate", "-o " + path + " --fc 0 --coarse 150 --seed 2") == 0);
  return path;
}
} // namespace

TEST_CASE("compact refuses bad input with an exit code and writes nothing", "[compact]") {
  Dir d("test_compact");
  const std::string s = sample(d), out = d / "out.h5";
  CHECK(run(s + " -o " + out) == 2);                               // no mode
  CHECK(run(s + " -o " + out + " --phi 10 --target-ec 0.8") == 2); // two modes
  CHECK(run(s + " -o " + out + " --phi 10 --bogus 1") == 2);       // unknown option
  CHECK(run(s + " -o " + out + " --phi 95") == 2);                 // out of range
  {
    // a negative phi_c is named as such (it was taken for "no mode given")
    const std::string log = d / "phi.log";
    CHECK(run(s + " -o " + out + " --phi -1", log) == 2);
    CHECK(slurp(log).find("compact: error: --phi: -1 is not in [0, 90)") != std::string::npos);
    std::filesystem::remove(log);
  }
  CHECK(run(s + " -o " + out + " --relative-density 0.5") == 2);  // needs the e files
  CHECK(run(s + " -o " + out + " --phi 10 --stress -5") == 2);    // the old name
  CHECK(run(s + " -o " + out + " --phi 10 --confining -5") == 2); // one name per quantity
  CHECK(run(s + " -o " + out + " --phi 10 --friction 95") == 2);
  CHECK(run(s + " -o " + out + " --phi 10 --phi-shear 95") == 2);
  CHECK(run(s + " -o " + out + " --phi 10 --stress 1e5 --confining 1e5") == 2); // both names
  CHECK(run(s + " -o " + out + " --phi 10 --phi-shear 30 --friction 30") == 2);
  CHECK(run(s + " -o " + out + " --phi 10 --servo-inertia -1") == 2);
  CHECK(run(s + " -o " + out + " --phi 10 --density-scaling 0.5") == 2);
  CHECK(run(s + " -o " + (d / "missing_dir/out.h5") + " --phi 10") == 4); // I/O failure
  CHECK(run((d / "nothing.h5") + " -o " + out + " --phi 10") == 4);       // missing input
  {
    std::ofstream(d / "text.h5") << "not an HDF5 file\n";
    CHECK(run((d / "text.h5") + " -o " + out + " --phi 10") == 3);
  }
  io::StateFile f = io::read_state_file(s);
  {
    io::StateFile g = f;
    g.kind = "sheared"; // not a generated or compacted sample
    io::write_state_file(d / "sheared.h5", g);
    CHECK(run((d / "sheared.h5") + " -o " + out + " --phi 10") == 3);
  }
  {
    io::StateFile g = f;
    g.state.material.kn_over_d = 1e35; // dt far below 1e-12 s
    io::write_state_file(d / "stiff.h5", g);
    CHECK(run((d / "stiff.h5") + " -o " + out + " --phi 10") == 3);
  }
  {
    // METHODS 1.3 rigidity: kappa = 2 at 100 kPa would overlap grains by ~4 of their radius
    io::StateFile g = f;
    g.state.material.kn_over_d = 2e5;
    io::write_state_file(d / "soft.h5", g);
    const std::string log = d / "soft.log";
    CHECK(run((d / "soft.h5") + " -o " + out + " --phi 10", log) == 2);
    CHECK(slurp(log).find("kappa = 2") != std::string::npos);
    // the same material at 1 kPa passes the up-front check (one step: not refused, exit 5 for
    // no equilibrium yet)
    CHECK(run((d / "soft.h5") + " -o " + out + " --phi 10 --stress 1000 --max-steps 1") == 5);
    fs::remove(out);
    CHECK(run((d / "soft.h5") + " -o " + out + " --phi 10 --confining 1000 --max-steps 1") == 5);
    fs::remove(out);
  }
  {
    // no damping and a frictionless compaction: only the servo dissipates; warned, not refused
    io::StateFile g = f;
    g.state.material.damping = 0;
    io::write_state_file(d / "undamped.h5", g);
    const std::string log = d / "undamped.log";
    CHECK(run((d / "undamped.h5") + " -o " + out + " --phi 0 --max-steps 1", log) == 5);
    CHECK(slurp(log).find("only the servo walls dissipate") != std::string::npos);
  }
  CHECK_FALSE(fs::exists(out));
  CHECK(io::read_state_file(s).state.pos == f.state.pos); // input untouched
}

TEST_CASE("a small sample compacts to equilibrium at 100 kPa within 1 % and resumes exactly",
          "[compact]") {
  Dir d("test_compact");
  const std::string s = sample(d), a = d / "a.h5", b = d / "b.h5";
  REQUIRE(run(s + " -o " + a + " --phi 20 --threads 2") == 0);
  io::ReadOptions ro;
  ro.accept_kinds = {"compacted"};
  const io::StateFile fa = io::read_state_file(a, ro);
  for (const char* k : {"sigma_1", "sigma_2", "sigma_3"})
    CHECK(fa.summary.get(k) == Approx(100e3).epsilon(0.01));
  CHECK(fa.summary.get("unbalanced") < 0.01);
  CHECK(fa.summary.get("homogenised_vs_wall_mismatch") < 0.01);
  { // the one definition (measure::homogenised_vs_wall_mismatch) on the summary's stresses
    Mat3 sh = Mat3::Zero();
    Vec3 sw;
    for (int k = 0; k < 3; ++k) {
      sh(k, k) = fa.summary.get("sigma_h_" + std::to_string(k + 1));
      sw[k] = fa.summary.get("sigma_" + std::to_string(k + 1));
    }
    CHECK(fa.summary.get("homogenised_vs_wall_mismatch") ==
          measure::homogenised_vs_wall_mismatch(sh, sw));
    CHECK(!fa.summary.has("homogenised_vs_wall")); // the old name is not written any more
  }
  CHECK(fa.summary.get("phi_c") == 20.0);
  CHECK(fa.state.material.friction_deg == 35.0);
  const double e = fa.summary.get("e"), n = fa.summary.get("n");
  CHECK(n == Approx(e / (1 + e)).epsilon(1e-12));           // METHODS 3.4 identity
  CHECK(fa.summary.get("e_c") == Approx(e).epsilon(1e-12)); // fc = 0
  CHECK(fa.provenance.inputs.size() == 1);
  CHECK(fa.provenance.inputs[0].sha256.size() == 64);
  // interrupted (equilibrium budget too small: error, checkpoint kept), then resumed
  const std::string blog = d / "budget.log";
  CHECK(run(s + " -o " + b + " --phi 20 --threads 2 --max-steps 500 --checkpoint-every 1000",
            blog) == 5);
  CHECK_FALSE(fs::exists(b));
  CHECK(fs::exists(b + ".checkpoint"));
  // the message says how to go on (what the next lines do)
  CHECK(slurp(blog).find("within the step budget of 500") != std::string::npos);
  CHECK(slurp(blog).find("the checkpoint " + b +
                         ".checkpoint is kept: the same command with a "
                         "larger --max-steps and --resume goes on from it") != std::string::npos);
  { // a budget used up before the first checkpoint: no checkpoint to name
    const std::string c = d / "c.h5", clog = d / "budget0.log";
    CHECK(run(s + " -o " + c + " --phi 20 --max-steps 500 --checkpoint-every 10000000", clog) == 5);
    CHECK_FALSE(fs::exists(c + ".checkpoint"));
    CHECK(slurp(clog).find("no checkpoint was written yet") != std::string::npos);
  }
  CHECK(run(s + " -o " + b + " --phi 20 --threads 1 --resume") == 2); // other options
  // resumed under the old option names with the default values: the same run
  REQUIRE(
      run(s + " -o " + b +
          " --phi 20 --threads 2 --resume --checkpoint-every 1000 --phi-shear 35 --stress 1e5") ==
      0);
  CHECK_FALSE(fs::exists(b + ".checkpoint"));
  const io::StateFile fb = io::read_state_file(b, ro);
  {
    // the value is recorded once, under the option's first name
    const auto pj = io::Json::parse(fb.provenance.parameters_json);
    CHECK(pj.at("friction") == "35");
    CHECK(pj.at("confining") == "1e5");
    CHECK_FALSE(pj.contains("phi-shear"));
    CHECK_FALSE(pj.contains("stress"));
  }
  CHECK(fb.state.pos == fa.state.pos);
  CHECK(fb.state.vel == fa.state.vel);
  CHECK(fb.state.box.lo == fa.state.box.lo);
  CHECK(fb.summary.get("steps") == fa.summary.get("steps"));
  CHECK(fb.summary.get("max_overlap_peak") == fa.summary.get("max_overlap_peak")); // carried
  REQUIRE(fb.state.contacts.size() == fa.state.contacts.size());
  bool same = true;
  for (std::size_t c = 0; c < fa.state.contacts.size(); ++c)
    same = same && fa.state.contacts[c].ft == fb.state.contacts[c].ft;
  CHECK(same);
  // --relative-density: e_max/e_min files of another sample or other settings are refused
  {
    io::StateFile lo = fa, hi = fa;
    hi.summary.set("e", fa.summary.get("e") + 0.1);
    const std::string emax = d / "emax.h5", emin = d / "emin.h5", o = d / "dr.h5";
    io::write_state_file(emin, lo);
    const std::string dr =
        s + " -o " + o + " --relative-density 0.5 --emax-file " + emax + " --emin-file " + emin;
    const std::string log = d / "dr.log";
    hi.summary.set("stress_target", 50e3); // compacted at another stress
    io::write_state_file(emax, hi);
    CHECK(run(dr, log) == 3);
    CHECK(slurp(log).find("--emax-file " + emax + ": summary stress_target = 50000") !=
          std::string::npos);
    hi.summary.set("stress_target", 100e3);
    hi.summary.set("servo_inertia", 0.0); // without the servo cap
    io::write_state_file(emax, hi);
    CHECK(run(dr, log) == 3);
    CHECK(slurp(log).find("summary servo_inertia = 0 but this run uses 0.001") !=
          std::string::npos);
    hi.summary.set("servo_inertia", fa.summary.get("servo_inertia"));
    CHECK(fa.summary.get("unbalanced_measure") == 2.0);
    hi.summary.values.erase("unbalanced_measure"); // an e file of the all-particle measure
    io::write_state_file(emax, hi);
    CHECK(run(dr, log) == 3);
    CHECK(slurp(log).find("older all-particle unbalanced force measure") != std::string::npos);
    hi.summary.set("unbalanced_measure", 2.0);
    hi.provenance.inputs[0].sha256 = std::string(64, '0'); // from another sample file
    io::write_state_file(emax, hi);
    CHECK(run(dr, log) == 3);
    CHECK(slurp(log).find("input SHA-256 differs") != std::string::npos);
    CHECK_FALSE(fs::exists(o));
  }
  // the file passes the schema validator
  CHECK(test::validate(a) == 0);
}

TEST_CASE("a small gap-graded sample (Gr = 3, 15 coarse) compacts at phi_c = 35 deg", "[compact]") {
  // Regression: before the quasi-static cap on the servo speed (dem::Options::
  // servo_max_inertia) the walls closed this loose cloud at I ~ 1e-2 and the coarse
  // skeleton crushed a fine (overlap > 25 % of its radius, exit code 5).
  Dir d("test_compact");
  const std::string g = d / "g.h5", out = d / "c.h5";
  REQUIRE(test::run_tool("generate", "-o " + g + " --fc 0.2 --coarse 15 --seed 1") == 0);
  REQUIRE(run(g + " -o " + out + " --phi 35") == 0);
  io::ReadOptions ro;
  ro.accept_kinds = {"compacted"};
  const io::StateFile f = io::read_state_file(out, ro);
  for (const char* k : {"sigma_1", "sigma_2", "sigma_3"})
    CHECK(f.summary.get(k) == Approx(100e3).epsilon(0.01));
  CHECK(f.summary.get("unbalanced") < 0.01);
  // the cap is what keeps the largest transient overlap under the old 25 % limit:
  // without it (--servo-inertia 0) the same run peaks above it (measured 0.32 vs 0.20)
  const double capped = f.summary.get("max_overlap_peak");
  CHECK(capped < 0.25);
  CHECK(f.summary.get("max_overlap") <= capped);
  const std::string raw = d / "raw.h5";
  REQUIRE(run(g + " -o " + raw + " --phi 35 --servo-inertia 0") == 0);
  CHECK(io::read_state_file(raw, ro).summary.get("max_overlap_peak") > 0.25);
}
