// Tests of the analyze-micro tool: outputs of a state and of a shear file with
// snapshots, the schema validator, and bad inputs (no contacts, missing snapshot,
// wrong file kind, bad options) that must leave no output.
#include "io/analysis_io.hpp"
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include "lattice_fixture.hpp"
#include "stage/compaction.hpp"
#include "test_dem_util.hpp"
#include "tool_runner.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

using namespace erodem;
using Catch::Matchers::WithinRel;
using erodem::test::run_tool;
namespace fs = std::filesystem;

namespace {

/// the cubic lattice (tests/lattice_fixture.hpp), ids from 1000, at time 1.5 after 42 steps
State lattice(double R, Vec3 f, const std::vector<int>& fines = {13}) {
  State s = test::cubic_lattice(R, f, fines, 1000);
  s.time = 1.5;
  s.step = 42;
  return s;
}

void write(const std::string& path, const std::string& kind, const State& s,
           std::vector<io::Snapshot> snaps = {}, double qp_max = 0.75) {
  io::StateFile sf;
  sf.kind = kind;
  sf.state = s;
  sf.snapshots = std::move(snaps);
  sf.summary.set("qp_max", qp_max);
  sf.provenance.tool = "test";
  io::write_state_file(path, sf);
}

bool no_leftovers(const std::string& dir, const std::vector<std::string>& keep) {
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (std::find(keep.begin(), keep.end(), n) == keep.end())
      return false;
  }
  return true;
}

int validate(const std::string& file) {
  return test::validate(file);
}

/// validate.py's exit code, its report in `report`
int validate(const std::string& file, std::string& report) {
  const int rc = test::validate(file, file + ".report");
  report = test::slurp(file + ".report");
  return rc;
}

/// A copy of `from` edited with the HDF5 C API, its erodem checksum cleared (the 512-byte
/// user block zeroed: the file then reads as one from another program, so what the
/// validator and the reader say is about the edit, not the checksum).
void edited_copy(const std::string& from, const std::string& to,
                 const std::function<void(hid_t)>& edit) {
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  const hid_t f = H5Fopen(to.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  edit(f);
  H5Fclose(f);
  std::fstream b(to, std::ios::in | std::ios::out | std::ios::binary);
  const std::string zeros(512, '\0');
  b.write(zeros.data(), 512);
}

/// the H5MD unit of every dataset of an analysis (with particles) that has one
const std::vector<std::pair<std::string, std::string>> analysis_units = [] {
  std::vector<std::pair<std::string, std::string>> u{{"wall_stress", "Pa"}};
  for (const char* s :
       {"total", "CC", "CF", "FF", "wall", "interior", "strong", "weak", "skeleton", "loose",
        "fine_intrinsic", "coarse_intrinsic", "fine_partial", "coarse_partial"})
    u.emplace_back(std::string("stress/") + s, "Pa");
  for (const char* s : {"CC", "CF", "FF", "total"}) {
    u.emplace_back(std::string("fabric/") + s + "/H", "m");
    u.emplace_back(std::string("fabric/") + s + "/principal", "m");
  }
  u.emplace_back("particles/internal_moment", "N m");
  u.emplace_back("particles/mean_internal_moment", "N m");
  u.emplace_back("particles/particle_stress", "Pa");
  return u;
}();

} // namespace

TEST_CASE("analysis files carry H5MD units, the validator refuses a missing one, files without "
          "units and with the old mismatch name stay readable",
          "[analyze-micro][units]") {
  const auto d = test::temp_dir("am_units");
  write(d + "/c.h5", "compacted", lattice(0.004, Vec3(6, 3, 2)));
  REQUIRE(run_tool("analyze-micro", d + "/c.h5 -o " + d + "/a.h5", d + "/log") == 0);
  const std::string g = "/analyses/final/";
  {
    h5::File f = h5::File::open_read(d + "/a.h5");
    CHECK(f.attr_int("/", "units") == 1);
    for (const auto& [path, unit] : analysis_units) {
      INFO(path);
      CHECK(f.attr_string(g + path, "unit") == unit);
    }
    // dimensionless datasets and counts carry none (as in state files)
    for (const char* path : {"force_pdf/edges", "force_pdf/pdf", "particles/id",
                             "particles/n_contacts", "particles/n_strong", "particles/class"}) {
      INFO(path);
      CHECK(!f.has_attr(g + path, "unit"));
    }
    // the one definition of the mismatch (measure/stress.hpp) on the file's own tensors
    Mat3 total;
    const auto t = f.read_double(g + "stress/total", {3, 3});
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        total(i, j) = t[3 * i + j];
    const auto w = f.read_double(g + "wall_stress", {3});
    CHECK(f.attr_double(g, "homogenised_vs_wall_mismatch") ==
          measure::homogenised_vs_wall_mismatch(total, Vec3(w[0], w[1], w[2])));
    CHECK(!f.has_attr(g, "stress_mismatch"));
  }
  std::string report;
  CHECK(validate(d + "/a.h5", report) == 0);

  edited_copy(d + "/a.h5", d + "/nounit.h5", [&](hid_t f) {
    REQUIRE(H5Adelete_by_name(f, (g + "stress/CF").c_str(), "unit", H5P_DEFAULT) >= 0);
  });
  CHECK(validate(d + "/nounit.h5", report) == 1);
  CHECK(report.find("/analyses/final/stress/CF: unit attribute 'Pa' missing") != std::string::npos);

  // a file of before 2026-12-17: no units, no /@units, the mismatch called stress_mismatch
  const double mismatch =
      io::read_analysis_scalars(d + "/a.h5").values.at("final").at("homogenised_vs_wall_mismatch");
  edited_copy(d + "/a.h5", d + "/old.h5", [&](hid_t f) {
    REQUIRE(H5Adelete_by_name(f, "/", "units", H5P_DEFAULT) >= 0);
    for (const auto& pu : analysis_units)
      REQUIRE(H5Adelete_by_name(f, (g + pu.first).c_str(), "unit", H5P_DEFAULT) >= 0);
    REQUIRE(H5Arename_by_name(f, g.c_str(), "homogenised_vs_wall_mismatch", "stress_mismatch",
                              H5P_DEFAULT) >= 0);
  });
  CHECK(validate(d + "/old.h5", report) == 0);
  const auto now = io::read_analysis_scalars(d + "/a.h5").values.at("final");
  const auto old = io::read_analysis_scalars(d + "/old.h5").values.at("final");
  CHECK(old.size() == now.size() + 1); // stress_mismatch, and the same under the new name
  CHECK(old.at("stress_mismatch") == mismatch);
  CHECK(old.at("homogenised_vs_wall_mismatch") == mismatch);
  for (const char* k : {"p", "q", "e", "N", "n_CF", "alpha", "wall_s1"})
    CHECK(old.at(k) == now.at(k));
}

TEST_CASE("analyze-micro of a state file: values, summary, schema", "[analyze-micro]") {
  const auto d = test::temp_dir("am1");
  const double R = 0.004;
  const Vec3 f(6, 3, 2);
  write(d + "/c.h5", "compacted", lattice(R, f));
  REQUIRE(run_tool("analyze-micro", d + "/c.h5 -o " + d + "/a.h5", d + "/log") == 0);
  REQUIRE(fs::exists(d + "/a.h5"));
  REQUIRE(fs::exists(d + "/a.summary.json"));
  CHECK(no_leftovers(d, {"c.h5", "a.h5", "a.summary.json", "log"}));
  CHECK(validate(d + "/a.h5") == 0);

  const auto r = io::read_analysis_scalars(d + "/a.h5");
  CHECK(r.source_kind == "compacted");
  REQUIRE(r.labels == std::vector<std::string>{"final"});
  const auto& v = r.values.at("final");
  CHECK_THAT(v.at("p"), WithinRel((f[0] + f[1] + f[2]) / (12 * R * R), 1e-12));
  CHECK_THAT(v.at("wall_s1"), WithinRel(f[0] / (4 * R * R), 1e-12));
  CHECK_THAT(v.at("alpha"), WithinRel(1.0 / 27.0, 1e-12));
  CHECK(v.at("n_CC") == 48);
  CHECK(v.at("n_CF") == 6);
  CHECK(v.at("step") == 42);
  CHECK(v.at("time") == 1.5);
  CHECK(v.at("homogenised_vs_wall_mismatch") < 1e-12);
  CHECK(r.source_summary.at("qp_max") == 0.75);
  // the JSON summary: the same scalars, counts as integers, doubles to the last bit, NaN null
  const auto js = nlohmann::json::parse(test::slurp(d + "/a.summary.json"));
  CHECK(js.at("schema") == "erodem.analysis.summary");
  CHECK(js.at("source_kind") == "compacted");
  const auto& jf = js.at("analyses").at("final");
  CHECK(jf.at("step").is_number_integer());
  CHECK(jf.at("step") == 42);
  CHECK(jf.at("time") == 1.5);
  CHECK(jf.at("n_CC").is_number_integer());
  CHECK(jf.at("n_CC") == 48);
  CHECK(jf.at("p").get<double>() == v.at("p"));
  CHECK(jf.at("alpha").get<double>() == v.at("alpha"));
  for (const auto& [k, x] : v)
    CHECK((std::isfinite(x) ? jf.at(k).get<double>() == x : jf.at(k).is_null()));

  // per-particle datasets: the centre's mean internal moment 2 R (f1 + f2 + f3)
  auto h = h5::File::open_read(d + "/a.h5");
  const auto m = h.read_double("/analyses/final/particles/mean_internal_moment", {27});
  CHECK_THAT(m[13], WithinRel(2 * R * (f[0] + f[1] + f[2]), 1e-12));
  CHECK(h.read_int64("/analyses/final/particles/id", {27})[13] == 1013);
  h.close();

  SECTION("--no-particles and --summary") {
    REQUIRE(run_tool("analyze-micro",
                     d + "/c.h5 -o " + d + "/b.h5 --no-particles --summary " + d + "/b.json") == 0);
    CHECK(fs::exists(d + "/b.json"));
    CHECK(validate(d + "/b.h5") == 0);
    auto b = h5::File::open_read(d + "/b.h5");
    CHECK(!b.exists("/analyses/final/particles"));
  }
  SECTION("same input, same analysis values (deterministic)") {
    REQUIRE(run_tool("analyze-micro", d + "/c.h5 -o " + d + "/b.h5") == 0);
    const auto b = io::read_analysis_scalars(d + "/b.h5").values.at("final");
    REQUIRE(b.size() == v.size());
    for (const auto& [k, x] : v) {
      INFO(k);
      CHECK(((std::isnan(x) && std::isnan(b.at(k))) || x == b.at(k)));
    }
  }
}

TEST_CASE("analyze-micro of a shear file analyses every snapshot and the final state",
          "[analyze-micro]") {
  const auto d = test::temp_dir("am2");
  State peak = lattice(0.004, Vec3(6, 3, 3)), end = lattice(0.004, Vec3(5, 3, 3));
  peak.step = 1000;
  end.step = 2000;
  write(d + "/s.h5", "sheared", lattice(0.004, Vec3(5, 3, 3)),
        {io::Snapshot{"peak", peak}, io::Snapshot{"end", end}});
  REQUIRE(run_tool("analyze-micro", d + "/s.h5 -o " + d + "/a.h5") == 0);
  CHECK(validate(d + "/a.h5") == 0);
  auto r = io::read_analysis_scalars(d + "/a.h5");
  // snapshots in chronological order (by step), then the final state
  CHECK(r.labels == std::vector<std::string>{"peak", "end", "final"});
  CHECK(r.source_kind == "sheared");
  // q/p of the peak snapshot: sigma = f/(4R^2) per axis -> q/p = 3 (6 - 3)/(6 + 3 + 3)
  CHECK_THAT(r.values.at("peak").at("q_over_p"), WithinRel(0.75, 1e-12));
  CHECK_THAT(r.values.at("end").at("q_over_p"), WithinRel(6.0 / 11.0, 1e-12));

  REQUIRE(run_tool("analyze-micro", d + "/s.h5 -o " + d + "/b.h5 --snapshot peak") == 0);
  CHECK(io::read_analysis_scalars(d + "/b.h5").labels == std::vector<std::string>{"peak", "final"});
  REQUIRE(run_tool("analyze-micro", d + "/s.h5 -o " + d + "/c.h5 --final-only") == 0);
  CHECK(io::read_analysis_scalars(d + "/c.h5").labels == std::vector<std::string>{"final"});

  // a requested snapshot that is not there: exit 3, nothing written
  CHECK(run_tool("analyze-micro", d + "/s.h5 -o " + d + "/x.h5 --snapshot eps_0.05", d + "/log") ==
        3);
  CHECK(test::slurp(d + "/log").find("no snapshot 'eps_0.05'") != std::string::npos);
  CHECK(!fs::exists(d + "/x.h5"));
  CHECK(!fs::exists(d + "/x.summary.json"));
}

TEST_CASE("analyze-micro bad inputs: clear errors, no output", "[analyze-micro]") {
  const auto d = test::temp_dir("am3");
  State fresh = lattice(0.004, Vec3(1, 1, 1));
  fresh.contacts.clear();
  write(d + "/fresh.h5", "sample", fresh);
  write(d + "/c.h5", "compacted", lattice(0.004, Vec3(1, 1, 1)));
  const std::string o = " -o " + d + "/x.h5";
  const std::vector<std::string> keep{"fresh.h5", "c.h5", "log", "a.h5", "a.summary.json"};

  CHECK(run_tool("analyze-micro", d + "/fresh.h5" + o, d + "/log") == 3);
  CHECK(test::slurp(d + "/log").find("no contacts") != std::string::npos);
  CHECK(no_leftovers(d, keep));

  // a snapshot without contacts inside a shear file: the whole run fails
  write(d + "/s.h5", "sheared", lattice(0.004, Vec3(1, 1, 1)), {io::Snapshot{"eps_0", fresh}});
  CHECK(run_tool("analyze-micro", d + "/s.h5" + o, d + "/log") == 3);
  CHECK(test::slurp(d + "/log").find("snapshot 'eps_0'") != std::string::npos);
  fs::remove(d + "/s.h5");
  CHECK(no_leftovers(d, keep));

  // wrong kind of file: an analysis file given as the input
  REQUIRE(run_tool("analyze-micro", d + "/c.h5 -o " + d + "/a.h5") == 0);
  CHECK(run_tool("analyze-micro", d + "/a.h5" + o, d + "/log") == 3);
  CHECK(test::slurp(d + "/log").find("not a state file") != std::string::npos);
  // not HDF5 at all
  {
    std::ofstream t(d + "/text.h5");
    t << "hello";
  }
  CHECK(run_tool("analyze-micro", d + "/text.h5" + o) == 3);
  fs::remove(d + "/text.h5");
  CHECK(run_tool("analyze-micro", d + "/missing.h5" + o) == 4);
  CHECK(no_leftovers(d, keep));

  // options
  const std::string in = d + "/c.h5";
  CHECK(run_tool("analyze-micro", in) == 2); // no --output
  CHECK(run_tool("analyze-micro", in + o + " --pdf-bins 0") == 2);
  CHECK(run_tool("analyze-micro", in + o + " --pdf-bins 1000000000") == 2); // GSL aborted
  CHECK(run_tool("analyze-micro", in + o + " --pdf-xmax -1") == 2);
  CHECK(run_tool("analyze-micro", in + o + " --floating-share 2") == 2);
  CHECK(run_tool("analyze-micro", in + o + " --final-only --snapshot x") == 2);
  CHECK(run_tool("analyze-micro", in + o + " --no-such-option") == 2);
  CHECK(run_tool("analyze-micro", in + " -o /nonexistent_dir_q/x.h5") == 4); // I/O
  CHECK(run_tool("analyze-micro", in + " -o " + d) == 4);                    // a directory
  CHECK(run_tool("analyze-micro", in + " -o " + in) == 2); // would overwrite the input
  CHECK(run_tool("analyze-micro", "--help") == 0);
  CHECK(no_leftovers(d, keep));
  // the input is untouched
  CHECK(io::read_state_file(in).state.contacts.size() == 108);
}

TEST_CASE("rev-stats: C_v across replicate sets, study relation, refit", "[rev-stats]") {
  const auto d = test::temp_dir("rev1");
  // three sets of two replicates: box enlarged by `gap` (porosity, L/D), fines, (q/p)_max
  struct Rep {
    double gap;
    std::vector<int> fines;
    double qp;
  };
  const std::vector<std::vector<Rep>> sets = {
      {{0.00, {13}, 0.70}, {0.02, {13}, 0.74}},
      {{0.05, {13, 0}, 0.60}, {0.08, {13, 0}, 0.66}},
      {{0.10, {13, 0, 26, 4}, 0.50}, {0.11, {13, 0, 26, 4}, 0.52}}};
  std::string args;
  int k = 0;
  for (const auto& set : sets) {
    args += " --set";
    for (const auto& r : set) {
      State s = lattice(0.004, Vec3(3, 2, 2), r.fines);
      s.box.hi *= 1.0 + r.gap;
      const std::string st = d + "/s" + std::to_string(k) + ".h5",
                        an = d + "/a" + std::to_string(k) + ".h5";
      write(st, "sheared", s, {}, r.qp);
      REQUIRE(run_tool("analyze-micro", st + " -o " + an) == 0);
      args += " " + an;
      ++k;
    }
  }
  REQUIRE(run_tool("rev-stats", args + " -o " + d + "/rev.csv", d + "/log") == 0);
  const std::string log = test::slurp(d + "/log");
  CHECK(log.find("refit of C_v(max) on 3 sets") != std::string::npos);
  CHECK(log.find("as many sets as coefficients") != std::string::npos); // 3 sets, 3 coefficients
  const std::string csv = test::slurp(d + "/rev.csv");
  // header + 3 rows; row 1: C_v of (q/p)_max {0.70, 0.74} = 100 (0.04/sqrt 2)/0.72
  std::istringstream in(csv);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  auto column = [](const std::string& line, int c) {
    std::istringstream ls(line);
    std::string cell;
    for (int i = 0; i <= c; ++i)
      std::getline(ls, cell, ',');
    return std::stod(cell);
  };
  CHECK(header.rfind("set,n,L_over_D_max", 0) == 0);
  CHECK(column(row, 1) == 2);
  CHECK_THAT(column(row, 11), WithinRel(100 * 0.04 / std::sqrt(2.0) / 0.72, 1e-5));
  CHECK_THAT(column(row, 2), WithinRel(3 * 1.01, 1e-5)); // L/D_max = 6R (1 + gap) / 2R
  CHECK_THAT(column(row, 3), WithinRel(100.0 / 27.0, 1e-5));
  // C_v of the study's Gr = 3 relation at this set's L/D and fc
  CHECK_THAT(column(row, 13), WithinRel(-2.0 * 3.03 - 0.196 * 100.0 / 27.0 + 21.8, 1e-5));

  SECTION("--sets-csv: the sets read back from the CSV give the same table and refit") {
    REQUIRE(run_tool("rev-stats", "--sets-csv " + d + "/rev.csv -o " + d + "/rev2.csv",
                     d + "/log2") == 0);
    const std::string log2 = test::slurp(d + "/log2");
    CHECK(log2.find("refit of C_v(max) on 3 sets") != std::string::npos);
    // the refit line's coefficients are those of the analysis files' run, to the CSV's digits
    auto refit_line = [](const std::string& l) {
      const auto p = l.find("refit of C_v");
      return l.substr(p, l.find('\n', p) - p);
    };
    CHECK(refit_line(log2).substr(0, 40) == refit_line(log).substr(0, 40));
    std::istringstream a(csv), b(test::slurp(d + "/rev2.csv"));
    std::string la, lb;
    std::getline(a, la);
    std::getline(b, lb);
    CHECK(la == lb); // the header
    int rows = 0;
    while (std::getline(a, la)) {
      REQUIRE(std::getline(b, lb));
      for (int c = 0; c < 17; ++c) // every column, to the 6 digits the CSV keeps
        CHECK_THAT(column(lb, c), WithinRel(column(la, c), 2e-5));
      ++rows;
    }
    CHECK(rows == 3);
    CHECK_FALSE(std::getline(b, lb));
    // with --set sets first: 2 + 3 sets, more points than coefficients
    REQUIRE(run_tool("rev-stats",
                     "--set " + d + "/a0.h5 " + d + "/a1.h5 --set " + d + "/a2.h5 " + d +
                         "/a3.h5 --sets-csv " + d + "/rev.csv",
                     d + "/log3") == 0);
    const std::string log3 = test::slurp(d + "/log3");
    CHECK(log3.find("refit of C_v(max) on 5 sets") != std::string::npos);
    CHECK(log3.find("as many sets as coefficients") == std::string::npos);
  }

  SECTION("--sets-csv: bad CSVs") {
    auto put = [&](const std::string& name, const std::string& text) {
      std::ofstream(d + "/" + name) << text;
      return d + "/" + name;
    };
    const std::string good = row;
    const std::string header_line = header + "\n";
    CHECK(run_tool("rev-stats", "--sets-csv " + d + "/none.csv") == 4);
    CHECK(run_tool("rev-stats", "--sets-csv " + put("h.csv", "set,n\n" + good + "\n"),
                   d + "/logh") == 3);
    CHECK(test::slurp(d + "/logh").find("h.csv: line 1") != std::string::npos);
    CHECK(run_tool("rev-stats", "--sets-csv " + put("e.csv", "")) == 3);
    CHECK(run_tool("rev-stats", "--sets-csv " + put("o.csv", header_line)) == 3);
    CHECK(run_tool("rev-stats", "--sets-csv " + put("w.csv", header_line + good + ",1\n")) == 3);
    CHECK(run_tool("rev-stats",
                   "--sets-csv " + put("x.csv", header_line + "1,5,abc" +
                                                    good.substr(good.find(',', 4)) + "\n"),
                   d + "/logx") == 3);
    CHECK(test::slurp(d + "/logx").find("x.csv:2: column") != std::string::npos);
    CHECK(run_tool("rev-stats",
                   "--sets-csv " + put("n.csv", header_line + "1,1" + good.substr(3) + "\n")) == 3);
    CHECK(run_tool("rev-stats", "--cv-admissible 2") == 2); // neither --set nor --sets-csv
  }

  SECTION("bad inputs") {
    CHECK(run_tool("rev-stats", "--set " + d + "/a0.h5") == 2);                 // one replicate
    CHECK(run_tool("rev-stats", "--set " + d + "/a0.h5 " + d + "/s1.h5") == 3); // a state file
    CHECK(run_tool("rev-stats", "--set " + d + "/a0.h5 " + d + "/a1.h5 --label peak") == 3);
    CHECK(run_tool("rev-stats", "--set " + d + "/a0.h5 " + d + "/nope.h5") == 4);
    CHECK(run_tool("rev-stats", "--set " + d + "/a0.h5 " + d + "/a1.h5 --fit-quantity e") == 2);
    CHECK(run_tool("rev-stats", "--set " + d + "/a0.h5 " + d + "/a1.h5 --cv-admissible 0") == 2);
  }
}

TEST_CASE("rev-stats --sets-csv: the committed sets of the size study", "[rev-stats]") {
  // pipeline/rev/sets.csv: seven sets of five replicates (README "Sample size (REV)")
  const std::string csv = std::string(ERODEM_SOURCE_DIR) + "/pipeline/rev/sets.csv";
  const auto sets = io::read_rev_sets_csv(csv);
  REQUIRE(sets.size() == 7);
  for (const auto& s : sets) {
    CHECK(s.n == 5);
    CHECK(s.L_over_D > 2.4);
    CHECK((s.fc_percent == 20 || s.fc_percent == 30));
  }
  const auto d = test::temp_dir("rev3");
  REQUIRE(run_tool("rev-stats", "--sets-csv " + csv, d + "/log") == 0);
  CHECK(test::slurp(d + "/log").find("refit of C_v(max) on 7 sets") != std::string::npos);
}

TEST_CASE("rev-stats --shear-set: porosity of the compacted samples and (q/p)_max of their shears",
          "[rev-stats]") {
  const auto d = test::temp_dir("rev2");
  // two replicates: compacted states (their analysis: porosity, N_C^CC) and the shear files
  // made from them (their summary: (q/p)_max); the compacted files' own qp_max is a decoy
  const std::vector<double> gap = {0.00, 0.02}, qp = {0.70, 0.74};
  std::string set = " --set", shears = " --shear-set";
  for (int k = 0; k < 2; ++k) {
    State s = lattice(0.004, Vec3(3, 2, 2), {13});
    s.box.hi *= 1.0 + gap[k];
    const std::string c = d + "/c" + std::to_string(k) + ".h5",
                      a = d + "/a" + std::to_string(k) + ".h5",
                      sh = d + "/sh" + std::to_string(k) + ".h5";
    write(c, "compacted", s, {}, 9.0);
    REQUIRE(run_tool("analyze-micro", c + " -o " + a) == 0);
    io::StateFile sf;
    sf.kind = "sheared";
    sf.state = s;
    sf.summary.set("qp_max", qp[k]);
    sf.provenance.tool = "test";
    sf.provenance.inputs = {io::input_ref(c)};
    io::write_state_file(sh, sf);
    set += " " + a;
    shears += " " + sh;
  }
  REQUIRE(run_tool("rev-stats", set + shears + " -o " + d + "/rev.csv", d + "/log") == 0);
  std::istringstream in(test::slurp(d + "/rev.csv"));
  std::string header, row, cell;
  std::getline(in, header);
  std::getline(in, row);
  std::istringstream ls(row);
  std::vector<double> col;
  while (std::getline(ls, cell, ','))
    col.push_back(std::stod(cell));
  REQUIRE(col.size() > 11);
  CHECK_THAT(col[10], WithinRel(0.72, 1e-12)); // mean (q/p)_max of the shears, not 9
  CHECK_THAT(col[11], WithinRel(100 * 0.04 / std::sqrt(2.0) / 0.72, 1e-5));
  CHECK(col[6] < 1.0); // porosity of the compacted states

  SECTION("a shear not made from the analysed state, or sets that do not pair") {
    // sh1 was sheared from c1, not from c0
    CHECK(run_tool("rev-stats",
                   "--set " + d + "/a0.h5 " + d + "/a1.h5 --shear-set " + d + "/sh1.h5 " + d +
                       "/sh0.h5",
                   d + "/log2") == 3);
    CHECK(test::slurp(d + "/log2").find("was not sheared from the state") != std::string::npos);
    CHECK(run_tool("rev-stats",
                   "--set " + d + "/a0.h5 " + d + "/a1.h5 --shear-set " + d + "/sh0.h5") == 2);
    CHECK(run_tool("rev-stats", set + shears + " --shear-set " + shears.substr(12)) == 2);
    // a compacted file where a shear is expected
    CHECK(run_tool("rev-stats", "--set " + d + "/a0.h5 " + d + "/a1.h5 --shear-set " + d +
                                    "/c0.h5 " + d + "/c1.h5") == 3);
  }
}

TEST_CASE("analyze-micro of a real shear file (compacted by lib/dem, sheared by the shear tool)",
          "[analyze-micro][shear]") {
  const auto d = test::temp_dir("am4");
  State s = test::random_cloud(5, 0.8e-3, 1.2e-3, 3.0e-3, 11, 0.3, 0.4e-3);
  s.material.friction_deg = 20;
  dem::Simulation sim(s);
  REQUIRE(test::compact_small(sim).converged);
  io::StateFile sf;
  sf.kind = "compacted";
  sf.state = sim.state();
  sf.provenance.tool = "test";
  io::write_state_file(d + "/c.h5", sf);
  // a fast (not quasi-static: --force) short shear, only to get a real shear file
  REQUIRE(run_tool("shear",
                   "-i " + d + "/c.h5 -o " + d +
                       "/sh.h5 --strain-rate 2 --force "
                       "--final-strain 0.004 --record-every 0.001 --snapshot-at 0.002 "
                       "--threads 1",
                   d + "/shear.log") == 0);
  const auto sh = io::read_state_file(d + "/sh.h5");
  REQUIRE(sh.kind == "sheared");
  REQUIRE(!sh.snapshots.empty());
  REQUIRE(run_tool("analyze-micro", d + "/sh.h5 -o " + d + "/a.h5", d + "/log") == 0);
  CHECK(validate(d + "/a.h5") == 0);
  const auto r = io::read_analysis_scalars(d + "/a.h5");
  CHECK(r.labels.size() == sh.snapshots.size() + 1);
  CHECK(r.labels.back() == "final");
  CHECK(r.source_summary.count("qp_max") == 1);
  for (const auto& l : r.labels) {
    INFO(l);
    const auto& v = r.values.at(l);
    CHECK(v.at("N") == double(sh.state.size()));
    CHECK(v.at("p") > 0.0);
    CHECK(std::isfinite(v.at("q_over_p")));
    // partial stresses add up to the homogenised stress (exact identity)
    CHECK_THAT(v.at("p_F_partial") + v.at("p_C_partial"), WithinRel(v.at("p"), 1e-10));
    CHECK_THAT(v.at("p_strong") + v.at("p_weak"), WithinRel(v.at("p_interior"), 1e-10));
  }
}
