// METHODS 6.5 transport of detached fines: exact outcomes on simple cubic lattices,
// clogging logic, and the transport-fines tool (eroded state, fates file, bad input).
#include "io/h5.hpp"
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include "porenet/detach.hpp"
#include "porenet/transport.hpp"
#include "test_porenet_fixtures.hpp"
#include "tool_runner.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

using namespace erodem;
using namespace erodem::porenet;
namespace fs = std::filesystem;

namespace {
const double R = 0.003;
const double d_con = 2 * (std::sqrt(2.0) - 1) * R; // square constriction diameter (METHODS 6.4)

struct Scene {
  porenet_fixtures::Packing p;
  std::vector<std::uint8_t> skeleton, fines;
  std::vector<int> cube_i; // x index of each fine's cube
};

// simple cubic lattice of n^3 cubes with a fine of diameter d at every cube centre
Scene lattice_with_fines(int n, double d) {
  Scene s;
  s.p = porenet_fixtures::simple_cubic(n, R);
  s.skeleton.assign(s.p.pos.size(), 1);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        s.p.pos.emplace_back((2 * i + 1) * R, (2 * j + 1) * R, (2 * k + 1) * R);
        s.p.radius.push_back(d / 2);
        s.skeleton.push_back(0);
        s.cube_i.push_back(i);
      }
  s.fines.resize(s.skeleton.size());
  for (std::size_t i = 0; i < s.fines.size(); ++i)
    s.fines[i] = !s.skeleton[i];
  return s;
}

PoreGraph network(const Scene& s) {
  Options o;
  o.wall_lo = s.p.lo;
  o.wall_hi = s.p.hi;
  return graph_of(build_network(s.p.pos, s.p.radius, s.skeleton, o));
}
} // namespace

TEST_CASE("transport on a simple cubic lattice: exact fates", "[transport]") {
  const int n = 4;
  SECTION("fines smaller than the constriction all leave, path (2i+1)R") {
    const Scene s = lattice_with_fines(n, 0.95 * d_con);
    const PoreGraph g = network(s);
    REQUIRE(g.pores.size() == static_cast<std::size_t>(n * n * n));
    const TransportResult r = transport_fines(g, s.p.pos, s.p.radius, s.fines, {});
    REQUIRE(r.fates.size() == static_cast<std::size_t>(n * n * n));
    CHECK(r.n_eroded == n * n * n);
    for (const auto& f : r.fates) {
      CHECK(f.fate == eroded);
      const int i = s.cube_i[f.particle - (n + 1) * (n + 1) * (n + 1)];
      CHECK(f.moves == i + 1); // straight down the flow (-x), lateral faces are not downstream
      CHECK(f.path_length == Approx((2 * i + 1) * R).epsilon(1e-9));
    }
  }
  SECTION("the flux-weighted walk follows the flow: straight down its row, every fine out") {
    // the flow's end bands are the first and last layers of cubes (their hull faces): a fine
    // is eroded when it enters the outlet's layer, or at once when it starts there
    const Scene s = lattice_with_fines(n, 0.95 * d_con);
    const PoreGraph g = network(s);
    for (int dir : {-1, +1}) {
      TransportOptions o;
      o.weight = Weight::flux;
      o.direction = dir;
      o.box_lo = s.p.lo;
      o.box_hi = s.p.hi;
      o.band = R;
      const TransportResult r = transport_fines(g, s.p.pos, s.p.radius, s.fines, o);
      CHECK(r.n_eroded == n * n * n);
      for (const auto& f : r.fates) {
        const int i = s.cube_i[f.particle - (n + 1) * (n + 1) * (n + 1)];
        const int steps = dir < 0 ? i : n - 1 - i; // the flux along x only (uniform layers)
        CHECK(f.fate == eroded);
        CHECK(f.moves == steps);
        CHECK(f.path_length == Approx(2 * steps * R).margin(1e-12));
        if (steps == 0) {
          CHECK(f.exit_constriction == -1);
          continue;
        }
        // it enters the outlet layer through the constriction of its own row
        const Vec3 out = g.constrictions[std::size_t(f.exit_constriction)].centre;
        CHECK(std::abs(out.y() - s.p.pos[f.particle].y()) < 1e-9 * R);
        CHECK(std::abs(out.z() - s.p.pos[f.particle].z()) < 1e-9 * R);
      }
    }
  }
  SECTION("fines larger than the constriction are all blocked in their first pore") {
    const Scene s = lattice_with_fines(n, 1.05 * d_con);
    const PoreGraph g = network(s);
    for (Weight w : {Weight::area, Weight::size2}) {
      TransportOptions o;
      o.weight = w;
      const TransportResult r = transport_fines(g, s.p.pos, s.p.radius, s.fines, o);
      CHECK(r.n_blocked == n * n * n);
      CHECK(r.n_blocked_first_pore == n * n * n);
      for (const auto& f : r.fates) {
        CHECK(f.moves == 0);
        CHECK(f.final_pore == f.start_pore);
        // the pore holding the centre: the cube's centre is the pore centre
        CHECK((g.pores[f.start_pore].centre - s.p.pos[f.particle]).norm() < 1e-9 * R);
      }
      std::vector<Vec3> np;
      const auto place = place_blocked(g, s.p.pos, s.p.radius, r, s.p.lo, s.p.hi, np);
      for (auto x : place)
        CHECK(x == in_place);
    }
  }
  SECTION("flow along +y: the outlet is the upper y wall") {
    const Scene s = lattice_with_fines(n, 0.95 * d_con);
    TransportOptions o;
    o.axis = 1;
    o.direction = +1;
    const TransportResult r = transport_fines(network(s), s.p.pos, s.p.radius, s.fines, o);
    CHECK(r.n_eroded == n * n * n);
    for (const auto& f : r.fates) {
      const double y = s.p.pos[f.particle].y();
      CHECK(f.path_length == Approx(2 * n * R - y).epsilon(1e-9));
    }
  }
}

TEST_CASE("transport: a blocked particle that travelled is moved to its final pore",
          "[transport]") {
  // outlet layer (x = 0) of radius R, the others 0.9 R: inner constrictions are wider
  // (2(sqrt 2 - 0.9) R) than the outlet ones (2(sqrt 2 - 1) R)
  const int n = 3;
  Scene s = lattice_with_fines(n, 0.9 * R);
  for (std::size_t i = 0; i < s.skeleton.size(); ++i)
    if (s.skeleton[i] && s.p.pos[i].x() > R)
      s.p.radius[i] = 0.9 * R;
  std::vector<std::uint8_t> one(s.fines.size(), 0);
  int pick = -1; // the fine in the cube (2, 1, 1)
  for (std::size_t i = 0; i < s.p.pos.size(); ++i)
    if (s.fines[i] && (s.p.pos[i] - Vec3(5 * R, 3 * R, 3 * R)).norm() < 1e-9)
      pick = int(i);
  REQUIRE(pick >= 0);
  one[pick] = 1;
  const PoreGraph g = network(s);
  REQUIRE(g.pores.size() == 27);
  const TransportResult r = transport_fines(g, s.p.pos, s.p.radius, one, {});
  REQUIRE(r.fates.size() == 1);
  const ParticleFate& f = r.fates[0];
  CHECK(f.fate == blocked);
  CHECK(f.moves == 2);
  std::vector<Vec3> np;
  const auto place = place_blocked(g, s.p.pos, s.p.radius, r, s.p.lo, s.p.hi, np);
  // the other fines are still in place: the final pore (cube (0,1,1)) holds one at its
  // centre region, so the moved particle does not fit and is flagged
  CHECK(place[0] == flagged);
  // with the other fines gone it fits
  Scene alone = s;
  std::vector<Vec3> pos2;
  std::vector<double> rad2;
  for (std::size_t i = 0; i < s.p.pos.size(); ++i)
    if (s.skeleton[i] || int(i) == pick) {
      pos2.push_back(s.p.pos[i]);
      rad2.push_back(s.p.radius[i]);
    }
  TransportResult r2 = r;
  r2.fates[0].particle = static_cast<int>(pos2.size()) - 1;
  const auto place2 = place_blocked(g, pos2, rad2, r2, s.p.lo, s.p.hi, np);
  CHECK(place2[0] == moved);
  CHECK((np.back() - g.pores[f.final_pore].centre).norm() == 0.0);
  for (std::size_t i = 0; i + 1 < pos2.size(); ++i)
    CHECK((np.back() - pos2[i]).norm() >= rad2[i] + rad2.back());
}

TEST_CASE("transport: clogging closes the outlet to followers", "[transport]") {
  // one outlet-layer cube with a large and a small fine; the large one is blocked and
  // plugs the outlet constriction, so a small one processed after it is blocked too
  Scene s = lattice_with_fines(2, 0.1 * R);
  std::vector<std::uint8_t> det(s.p.pos.size(), 0);
  const int base = static_cast<int>(s.skeleton.size());
  s.p.pos.push_back(Vec3(R, R, R + 0.2 * R));
  s.p.radius.push_back(0.5 * 1.05 * d_con);
  s.p.pos.push_back(Vec3(R, R, R - 0.2 * R));
  s.p.radius.push_back(0.5 * 0.5 * d_con);
  s.skeleton.push_back(0);
  s.skeleton.push_back(0);
  det.resize(s.p.pos.size(), 0);
  det[base] = det[base + 1] = 1;
  const PoreGraph g = network(s);
  int big_first = 0, small_first = 0;
  for (std::uint64_t seed = 1; seed <= 16; ++seed) {
    TransportOptions o;
    o.seed = seed;
    o.clogging = true;
    const TransportResult r = transport_fines(g, s.p.pos, s.p.radius, det, o);
    REQUIRE(r.fates.size() == 2);
    const bool bf = r.fates[0].particle == base;
    (bf ? big_first : small_first)++;
    const ParticleFate& small = bf ? r.fates[1] : r.fates[0];
    CHECK(small.fate == (bf ? blocked : eroded));
    CHECK(r.plugged_constrictions == 1);
    o.clogging = false;
    const TransportResult r0 = transport_fines(g, s.p.pos, s.p.radius, det, o);
    CHECK(r0.n_eroded == 1);
  }
  CHECK(big_first > 0);
  CHECK(small_first > 0);
}

TEST_CASE("transport --weight flux with clogging: the flow is solved again and k only falls",
          "[transport]") {
  // fines too large for any constriction: all are blocked, and each one outside the outlet
  // layer plugs a constriction the flux leaves its pore through; closing
  // conductances never raises k (Rayleigh's monotonicity law), so the k history is
  // non-increasing, and its first entry is the unclogged flow's
  const int n = 4;
  const Scene s = lattice_with_fines(n, 1.05 * d_con);
  const PoreGraph g = network(s);
  TransportOptions o;
  o.weight = Weight::flux;
  o.clogging = true;
  o.box_lo = s.p.lo;
  o.box_hi = s.p.hi;
  o.band = R;
  o.reflow_every = 1;
  const TransportResult r = transport_fines(g, s.p.pos, s.p.radius, s.fines, o);
  // none passes any constriction, the outlet layer's included: all blocked
  CHECK(r.n_eroded == 0);
  CHECK(r.n_blocked == n * n * n);
  // a fine whose pore the flux no longer leaves (cut off by earlier plugs, or in the outlet
  // layer, whose pores are at one pressure) plugs nothing; the others plug one each
  CHECK(r.plugged_constrictions > r.n_blocked / 2);
  REQUIRE(r.flow.size() == std::size_t(1 + r.plugged_constrictions));
  FlowOptions fo;
  fo.band = R;
  fo.p_inlet = 0.0; // direction -1: from the upper wall to the lower one
  fo.p_outlet = 1.0;
  CHECK(r.flow.front().permeability ==
        Approx(std::abs(solve_flow(g, s.p.lo, s.p.hi, fo).permeability)).epsilon(1e-12));
  CHECK(r.flow.front().processed == 0);
  for (std::size_t i = 1; i < r.flow.size(); ++i) {
    CHECK(r.flow[i].processed > r.flow[i - 1].processed);
    CHECK(r.flow[i].plugged == r.flow[i - 1].plugged + 1);
    CHECK(r.flow[i].permeability <= r.flow[i - 1].permeability * (1 + 1e-9));
  }
  CHECK(r.flow.back().permeability < 0.5 * r.flow.front().permeability);
  // solved only at the start and the end
  o.reflow_every = 0;
  const TransportResult r0 = transport_fines(g, s.p.pos, s.p.radius, s.fines, o);
  REQUIRE(r0.flow.size() == 2);
  CHECK(r0.flow.back().plugged == r0.plugged_constrictions);
}

namespace {
int run(const std::string& args) {
  return test::run_tool("transport-fines", args);
}
fs::path tmpdir() {
  // removed at exit; made again where a test case has removed it
  static const fs::path d = test::temp_dir("test_transport");
  fs::create_directories(d);
  return d;
}
// a state: the lattice as skeleton (strong contacts), the fines loose (one weak contact each)
io::StateFile state_of(const Scene& s) {
  io::StateFile sf;
  sf.kind = "compacted";
  State& st = sf.state;
  st.resize(s.p.pos.size());
  for (std::size_t i = 0; i < s.p.pos.size(); ++i) {
    st.id[i] = static_cast<std::int64_t>(100 + i);
    st.pos[i] = s.p.pos[i];
    st.radius[i] = s.p.radius[i];
    st.fraction[i] = s.skeleton[i] ? coarse : fine;
  }
  for (std::size_t a = 0; a < s.skeleton.size(); ++a)
    for (std::size_t b = a + 1; b < s.skeleton.size(); ++b)
      if (s.skeleton[a] && s.skeleton[b] &&
          std::abs((s.p.pos[a] - s.p.pos[b]).norm() - 2 * R) < 1e-9)
        st.contacts.push_back({std::int64_t(a), std::int64_t(b), 2.0, Vec3::Zero()});
  for (std::size_t a = 0; a < s.skeleton.size(); ++a)
    if (!s.skeleton[a])
      st.contacts.push_back({std::int64_t(a), 0, 0.1, Vec3::Zero()});
  st.box.lo = s.p.lo;
  st.box.hi = s.p.hi;
  st.box.reference_size = s.p.hi - s.p.lo;
  sf.provenance.tool = "test";
  return sf;
}
} // namespace

TEST_CASE("transport-fines tool: eroded state and fates", "[transport-fines]") {
  const int n = 3;
  Scene s = lattice_with_fines(n, 0.95 * d_con);
  // every other fine is too large to pass a constriction
  const int base = (n + 1) * (n + 1) * (n + 1);
  double small_volume = 0, solid = 0;
  int n_small = 0;
  for (std::size_t i = base; i < s.p.pos.size(); ++i)
    if ((i - base) % 2)
      s.p.radius[i] = 0.5 * 1.05 * d_con;
    else {
      ++n_small;
      small_volume += 4.0 / 3.0 * M_PI * std::pow(s.p.radius[i], 3);
    }
  for (double r : s.p.radius)
    solid += 4.0 / 3.0 * M_PI * r * r * r;
  const fs::path d = tmpdir();
  const std::string in = (d / "in.h5").string(), out = (d / "eroded.h5").string(),
                    fa = (d / "fates.h5").string(), net = (d / "net.h5").string();
  io::write_state_file(in, state_of(s));
  SECTION("network built by the tool") {
    REQUIRE(run("-i " + in + " -o " + out + " --fates " + fa + " --seed 5") == 0);
  }
  SECTION("network from build-porenet --skeleton-only") {
    REQUIRE(test::run_tool("build-porenet", "-i " + in + " -o " + net + " --skeleton-only") == 0);
    REQUIRE(run("-i " + in + " -o " + out + " --fates " + fa + " --network " + net) == 0);
  }
  const io::StateFile e = io::read_state_file(out);
  CHECK(e.kind == "eroded");
  CHECK(e.state.size() == s.p.pos.size() - n_small);
  CHECK(e.removed_id.size() == static_cast<std::size_t>(n_small));
  CHECK(e.summary.get("mu_e") == Approx(small_volume / solid).epsilon(1e-12));
  CHECK(e.summary.get("n_blocked_first_pore") == n * n * n - n_small);
  CHECK(e.state.original_solid_mass == Approx(2600.0 * solid).epsilon(1e-12));
  for (const char* f : {out.c_str(), fa.c_str()}) {
    CHECK(test::validate(f) == 0);
  }
  fs::remove_all(d);
}

TEST_CASE("transport-fines tool: bad input", "[transport-fines]") {
  const fs::path d = tmpdir();
  const std::string in = (d / "in.h5").string(), out = (d / "eroded.h5").string(),
                    fa = (d / "fates.h5").string();
  Scene s = lattice_with_fines(2, 0.5 * d_con);
  io::StateFile sf = state_of(s);
  SECTION("no contacts") {
    sf.state.contacts.clear();
    io::write_state_file(in, sf);
    CHECK(run("-i " + in + " -o " + out + " --fates " + fa) == 3);
  }
  SECTION("a network of another state") {
    io::write_state_file(in, sf);
    const std::string other = (d / "other.h5").string(), net = (d / "net.h5").string();
    io::StateFile o2 = state_of(lattice_with_fines(3, 0.5 * d_con));
    io::write_state_file(other, o2);
    REQUIRE(test::run_tool("build-porenet", "-i " + other + " -o " + net + " --skeleton-only") ==
            0);
    CHECK(run("-i " + in + " -o " + out + " --fates " + fa + " --network " + net) == 3);
  }
  SECTION("bad axis") {
    io::write_state_file(in, sf);
    CHECK(run("-i " + in + " -o " + out + " --fates " + fa + " --axis 4") == 2);
  }
  SECTION("flow options without the flow") {
    io::write_state_file(in, sf);
    const std::string io = "-i " + in + " -o " + out + " --fates " + fa;
    CHECK(run(io + " --band 0.01") == 2);
    CHECK(run(io + " --weight flux --reflow-every 5") == 2); // no --clogging
    CHECK(run(io + " --clogging --reflow-every 5") == 2);    // area walk
  }
  CHECK_FALSE(fs::exists(out));
  CHECK_FALSE(fs::exists(fa));
  fs::remove_all(d);
}

TEST_CASE("detachment under a gradient: the seepage force against the contact forces",
          "[transport]") {
  // a uniform simple cubic lattice: the banded flow is the linear field, so every pore's
  // steepest drop per length is the mean gradient (G_P = 1) and a fine held by contacts of
  // total normal force T detaches at i = T / (V rho_w g); one without contacts at i = 0
  const int n = 4;
  Scene s = lattice_with_fines(n, 0.95 * d_con);
  const PoreGraph g = network(s);
  io::StateFile sf = state_of(s); // every fine: one contact of 0.1 N
  const int base = (n + 1) * (n + 1) * (n + 1);
  sf.state.contacts.erase(std::remove_if(sf.state.contacts.begin(), sf.state.contacts.end(),
                                         [&](const Contact& c) { return c.a == base; }),
                          sf.state.contacts.end());               // the first fine is free
  sf.state.contacts.push_back({base + 1, -1, 0.2, Vec3::Zero()}); // the second: + a wall contact
  FlowOptions fo;
  fo.band = R;
  fo.p_inlet = 0.0;
  fo.p_outlet = 1.0;
  const FlowResult unit = solve_flow(g, s.p.lo, s.p.hi, fo);
  const std::vector<double> ic = detachment_gradient(g, unit, fo, s.p.lo, s.p.hi, sf.state, s.fines,
                                                     start_pores(g, s.p.pos, s.fines));
  const double V = 4.0 / 3.0 * M_PI * std::pow(0.95 * d_con / 2, 3);
  for (std::size_t i = 0; i < ic.size(); ++i) {
    if (!s.fines[i]) {
      CHECK(std::isnan(ic[i]));
      continue;
    }
    INFO("fine " << i);
    if (static_cast<int>(i) == base)
      CHECK(ic[i] == 0.0);
    else if (static_cast<int>(i) == base + 1)
      CHECK(ic[i] == Approx(0.3 / (V * 9810.0)).epsilon(1e-9));
    else
      CHECK(ic[i] == Approx(0.1 / (V * 9810.0)).epsilon(1e-9));
  }
  SECTION("the tool: eroded mass against i") {
    sf.state.contacts.pop_back(); // the wall contact out: 63 fines at one i, one free
    const fs::path d = tmpdir();
    const std::string in = (d / "in.h5").string(), out = (d / "eroded.h5").string(),
                      fa = (d / "fates.h5").string();
    io::write_state_file(in, sf);
    const double i1 = 0.1 / (V * 9810.0);
    char args[256];
    std::snprintf(args, sizeof args, " --weight flux --gradients %.9g 0 %.9g", 1.01 * i1,
                  0.99 * i1);
    REQUIRE(run("-i " + in + " -o " + out + " --fates " + fa + args) == 0);
    h5::File f = h5::File::open_read(fa);
    CHECK(f.attr_double("/parameters", "band") == Approx(2 * R).epsilon(1e-12)); // the default
    const auto gi = f.read_double("/gradient/i");
    REQUIRE(gi.size() == 3);
    CHECK(gi[0] == 0.0);
    CHECK(gi[1] == Approx(0.99 * i1).epsilon(1e-8));
    CHECK(gi[2] == Approx(1.01 * i1).epsilon(1e-8));
    CHECK(f.read_int64("/gradient/n_detached") == std::vector<std::int64_t>{1, 1, n * n * n});
    CHECK(f.read_int64("/gradient/n_eroded") == std::vector<std::int64_t>{1, 1, n * n * n});
    const auto mu = f.read_double("/gradient/mu_e");
    CHECK(mu[0] > 0.0);
    CHECK(mu[2] == Approx(n * n * n * mu[0]).epsilon(1e-12));
    CHECK(io::read_state_file(out).summary.get("mu_e") == Approx(mu[2]).epsilon(1e-12));
    CHECK(test::validate(fa) == 0);
    CHECK(run("-i " + in + " -o " + out + "2 --fates " + fa + "2 --gradients 1") == 2); // area
    CHECK(run("-i " + in + " -o " + out + "2 --fates " + fa + "2 --weight flux --gradients -1") ==
          2);
    CHECK_FALSE(fs::exists(out + "2"));
    fs::remove_all(d);
  }
}

namespace {
// exact exit distribution of the flux-weighted walk from pore P0 (no clogging, fines that pass
// every constriction): the walk is a Markov chain on the flow's DAG (the flux goes from high
// to low pressure), the pores taken in decreasing pressure; a pore passes its probability
// to the constrictions the flux leaves it through in proportion to that flux (`uniform`:
// equally, the power check), and mass entering the outlet band through constriction c is
// the probability of exiting through c
std::vector<double> exit_probability(const PoreGraph& g, const FlowResult& fr, int P0,
                                     bool uniform) {
  const std::size_t np = g.pores.size();
  std::vector<std::vector<std::pair<int, int>>> down(np);
  for (int c = 0; c < static_cast<int>(g.constrictions.size()); ++c) {
    const Constriction& k = g.constrictions[std::size_t(c)];
    const double q = fr.flux[std::size_t(c)];
    if (k.pore_b < 0 || q == 0.0 || fr.conductance[std::size_t(c)] <= 0.0)
      continue;
    if (q > 0)
      down[std::size_t(k.pore_a)].push_back({c, k.pore_b});
    else
      down[std::size_t(k.pore_b)].push_back({c, k.pore_a});
  }
  std::vector<int> order(np);
  for (std::size_t i = 0; i < np; ++i)
    order[i] = int(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return fr.pressure[std::size_t(a)] > fr.pressure[std::size_t(b)];
  });
  std::vector<double> mass(np, 0.0), exit(g.constrictions.size(), 0.0);
  mass[std::size_t(P0)] = 1.0;
  for (int P : order) {
    const double m = mass[std::size_t(P)];
    if (m == 0.0 || fr.band_side[std::size_t(P)] == -1) // outlet band (direction -1): absorbed
      continue;
    double sum = 0;
    for (auto [c, Q] : down[std::size_t(P)])
      sum += uniform ? 1.0 : std::abs(fr.flux[std::size_t(c)]);
    if (!(sum > 0))
      continue; // a dead end: the walk is blocked there (no exit)
    for (auto [c, Q] : down[std::size_t(P)]) {
      const double p = m * (uniform ? 1.0 : std::abs(fr.flux[std::size_t(c)])) / sum;
      if (fr.band_side[std::size_t(Q)] == -1)
        exit[std::size_t(c)] += p;
      else
        mass[std::size_t(Q)] += p;
    }
  }
  return exit;
}

// Pearson's X^2 of counts against n * p over the bins of expectation >= 5 (the rest pooled
// into one bin, merged into the smallest kept one if it is itself below 5); df = bins - 1
std::pair<double, int> chi_square(const std::vector<long>& count, const std::vector<double>& p,
                                  long n) {
  std::vector<std::pair<double, double>> bins; // (expected, observed)
  double pool_e = 0, pool_o = 0;
  for (std::size_t c = 0; c < p.size(); ++c) {
    const double e = n * p[c];
    if (e >= 5)
      bins.push_back({e, double(count[c])});
    else {
      pool_e += e;
      pool_o += double(count[c]);
    }
  }
  std::sort(bins.begin(), bins.end());
  if (pool_e >= 5 || bins.empty())
    bins.push_back({pool_e, pool_o});
  else {
    bins.front().first += pool_e;
    bins.front().second += pool_o;
  }
  double x2 = 0;
  for (auto [e, o] : bins)
    x2 += e > 0 ? (o - e) * (o - e) / e : (o > 0 ? 1e300 : 0.0);
  return {x2, static_cast<int>(bins.size()) - 1};
}
} // namespace

TEST_CASE("transport --weight flux: exits split as the fluxes do (chi-square)", "[transport]") {
  // a random loose packing (no symmetry), N fines far smaller than any constriction at one
  // point upstream: each walk is independent, so the counts of the constriction each one
  // enters the outlet band through are multinomial with the exact probabilities of the
  // flux-weighted chain (exit_probability); Pearson's X^2 must lie within 3 sigma of its
  // mean df (sigma sqrt(2 df)), and against the uniform choice among the same downstream
  // constrictions it must not (the test tells flux weighting from another weighting)
  const double rmin = 0.8e-3, rmax = 1.2e-3, L = 14e-3;
  const porenet_fixtures::Packing p = porenet_fixtures::rsa(260, rmin, rmax, L, 3);
  std::vector<Vec3> pos = p.pos;
  std::vector<double> radius = p.radius;
  std::vector<std::uint8_t> skeleton(pos.size(), 1);
  Options no;
  no.wall_lo = p.lo;
  no.wall_hi = p.hi;
  const PoreGraph g = graph_of(build_network(pos, radius, skeleton, no));
  // the start: the void point of an upstream pore (the flow runs from x = L to x = 0)
  FlowOptions fo;
  fo.band = 2 * rmax;
  fo.p_inlet = 0.0;
  fo.p_outlet = 1.0;
  const FlowResult fr = solve_flow(g, p.lo, p.hi, fo);
  int P0 = -1;
  double best = 1e300;
  for (std::size_t i = 0; i < g.pores.size(); ++i) {
    const double dx = (g.pores[i].centre - Vec3(0.75 * L, 0.5 * L, 0.5 * L)).norm();
    if (fr.band_side[i] == 0 && dx < best) {
      best = dx;
      P0 = int(i);
    }
  }
  REQUIRE(P0 >= 0);
  const Vec3 x0 = g.pores[std::size_t(P0)].centre;
  REQUIRE(g.tet_pore[std::size_t(locate_walk(g, pos, x0))] == P0);
  const long N = 20000;
  std::vector<std::uint8_t> fine(pos.size(), 0);
  for (long i = 0; i < N; ++i) {
    pos.push_back(x0);
    radius.push_back(1e-3 * rmin);
    fine.push_back(1);
  }
  TransportOptions o;
  o.weight = Weight::flux;
  o.box_lo = p.lo;
  o.box_hi = p.hi;
  o.band = fo.band;
  o.seed = 7;
  const TransportResult r = transport_fines(g, pos, radius, fine, o);
  REQUIRE(r.n_eroded == N);
  std::vector<long> count(g.constrictions.size(), 0);
  long no_exit = 0;
  for (const ParticleFate& f : r.fates)
    if (f.exit_constriction >= 0)
      ++count[std::size_t(f.exit_constriction)];
    else
      ++no_exit;
  CHECK(no_exit == 0); // each one entered the outlet band through a constriction
  const std::vector<double> pf = exit_probability(g, fr, P0, false);
  double total = 0;
  int reachable = 0;
  for (double q : pf) {
    total += q;
    reachable += q > 0;
  }
  CHECK(total == Approx(1.0).epsilon(1e-9)); // every walk ends in the outlet band
  CHECK(reachable >= 10);                    // a real split, not one path
  for (std::size_t c = 0; c < pf.size(); ++c)
    if (pf[c] == 0.0)
      CHECK(count[c] == 0); // no exit the chain cannot reach
  const auto [x2, df] = chi_square(count, pf, N);
  const double bound = df + 3 * std::sqrt(2.0 * df);
  INFO("flux: X^2 " << x2 << " df " << df << " (3-sigma bound " << bound << ")");
  CHECK(df >= 5);
  CHECK(x2 < bound);
  const auto [x2u, dfu] = chi_square(count, exit_probability(g, fr, P0, true), N);
  INFO("uniform choice: X^2 " << x2u << " df " << dfu);
  CHECK(x2u > dfu + 3 * std::sqrt(2.0 * dfu));
}
