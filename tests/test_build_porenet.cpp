// build-porenet tool: output on an FCC lattice, schema validation, bad input.
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include "test_porenet_fixtures.hpp"
#include "tool_runner.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <unistd.h>

using namespace erodem;
namespace fs = std::filesystem;

namespace {
const double R = 0.003;

fs::path tmpdir() {
  // removed at exit; made again where a test case has removed it
  static const fs::path d = test::temp_dir("test_build_porenet");
  fs::create_directories(d);
  return d;
}

int run(const std::string& args) {
  return test::run_tool("build-porenet", args);
}

io::StateFile state_of(const porenet_fixtures::Packing& p) {
  io::StateFile sf;
  sf.kind = "compacted";
  State& s = sf.state;
  s.resize(p.pos.size());
  for (std::size_t i = 0; i < p.pos.size(); ++i) {
    s.id[i] = static_cast<std::int64_t>(i);
    s.pos[i] = p.pos[i];
    s.radius[i] = p.radius[i];
    s.fraction[i] = coarse;
  }
  s.box.lo = p.lo;
  s.box.hi = p.hi;
  s.box.reference_size = p.hi - p.lo;
  sf.provenance.tool = "test";
  return sf;
}
} // namespace

TEST_CASE("build-porenet: FCC lattice file", "[build-porenet]") {
  const fs::path d = tmpdir();
  const std::string in = (d / "fcc.h5").string(), out = (d / "fcc_net.h5").string();
  io::write_state_file(in, state_of(porenet_fixtures::fcc(2, R)));
  REQUIRE(run("-i " + in + " -o " + out) == 0);
  const io::PorenetFile f = io::read_porenet_file(out);
  // 64 tetrahedral holes, 14 interior octahedra, 24 half and 24 quarter octahedra
  CHECK(f.graph.pores.size() == 126);
  CHECK(f.graph.tet_vert.size() == 192);
  int oct = 0;
  for (const auto& p : f.graph.pores)
    if (p.n_tets == 4) {
      ++oct;
      CHECK(p.radius == Approx((std::sqrt(2.0) - 1) * R).epsilon(1e-6));
    }
  CHECK(oct == 14);
  CHECK(f.meta.criterion == "new");
  CHECK(test::validate(out) == 0);
  for (const char* c : {"shire", "l1"}) {
    const std::string o2 = (d / (std::string(c) + ".h5")).string();
    REQUIRE(run("-i " + in + " -o " + o2 + " --criterion " + c) == 0);
    CHECK(io::read_porenet_file(o2).graph.pores.size() == 126);
  }
  fs::remove_all(d);
}

TEST_CASE("build-porenet: bad input gives a clear error, an exit code and no file",
          "[build-porenet]") {
  const fs::path d = tmpdir();
  const std::string out = (d / "net.h5").string();
  auto bad = [&](const porenet_fixtures::Packing& p, const std::string& extra, int code,
                 io::StateFile* sfp = nullptr) {
    const std::string in = (d / "in.h5").string();
    io::write_state_file(in, sfp ? *sfp : state_of(p));
    CHECK(run("-i " + in + " -o " + out + " " + extra) == code);
    CHECK_FALSE(fs::exists(out));
  };
  porenet_fixtures::Packing p = porenet_fixtures::four_touching(R);
  SECTION("fewer than 4 particles") {
    p.pos.pop_back();
    p.radius.pop_back();
    bad(p, "", 3);
  }
  SECTION("all coplanar") {
    for (auto& x : p.pos)
      x.z() = 0;
    p.pos[3] = erodem::Vec3(4 * R, 4 * R, 0);
    porenet_fixtures::close_box(p);
    bad(p, "", 3);
  }
  SECTION("overlapping duplicates") {
    // erodem never writes such a state (io::validate_state): write a valid one, put
    // particle 4 on particle 1's centre with h5py, as a foreign program would, and clear
    // the content checksum (else that refuses the file first: h5::verify_checksum)
    const std::string in = (d / "in.h5").string();
    porenet_fixtures::Packing q = p;
    q.pos.push_back(p.pos[1] + erodem::Vec3(0, 0, 3 * R));
    q.radius.push_back(R);
    porenet_fixtures::close_box(q);
    io::write_state_file(in, state_of(q));
    const std::string py = "/usr/bin/python3 -c \"import h5py; f = h5py.File('" + in +
                           "', 'r+'); x = f['particles/all/position']; v = x[()]; v[4] = v[1]; "
                           "x[...] = v; f.close(); b = open('" +
                           in + "', 'r+b'); b.write(bytes(512))\"";
    REQUIRE(test::run_command(py) == 0);
    CHECK(run("-i " + in + " -o " + out) == 3);
    CHECK_FALSE(fs::exists(out));
  }
  SECTION("--skeleton-only without contacts") {
    bad(p, "--skeleton-only", 3);
  }
  SECTION("--skeleton-only with contacts but no skeleton") {
    io::StateFile sf = state_of(p);
    // equal normal forces: none exceeds the mean, so no contact is strong (METHODS 4)
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        sf.state.contacts.push_back({a, b, 1.0, erodem::Vec3::Zero()});
    bad(p, "--skeleton-only", 3, &sf);
  }
  SECTION("bad option") {
    bad(p, "--criterion nonsense", 2);
    // the library names the quantity, the tool its option
    const std::string in = (d / "in.h5").string(), log = (d / "log").string();
    CHECK(test::run_tool("build-porenet", "-i " + in + " -o " + out + " --optimizer x", log) == 2);
    CHECK(test::slurp(log).find("build-porenet: error: --optimizer 'x': not one of constrained, "
                                "study") != std::string::npos);
    CHECK(test::run_tool("build-porenet", "-i " + in + " -o " + out + " --criterion y", log) == 2);
    CHECK(test::slurp(log).find("build-porenet: error: --criterion 'y': not one of") !=
          std::string::npos);
  }
  SECTION("missing input") {
    CHECK(run("-i " + (d / "missing.h5").string() + " -o " + out) == 4);
    CHECK_FALSE(fs::exists(out));
  }
  fs::remove_all(d);
}
