// flow-porenet tool: k along the three axes of an FCC lattice's network (isotropic), the file
// validates, bad requests are refused with an exit code and write nothing.
#include "io/h5.hpp"
#include "io/state_io.hpp"
#include "test_porenet_fixtures.hpp"
#include "tool_runner.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

using namespace erodem;
using erodem::test::run_tool;
namespace fs = std::filesystem;

namespace {
void write_packing(const std::string& path, const porenet_fixtures::Packing& p) {
  io::StateFile sf;
  sf.kind = "compacted";
  sf.state.resize(p.pos.size());
  for (std::size_t i = 0; i < p.pos.size(); ++i) {
    sf.state.id[i] = std::int64_t(i);
    sf.state.pos[i] = p.pos[i];
    sf.state.radius[i] = p.radius[i];
  }
  sf.state.box.lo = p.lo;
  sf.state.box.hi = p.hi;
  sf.state.box.reference_size = p.hi - p.lo;
  sf.provenance.tool = "test";
  io::write_state_file(path, sf);
}
void write_lattice(const std::string& path) {
  write_packing(path, porenet_fixtures::fcc(2, 0.003));
}
} // namespace

TEST_CASE("flow-porenet: k of an FCC lattice is the same along x, y and z", "[flow-porenet]") {
  const std::string d = test::temp_dir("flow_porenet");
  write_lattice(d + "/s.h5");
  REQUIRE(run_tool("build-porenet", "-i " + d + "/s.h5 -o " + d + "/n.h5") == 0);
  REQUIRE(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/f.h5 --axis 1 2 3 --p-inlet 2") == 0);
  h5::File f = h5::File::open_read(d + "/f.h5");
  const double kx = f.attr_double("/axis1", "permeability");
  CHECK(kx > 0);
  CHECK(f.attr_double("/axis2", "permeability") == Approx(kx).epsilon(1e-9));
  CHECK(f.attr_double("/axis3", "permeability") == Approx(kx).epsilon(1e-9));
  CHECK(f.attr_double("/axis1", "max_imbalance") < 1e-10);
  CHECK(f.attr_double("/axis1", "inflow") ==
        Approx(f.attr_double("/axis1", "outflow")).epsilon(1e-10));
  CHECK(test::validate(d + "/f.h5") == 0);
  // refusals: nothing written
  CHECK(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/x.h5 --p-inlet 0") == 2); // no gradient
  CHECK(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/x.h5 --axis 4") == 2);
  CHECK(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/x.h5 --axis 1 1") == 2);
  CHECK(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/x.h5 --p-inlet nan") == 2);
  CHECK(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/x.h5 --viscosity -1") == 2);
  CHECK(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/x.h5 --law darcy") == 2);
  CHECK(run_tool("flow-porenet", d + "/s.h5 -o " + d + "/x.h5") == 3); // a state, not a network
  CHECK(run_tool("flow-porenet", d + "/missing.h5 -o " + d + "/x.h5") == 4);
  CHECK(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/n.h5") == 2); // the input
  CHECK_FALSE(fs::exists(d + "/x.h5"));
  fs::remove_all(d);
}

TEST_CASE("flow-porenet: a sample too short for the default end bands is refused",
          "[flow-porenet]") {
  // one cube of 8 touching spheres: 4 R between the walls, exactly two default bands (the
  // largest diameter each)
  const std::string d = test::temp_dir("flow_porenet_short");
  write_packing(d + "/s.h5", porenet_fixtures::simple_cubic(1, 0.003));
  REQUIRE(run_tool("build-porenet", "-i " + d + "/s.h5 -o " + d + "/n.h5") == 0);
  CHECK(run_tool("flow-porenet", d + "/n.h5 -o " + d + "/x.h5") == 3);
  CHECK_FALSE(fs::exists(d + "/x.h5"));
  fs::remove_all(d);
}
