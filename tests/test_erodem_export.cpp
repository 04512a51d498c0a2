// erodem-export: text round trip through generate --from-text, LAMMPS data, XDMF (in-place
// references, companion arrays, classes), Statoil files read back the way OpenPNM reads them,
// and refusals (exit code, nothing written).
#include "io/analysis_io.hpp"
#include "io/export.hpp"
#include "io/h5.hpp"
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include "test_porenet_fixtures.hpp"
#include "tool_runner.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

using namespace erodem;
using erodem::test::run_tool;
using erodem::test::slurp;
namespace fs = std::filesystem;

namespace {
std::vector<std::vector<std::string>> rows(const std::string& path) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(slurp(path));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<std::string> t;
    std::string w;
    while (ls >> w)
      t.push_back(w);
    out.push_back(t);
  }
  return out;
}

io::StateFile lattice_state() {
  const auto p = porenet_fixtures::fcc(2, 0.003);
  io::StateFile sf;
  sf.kind = "sheared";
  State& s = sf.state;
  s.resize(p.pos.size());
  for (std::size_t i = 0; i < p.pos.size(); ++i) {
    s.id[i] = std::int64_t(10 + 2 * i); // ids are not indices (as after an erosion)
    s.pos[i] = p.pos[i];
    s.radius[i] = p.radius[i];
    s.fraction[i] = i % 3 == 0 ? fine : coarse;
  }
  s.box.lo = p.lo;
  s.box.hi = p.hi;
  s.box.reference_size = p.hi - p.lo;
  s.time = 2.0;
  s.contacts.push_back({0, 1, 5.0, Vec3(0, 0.5, 0)});
  s.contacts.push_back({1, 2, 3.0, Vec3::Zero()});
  s.contacts.push_back({2, wall_code(0), 7.0, Vec3::Zero()}); // a wall contact: not a line
  sf.snapshots.push_back({"end", s});
  State early = s;
  early.time = 1.0;
  early.contacts.resize(1);
  sf.snapshots.push_back({"eps_0.0100", early});
  sf.provenance.tool = "test";
  return sf;
}
} // namespace

TEST_CASE("erodem-export text: exact round trip through generate --from-text", "[erodem-export]") {
  const std::string d = test::temp_dir("export_text");
  REQUIRE(run_tool("generate", "-o " + d + "/g.h5 --fc 0.2 --coarse 5 --seed 3") == 0);
  REQUIRE(run_tool("erodem-export", d + "/g.h5 --format text -o " + d + "/g.txt") == 0);
  REQUIRE(run_tool("generate",
                   "-o " + d + "/back.h5 --from-text " + d + "/g.txt --fine-below-mm 2.5") == 0);
  const State a = io::read_state_file(d + "/g.h5").state;
  const State b = io::read_state_file(d + "/back.h5").state;
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(std::abs(b.radius[i] - a.radius[i]) <= 1e-12 * a.radius[i]);
    CHECK((b.pos[i] - a.pos[i]).norm() <= 1e-12 * a.pos[i].norm());
    CHECK(b.fraction[i] == a.fraction[i]);
  }
  // LAMMPS data: atom count, box and one atom exactly (id + 1, type, diameter, density, x y z)
  REQUIRE(run_tool("erodem-export", "-i " + d + "/g.h5 --format lammps -o " + d + "/g.data") == 0);
  const auto r = rows(d + "/g.data");
  CHECK(r[2] == std::vector<std::string>{std::to_string(a.size()), "atoms"});
  std::size_t k = 0;
  while (k < r.size() && !(r[k].size() >= 2 && r[k][0] == "Atoms"))
    ++k;
  REQUIRE(k + 2 < r.size());
  const auto& at = r[k + 2];
  REQUIRE(at.size() == 7);
  CHECK(std::stoll(at[0]) == a.id[0] + 1);
  CHECK(std::stoi(at[1]) == (a.fraction[0] == fine ? 2 : 1));
  CHECK(std::stod(at[2]) == 2 * a.radius[0]);
  CHECK(std::stod(at[4]) == a.pos[0].x());
  CHECK(std::stod(r[5][0]) == a.box.lo.x());
  fs::remove_all(d);
}

TEST_CASE("erodem-export xdmf: in-place references, contact lines by index, time series",
          "[erodem-export]") {
  const std::string d = test::temp_dir("export_xdmf");
  const io::StateFile sf = lattice_state();
  io::write_state_file(d + "/s.h5", sf);
  // an analysis-like file with classes for the final state (ids of half the particles)
  {
    h5::File a = h5::File::create(d + "/a.h5");
    a.attr("/", "schema", io::analysis_schema);
    a.group("/analyses/final/particles");
    std::vector<std::int64_t> id;
    std::vector<std::uint8_t> cl;
    for (std::size_t i = 0; i < sf.state.size(); i += 2) {
      id.push_back(sf.state.id[i]);
      cl.push_back(std::uint8_t(i % 3));
    }
    a.write("/analyses/final/particles/id", id);
    a.write("/analyses/final/particles/class", cl);
  }
  REQUIRE(run_tool("erodem-export", d + "/s.h5 -o " + d + "/s.xdmf --analysis " + d + "/a.h5") ==
          0);
  const std::string x = slurp(d + "/s.xdmf");
  CHECK(x.find("CollectionType=\"Temporal\"") != std::string::npos);
  CHECK(x.find("s.h5:/snapshots/eps_0.0100/particles/all/position") != std::string::npos);
  CHECK(x.find("s.h5:/particles/all/radius") != std::string::npos);
  // chronological: the 1 s snapshot, then the final state (`end`, the same state, left out)
  CHECK(x.find("eps_0.0100") < x.find("Name=\"final\""));
  CHECK(x.find("Name=\"end\"") == std::string::npos);
  h5::File c = h5::File::open_read(d + "/s.xdmf.h5");
  // frame 1 = the final state: two particle-particle contacts (the wall contact is left out)
  const auto pairs = c.read_int64("/frames/1/contact_pairs", {2, 2});
  CHECK(pairs == std::vector<std::int64_t>{0, 1, 1, 2});
  CHECK(c.read_double("/frames/1/normal_force") == std::vector<double>{5.0, 3.0});
  CHECK(c.read_double("/frames/1/tangential_force")[0] == Approx(0.5));
  CHECK(c.read_int64("/frames/0/contact_pairs", {1, 2}).size() == 2); // eps_0.0100: one contact
  const auto cls = c.read_uint8("/frames/1/class", {sf.state.size()});
  for (std::size_t i = 0; i < cls.size(); ++i)
    CHECK(int(cls[i]) == (i % 2 == 0 ? int(i % 3) : 3)); // 3: not in the analysis
  CHECK_FALSE(c.exists("/frames/0/class"));              // no analysis of that snapshot
  CHECK(test::validate(d + "/s.xdmf.h5") == 0);
  const auto corners = c.read_double("/frames/1/box_corners", {8, 3});
  CHECK(corners[0] == sf.state.box.lo.x());
  CHECK(corners[18] == sf.state.box.hi.x()); // corner 6 = (hi, hi, hi)
  fs::remove_all(d);
}

TEST_CASE("erodem-export openpnm: Statoil files read back as OpenPNM reads them",
          "[erodem-export]") {
  const std::string d = test::temp_dir("export_pnm");
  const io::StateFile sf = lattice_state();
  io::write_state_file(d + "/s.h5", sf);
  REQUIRE(run_tool("build-porenet", "-i " + d + "/s.h5 -o " + d + "/n.h5") == 0);
  REQUIRE(run_tool("erodem-export", d + "/n.h5 --format openpnm --axis 1 -o " + d + "/n") == 0);
  const io::PorenetFile net = io::read_porenet_file(d + "/n.h5");
  const auto n1 = rows(d + "/n_node1.dat"), n2 = rows(d + "/n_node2.dat");
  const auto l1 = rows(d + "/n_link1.dat"), l2 = rows(d + "/n_link2.dat");
  const std::size_t np = net.graph.pores.size();
  REQUIRE(std::stoul(n1[0][0]) == np);
  REQUIRE(n1.size() == np + 1);
  REQUIRE(n2.size() == np);
  // link1: one header line (the throat count), rows idx pore1 pore2 radius G length
  const std::size_t nt = std::stoul(l1[0][0]);
  REQUIRE(l1.size() == nt + 1);
  REQUIRE(l2.size() == nt);
  std::map<std::pair<long, long>, double> throat_radius;
  int inlets = 0, outlets = 0;
  for (std::size_t t = 1; t <= nt; ++t) {
    REQUIRE(l1[t].size() == 6);
    REQUIRE(l2[t - 1].size() == 8);
    const long a = std::stol(l1[t][1]), b = std::stol(l1[t][2]);
    CHECK(std::stol(l2[t - 1][1]) == a);
    CHECK(std::stol(l2[t - 1][2]) == b);
    inlets += b == -1;
    outlets += b == 0;
    throat_radius[{a, b}] = std::stod(l1[t][3]);
    CHECK(std::stod(l2[t - 1][5]) > 0); // a throat length OpenPNM can divide by
  }
  // every interior constriction is a throat (1-based pores) with its radius; boundary ones
  // on the x walls are inlets (-1, lower) and outlets (0, upper)
  int in_x = 0, out_x = 0;
  for (const auto& k : net.graph.constrictions) {
    if (k.pore_b >= 0) {
      auto it = throat_radius.find({k.pore_a + 1, k.pore_b + 1});
      REQUIRE(it != throat_radius.end());
      CHECK(it->second == Approx(k.radius).epsilon(1e-8));
    } else {
      in_x += wall_of_code(k.pore_b) == 0;
      out_x += wall_of_code(k.pore_b) == 1;
    }
  }
  CHECK(inlets == in_x);
  CHECK(outlets == out_x);
  CHECK(in_x > 0);
  // node1 rows: idx x y z Nc, Nc neighbours, inlet flag, outlet flag, Nc throats
  for (std::size_t i = 1; i <= np; ++i) {
    REQUIRE(n1[i].size() >= 6);
    const std::size_t nc = std::stoul(n1[i][4]);
    CHECK(n1[i].size() == 5 + 2 * nc + 2);
    CHECK(std::stod(n1[i][1]) == Approx(net.graph.pores[i - 1].centre.x() - net.meta.box_lo.x()));
    CHECK(std::stod(n2[i - 1][2]) == Approx(net.graph.pores[i - 1].radius).epsilon(1e-8));
  }
  // xdmf of the network: pores as points, constrictions as lines
  REQUIRE(run_tool("erodem-export", d + "/n.h5 -o " + d + "/n.xdmf") == 0);
  h5::File c = h5::File::open_read(d + "/n.xdmf.h5");
  CHECK(c.dims("/vertices")[0] == np);
  CHECK(c.dims("/constriction_pairs")[0] == net.graph.constrictions.size());
  CHECK(test::validate(d + "/n.xdmf.h5") == 0);
  fs::remove_all(d);
}

TEST_CASE("erodem-export refuses bad requests with an exit code and writes nothing",
          "[erodem-export]") {
  const std::string d = test::temp_dir("export_bad");
  io::write_state_file(d + "/s.h5", lattice_state());
  REQUIRE(run_tool("build-porenet", "-i " + d + "/s.h5 -o " + d + "/n.h5") == 0);
  const std::string o = d + "/out";
  CHECK(run_tool("erodem-export", d + "/s.h5 --format openpnm -o " + o) == 2); // a state
  CHECK(run_tool("erodem-export", d + "/n.h5 --format text -o " + o) == 2);    // a network
  CHECK(run_tool("erodem-export", d + "/s.h5 --format vtk -o " + o) == 2);     // no such format
  CHECK(run_tool("erodem-export", d + "/n.h5 --format openpnm --axis 4 -o " + o) == 2);
  CHECK(run_tool("erodem-export", d + "/s.h5 --format text --snapshot nope -o " + o) == 3);
  CHECK(run_tool("erodem-export", d + "/missing.h5 -o " + o) == 4);
  CHECK(run_tool("erodem-export", d + "/s.h5 --format text -o " + d + "/s.h5") == 2); // the input
  CHECK(run_tool("erodem-export", d + "/s.h5 -o " + d + "/nodir/x.xdmf") == 4);
  {
    h5::File f = h5::File::create(d + "/other.h5"); // HDF5, not erodem's
    f.attr("/", "schema", "someone.else");
  }
  CHECK(run_tool("erodem-export", d + "/other.h5 -o " + o) == 3);
  CHECK(run_tool("erodem-export", d + "/s.h5 -o " + o + " --analysis " + d + "/other.h5") == 3);
  for (const auto& e : fs::directory_iterator(d)) {
    const std::string n = e.path().filename().string();
    CHECK((n == "s.h5" || n == "n.h5" || n == "other.h5"));
  }
  fs::remove_all(d);
}
