// Tests of the shear tool (METHODS 3.3): a short drained triaxial run of a small sample.
#include "io/state_io.hpp"
#include "measure/contact_geometry.hpp"
#include "tool_runner.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>

using namespace erodem;
using erodem::test::run_tool;
namespace fs = std::filesystem;

namespace {
/// generate + compact a small sample once per test process
const std::string& compacted() {
  static std::string path = [] {
    auto d = test::temp_dir("shear_fixture");
    REQUIRE(run_tool("generate", "-o " + d + "/s.h5 --coarse 4 --fc 0.2 --seed 3") == 0);
    REQUIRE(run_tool("compact", d + "/s.h5 -o " + d + "/c.h5 --phi 20", d + "/compact.log") == 0);
    return d + "/c.h5";
  }();
  return path;
}
const std::vector<double>& col(const io::StateFile& f, const std::string& n) {
  for (std::size_t i = 0; i < f.series.names.size(); ++i)
    if (f.series.names[i] == n)
      return f.series.columns[i];
  FAIL("no column " << n);
  throw;
}
} // namespace

TEST_CASE("a short triaxial run holds the lateral stress and the strain rate", "[shear]") {
  auto d = test::temp_dir("shear1");
  const double rate = 0.5; // 1/s: inertia number ~ 1e-4 for mm grains at 100 kPa
  REQUIRE(run_tool("shear",
                   "-i " + compacted() + " -o " + d +
                       "/sh.h5 --strain-rate 0.5 --final-strain 0.01 "
                       "--record-every 0.0005 --snapshot-at 0.005",
                   d + "/log") == 0);
  auto f = io::read_state_file(d + "/sh.h5", {true, {"sheared"}});
  const auto &e1 = col(f, "eps_1"), &t = col(f, "time"), &s2 = col(f, "s2"), &s3 = col(f, "s3");
  const auto &qp = col(f, "q_over_p"), &ph = col(f, "p_homogenised"), &p = col(f, "p");
  const auto& hw = col(f, "homogenised_vs_wall_mismatch");
  REQUIRE(e1.size() >= 15);
  CHECK(e1.back() >= 0.01);
  // strain rate: slope of eps_1(t), within 1 %
  CHECK((e1.back() - e1.front()) / (t.back() - t.front()) == Approx(rate).epsilon(0.01));
  // q/p at the start is about 0 (isotropic state): within the servo tolerance of 1 % + imbalance
  CHECK(std::abs(qp.front()) < 0.03);
  for (std::size_t i = 0; i < e1.size(); ++i) {
    INFO("row " << i << " eps_1 = " << e1[i]);
    CHECK(std::abs(s2[i] - 1e5) / 1e5 < 0.02); // lateral servo holds 100 kPa within 2 %
    CHECK(std::abs(s3[i] - 1e5) / 1e5 < 0.02);
    CHECK(std::abs(ph[i] - p[i]) / p[i] < 0.02); // homogenised vs wall stress within 2 %
    // METHODS 7's indicator per row: the per-axis mismatch, never below the p-based one
    CHECK(hw[i] < 0.02);
    CHECK(hw[i] >= std::abs(ph[i] - p[i]) / p[i] * (1 - 1e-12));
  }
  // the summary's indicator (the same name as compact's and analyze-micro's) is the max of the rows
  CHECK(f.summary.get("homogenised_vs_wall_mismatch") == *std::max_element(hw.begin(), hw.end()));
  CHECK(!f.summary.has("max_homogenised_mismatch"));
  // q/p rises under compression
  CHECK(*std::max_element(qp.begin(), qp.end()) > 0.1);
  CHECK(f.summary.get("qp_max") == Approx(*std::max_element(qp.begin(), qp.end())));
  CHECK(f.summary.get("servo_inertia") == 1e-3); // the default quasi-static cap, recorded
  // snapshots: the chosen strain, the peak and the end
  std::vector<std::string> labels;
  for (auto& s : f.snapshots)
    labels.push_back(s.label);
  CHECK(std::find(labels.begin(), labels.end(), "peak") != labels.end());
  CHECK(std::find(labels.begin(), labels.end(), "end") != labels.end());
  CHECK(std::find(labels.begin(), labels.end(), "eps_0.0050") != labels.end());
  CHECK(f.provenance.inputs.size() == 1);
}

TEST_CASE("shear stops at a target stress ratio and holds it", "[shear]") {
  auto d = test::temp_dir("shear2");
  REQUIRE(run_tool("shear",
                   "-i " + compacted() + " -o " + d +
                       "/eta.h5 --strain-rate 0.5 --final-strain 0.05 "
                       "--target-eta 0.3",
                   d + "/log") == 0);
  auto f = io::read_state_file(d + "/eta.h5");
  CHECK(f.summary.get("reached_target_eta") == 1.0);
  const Vec3 s = measure::wall_stress(f.state);
  CHECK(measure::deviator_stress(s) / measure::mean_stress(s) == Approx(0.3).margin(0.02));
}

TEST_CASE("shear refuses bad input with a clear error and writes nothing", "[shear]") {
  auto d = test::temp_dir("shear3");
  REQUIRE(run_tool("generate", "-o " + d + "/fresh.h5 --coarse 2 --fc 0.2") == 0);
  CHECK(run_tool("shear", "-i " + d + "/fresh.h5 -o " + d + "/x.h5") == 3);   // a fresh sample
  CHECK(run_tool("shear", "-i " + d + "/missing.h5 -o " + d + "/x.h5") == 4); // no such file
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --strain-rate 5000") ==
        2); // I > 1e-2
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --target-eta 4") == 2);
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --density-scaling 0.5") == 2);
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --servo-inertia -0.1") == 2);
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --servo-inertia 1") == 2);
  // refused, not ignored or dropped
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --friction -5") == 2);
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --friction 90") == 2);
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --snapshot-at -1") == 2);
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d +
                              "/x.h5 --final-strain 0.05 --snapshot-at 0.02 0.06") == 2);
  CHECK_FALSE(fs::exists(d + "/x.h5"));
  // a sheared file where a compacted state is expected
  REQUIRE(run_tool("shear", "-i " + compacted() + " -o " + d +
                                "/sh.h5 --strain-rate 0.5 --final-strain 0.002") == 0);
  CHECK(run_tool("shear", "-i " + d + "/sh.h5 -o " + d + "/x.h5") == 3);
  CHECK_FALSE(fs::exists(d + "/x.h5"));
  // METHODS 1.3: contacts too soft for the axial stress of a peak (4 sigma_3) are refused
  // before any step, and run with --force
  io::StateFile soft = io::read_state_file(compacted());
  soft.state.material.kn_over_d = 1e6;
  io::write_state_file(d + "/soft.h5", soft);
  CHECK(run_tool("shear", "-i " + d + "/soft.h5 -o " + d + "/x.h5 --strain-rate 0.5") == 2);
  CHECK_FALSE(fs::exists(d + "/x.h5"));
  CHECK(run_tool("shear", "-i " + d + "/soft.h5 -o " + d +
                              "/x.h5 --strain-rate 0.5 --final-strain 0.0005 --force") != 2);
}

TEST_CASE("an interrupted shear resumes from its checkpoint and ends in the same state",
          "[shear]") {
  auto d = test::temp_dir("shear4");
  const std::string args =
      "-i " + compacted() + " --strain-rate 0.5 --final-strain 0.02 --record-every 0.001 ";
  REQUIRE(run_tool("shear", args + "-o " + d + "/full.h5") == 0);
  // start, wait for the first checkpoint, kill the run
  const std::string bin = std::string(ERODEM_BIN_DIR) + "/shear ";
  const std::string script =
      "(" + bin + args + "-o " + d +
      "/res.h5 --checkpoint-every 2000 >/dev/null 2>&1 & pid=$!; "
      "while [ ! -f " +
      d +
      "/res.h5.checkpoint ] && kill -0 $pid 2>/dev/null; do sleep 0.02; done; "
      "kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null; true)";
  REQUIRE(std::system(("sh -c '" + script + "'").c_str()) == 0);
  REQUIRE(fs::exists(d + "/res.h5.checkpoint"));
  CHECK_FALSE(fs::exists(d + "/res.h5"));
  // other options: refused
  CHECK(run_tool("shear", "-i " + compacted() +
                              " --strain-rate 0.4 --final-strain 0.02 --record-every 0.001 -o " +
                              d + "/res.h5 --checkpoint-every 2000 --resume") == 2);
  REQUIRE(run_tool("shear", args + "-o " + d + "/res.h5 --checkpoint-every 2000 --resume",
                   d + "/resume.log") == 0);
  CHECK(test::slurp(d + "/resume.log").find("resuming from") != std::string::npos);
  CHECK_FALSE(fs::exists(d + "/res.h5.checkpoint"));
  auto a = io::read_state_file(d + "/full.h5"), b = io::read_state_file(d + "/res.h5");
  CHECK(a.state.pos == b.state.pos);
  CHECK(a.state.vel == b.state.vel);
  CHECK(col(a, "q_over_p") == col(b, "q_over_p"));
  CHECK(a.summary.get("qp_max") == b.summary.get("qp_max"));
  CHECK(a.summary.get("max_overlap_peak") == b.summary.get("max_overlap_peak")); // carried
  CHECK(a.series.names == b.series.names); // the columns in the same order
}

TEST_CASE("shear counts strains from the input's box and moves the wall at rate x that length",
          "[shear]") {
  auto d = test::temp_dir("shear5");
  const double rate = 0.5;
  REQUIRE(run_tool("shear",
                   "-i " + compacted() + " -o " + d +
                       "/sh.h5 --strain-rate 0.5 --final-strain 0.05 --record-every 0.005",
                   d + "/log") == 0);
  auto in = io::read_state_file(compacted());
  auto f = io::read_state_file(d + "/sh.h5", {true, {"sheared"}});
  const double L0 = in.state.box.size()[0], L = f.state.box.size()[0];
  // the input's box is the reference of every strain written, not the generated cloud's
  CHECK(in.state.box.reference_size != in.state.box.size()); // (compaction moved the walls)
  for (int k = 0; k < 3; ++k)
    CHECK(f.state.box.reference_size[k] == in.state.box.size()[k]);
  // shortened by 5 % of the input's length, to 1e-6 (the last step overshoots by rate dt)
  CHECK(std::abs(L / L0 - 0.95) < 1e-6);
  // strain rate from the box history: (L0 - L)/L0 over the simulated time of the stage
  const double t = f.state.time - in.state.time;
  CHECK((L0 - L) / L0 / t == Approx(rate).epsilon(0.01));
  const auto& e1 = col(f, "eps_1");
  CHECK(e1.back() == Approx((L0 - L) / L0).epsilon(1e-12));
}

TEST_CASE("a dense dilatant drained shear holds sigma_2 and sigma_3 within 2 % at every row",
          "[shear][dilatant]") {
  // 40 coarse, fc 0.3, densest compaction (phi_c = 0), 2 /s (I ~ 6e-4) to 8 %: its shear band
  // dilates one lateral axis at up to 8x the axial rate. The proportional servo with the
  // quasi-static cap let sigma_3 reach 156 kPa on this sample (56 %).
  auto d = test::temp_dir("shear_dilatant");
  REQUIRE(run_tool("generate", "-o " + d + "/s.h5 --coarse 40 --fc 0.3 --seed 3") == 0);
  REQUIRE(run_tool("compact", d + "/s.h5 -o " + d + "/c.h5 --phi 0 --threads 2",
                   d + "/compact.log") == 0);
  // the shear of this test: 2 /s to 8 %, with `more` options, to <d>/<name>.h5
  auto shear = [&](const std::string& name, const std::string& more) {
    REQUIRE(run_tool("shear",
                     "-i " + d + "/c.h5 -o " + d + "/" + name +
                         ".h5 --strain-rate 2 --final-strain 0.08 --record-every 1e-3 --threads 2" +
                         more,
                     d + "/" + name + ".log") == 0);
    return io::read_state_file(d + "/" + name + ".h5", {false, {"sheared"}});
  };
  auto f = shear("sh", "");
  const auto &e1 = col(f, "eps_1"), &s2 = col(f, "s2"), &s3 = col(f, "s3"), &ev = col(f, "eps_v");
  REQUIRE(e1.size() >= 80);
  for (std::size_t i = 0; i < e1.size(); ++i) {
    INFO("row " << i << " eps_1 = " << e1[i]);
    CHECK(std::abs(s2[i] - 1e5) / 1e5 < 0.02);
    CHECK(std::abs(s3[i] - 1e5) / 1e5 < 0.02);
  }
  CHECK(ev.back() < -0.03);                    // it is dilatant
  CHECK(f.summary.get("max_dilatancy") > 1.0); // strongly
  CHECK(f.summary.get("max_lateral_stress_error") < 0.02);
  CHECK(f.summary.get("max_lateral_inertia_number") < 1e-2); // the walls stay quasi-static

  // --stop-past-peak: the same run, stopped at the first row 1 % past the largest q/p so far and
  // 2 % below it; its rows are the full run's first rows, bit for bit, and its peak the full
  // run's (this sample has one peak)
  auto g = shear("stop", " --stop-past-peak 0.01 --peak-drop 0.02");
  CHECK(g.summary.get("stopped_past_peak") == 1.0);
  CHECK_FALSE(g.summary.has("qp_residual")); // not measured: the run stopped early
  CHECK(f.summary.has("qp_residual"));
  CHECK_FALSE(f.summary.has("stopped_past_peak"));
  const std::size_t m = g.series.rows();
  REQUIRE(m < e1.size());
  REQUIRE(g.series.names == f.series.names);
  for (std::size_t c = 0; c < f.series.names.size(); ++c) {
    INFO("column " << f.series.names[c]);
    CHECK(std::equal(g.series.columns[c].begin(), g.series.columns[c].end(),
                     f.series.columns[c].begin()));
  }
  CHECK(g.summary.get("qp_max") == f.summary.get("qp_max"));
  CHECK(g.summary.get("eps_at_peak") == f.summary.get("eps_at_peak"));
  // the rule holds at the last row and at no earlier one
  const auto& qf = col(f, "q_over_p");
  double best = -1e300, eps_best = 0;
  for (std::size_t i = 0; i < m; ++i) {
    if (qf[i] > best) {
      best = qf[i];
      eps_best = e1[i];
    }
    const bool rule = e1[i] >= eps_best + 0.01 && qf[i] <= 0.98 * best;
    INFO("row " << i << " eps_1 = " << e1[i]);
    CHECK(rule == (i == m - 1));
  }
  char line[64];
  std::snprintf(line, sizeof line, "stopped past the peak at eps_1 = %.4f", e1[m - 1]);
  CHECK(test::slurp(d + "/stop.log").find(line) != std::string::npos);
  // a stop past the peak and a held target stress ratio exclude each other
  CHECK(run_tool("shear", "-i " + d + "/c.h5 -o " + d +
                              "/x.h5 --stop-past-peak 0.01 --target-eta 0.5") == 2);
  CHECK_FALSE(fs::exists(d + "/x.h5"));
  CHECK(run_tool("shear", "-i " + d + "/c.h5 -o " + d + "/x.h5 --peak-drop 0.1") == 2);
  CHECK_FALSE(fs::exists(d + "/x.h5"));
}

TEST_CASE("shear stops when the lateral stress strays beyond --max-lateral-error", "[shear]") {
  auto d = test::temp_dir("shear6");
  // a limit no real servo meets: the first row after the start exceeds it
  CHECK(run_tool("shear",
                 "-i " + compacted() + " -o " + d +
                     "/x.h5 --strain-rate 0.5 --final-strain 0.01 --max-lateral-error 1e-9",
                 d + "/log") == 5);
  CHECK(test::slurp(d + "/log").find("the lateral stress is not held") != std::string::npos);
  CHECK_FALSE(fs::exists(d + "/x.h5"));
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d + "/x.h5 --max-lateral-error -1") == 2);
  // --force keeps the run going (and writes it)
  CHECK(run_tool("shear", "-i " + compacted() + " -o " + d +
                              "/x.h5 --strain-rate 0.5 --final-strain 0.002 "
                              "--max-lateral-error 1e-9 --force") == 0);
  CHECK(fs::exists(d + "/x.h5"));
}
