// Tests of extract-random and extract-forcechain (METHODS 5).
#include "erosion/select.hpp"
#include "io/state_io.hpp"
#include "measure/skeleton.hpp"
#include "measure/void_ratio.hpp"
#include "test_dem_util.hpp"
#include "tool_runner.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

using namespace erodem;
using erodem::test::run_tool;
namespace fs = std::filesystem;

namespace {
std::string fixture(const std::string& name, const std::string& gen_args) {
  auto d = test::temp_dir("extract_fixture_" + name);
  REQUIRE(run_tool("generate", "-o " + d + "/s.h5 " + gen_args) == 0);
  REQUIRE(run_tool("compact", d + "/s.h5 -o " + d + "/c.h5 --phi 20", d + "/compact.log") == 0);
  return d + "/c.h5";
}
const std::string& compacted() {
  static std::string p = fixture("main", "--coarse 4 --fc 0.2 --seed 5");
  return p;
}
const std::vector<double>& col(const io::StateFile& f, const std::string& n) {
  return f.series.columns[const_cast<io::StateFile&>(f).series.column(n)];
}
std::set<std::int64_t> removed(const io::StateFile& f) {
  return {f.removed_id.begin(), f.removed_id.end()};
}
} // namespace

TEST_CASE("random extraction: mass accounting and recomputed void ratios", "[extract]") {
  auto d = test::temp_dir("extract1");
  REQUIRE(
      run_tool("extract-random",
               "-i " + compacted() + " -o " + d + "/r.h5 --mu-e 0.03 --delta-mu-e 0.01 --seed 2",
               d + "/log") == 0);
  auto in = io::read_state_file(compacted());
  auto out = io::read_state_file(d + "/r.h5", {true, {"eroded"}});
  const double M0 = in.state.original_solid_mass;
  // removed mass = target within one (largest) fine particle
  std::map<std::int64_t, std::size_t> index;
  for (std::size_t i = 0; i < in.state.size(); ++i)
    index[in.state.id[i]] = i;
  double m = 0, m_max = 0;
  for (auto id : out.removed_id) {
    const double mi = erosion::particle_mass(in.state, index.at(id));
    m += mi;
    m_max = std::max(m_max, mi);
    CHECK(in.state.fraction[index.at(id)] == fine);
  }
  CHECK(out.state.size() + out.removed_id.size() == in.state.size());
  CHECK(m / M0 == Approx(out.summary.get("mu_e")).epsilon(1e-12));
  CHECK(m >= 0.03 * M0 * (1 - 1e-12));
  CHECK(m - 0.03 * M0 <= m_max);
  // the file's fc, e, e_c, e_f agree with a recomputation from its particles
  auto vr = measure::void_ratios(out.state);
  CHECK(out.summary.get("fc") == Approx(vr.fc).epsilon(1e-12));
  CHECK(out.summary.get("e") == Approx(vr.e).epsilon(1e-12));
  CHECK(out.summary.get("e_c") == Approx(vr.e_c).epsilon(1e-12));
  CHECK(out.summary.get("e_f") == Approx(vr.e_f).epsilon(1e-12));
  CHECK(vr.e_c == Approx((vr.e + vr.fc) / (1 - vr.fc)).epsilon(1e-12));
  // three steps recorded (+ the initial row); the held stresses within the servo tolerance
  const auto &mu = col(out, "mu_e"), &s1 = col(out, "s1"), &s2 = col(out, "s2"),
             &s3 = col(out, "s3");
  REQUIRE(mu.size() == 4);
  for (std::size_t k = 1; k < mu.size(); ++k) {
    INFO("step " << k);
    CHECK(mu[k] >= 0.01 * k * (1 - 1e-9));
    for (double s : {s1[k], s2[k], s3[k]})
      CHECK(std::abs(s - 1e5) / 1e5 < 0.01);
  }
}

TEST_CASE("same seed removes the same ids and force-chain takes the least connected loose fines",
          "[extract]") {
  auto d = test::temp_dir("extract2");
  const std::string a = "-i " + compacted() + " --mu-e 0.02 --delta-mu-e 0.02 ";
  REQUIRE(run_tool("extract-random", a + "-o " + d + "/r1.h5 --seed 7") == 0);
  REQUIRE(run_tool("extract-random", a + "-o " + d + "/r2.h5 --seed 7") == 0);
  REQUIRE(run_tool("extract-random", a + "-o " + d + "/r3.h5 --seed 8") == 0);
  REQUIRE(run_tool("extract-forcechain", a + "-o " + d + "/fc.h5 --seed 7") == 0);
  REQUIRE(run_tool("extract-forcechain", a + "-o " + d + "/mo.h5 --criterion moment") == 0);
  auto r1 = io::read_state_file(d + "/r1.h5"), r2 = io::read_state_file(d + "/r2.h5");
  auto r3 = io::read_state_file(d + "/r3.h5"), fc = io::read_state_file(d + "/fc.h5");
  auto mo = io::read_state_file(d + "/mo.h5");
  CHECK(r1.removed_id == r2.removed_id);
  CHECK(r1.state.pos == r2.state.pos); // and the whole re-stabilised state
  CHECK(removed(r1) != removed(r3));
  CHECK(fc.summary.text.at("criterion") == "forcechain");
  CHECK(mo.summary.text.at("criterion") == "moment");
  // the force-chain removal took loose fines only (enough of them in this sample)
  auto in = io::read_state_file(compacted());
  auto k = measure::classify_skeleton(in.state);
  // force-chain ranks loose fines by contact count (METHODS 5; ties by the seeded draw):
  // no removed fine has more contacts than a loose fine it left. (On this converged
  // 4-coarse sample the fines it removed all float, and so did random's draw with the same
  // seed: the two sets coincide, so no "they differ" check here.)
  std::vector<int> ncontacts(in.state.size(), 0);
  for (const Contact& c : in.state.contacts)
    if (c.fn > 0) {
      ++ncontacts[c.a];
      if (c.b >= 0)
        ++ncontacts[c.b];
    }
  std::set<std::int64_t> gone(fc.removed_id.begin(), fc.removed_id.end());
  int most_removed = 0, least_kept = 1 << 30;
  for (std::size_t i = 0; i < in.state.size(); ++i) {
    if (in.state.fraction[i] != fine || !k.loose[i])
      continue;
    if (gone.count(in.state.id[i]))
      most_removed = std::max(most_removed, ncontacts[i]);
    else
      least_kept = std::min(least_kept, ncontacts[i]);
  }
  CHECK(most_removed <= least_kept);
  std::map<std::int64_t, std::size_t> index;
  for (std::size_t i = 0; i < in.state.size(); ++i)
    index[in.state.id[i]] = i;
  REQUIRE_FALSE(fc.removed_id.empty());
  for (auto id : fc.removed_id)
    CHECK(k.loose[index.at(id)] == 1);
  CHECK(fc.summary.get("mass_from_skeleton_fraction") == 0.0);
}

TEST_CASE("force-chain removal of floating fines leaves the skeleton forces unchanged",
          "[extract]") {
  // fc = 10 % at Gr = 3: most fines float in the coarse voids
  static std::string c = fixture("float", "--coarse 8 --fc 0.1 --seed 2");
  auto in = io::read_state_file(c);
  auto k = measure::classify_skeleton(in.state);
  double floating_mass = 0;
  for (std::size_t i = 0; i < in.state.size(); ++i)
    if (in.state.fraction[i] == fine && k.floating[i])
      floating_mass += erosion::particle_mass(in.state, i);
  const double mu = 0.5 * floating_mass / in.state.original_solid_mass;
  REQUIRE(mu > 0);
  auto d = test::temp_dir("extract3");
  char arg[128];
  std::snprintf(arg, sizeof arg, " --mu-e %.10g --delta-mu-e %.10g", mu, mu);
  REQUIRE(run_tool("extract-forcechain", "-i " + c + " -o " + d + "/f.h5" + arg, d + "/log") == 0);
  auto out = io::read_state_file(d + "/f.h5");
  std::map<std::int64_t, std::size_t> index;
  for (std::size_t i = 0; i < in.state.size(); ++i)
    index[in.state.id[i]] = i;
  // fines were removed, about half the floating mass (to within one fine's mass)
  REQUIRE_FALSE(out.removed_id.empty());
  double removed_mass = 0, largest = 0;
  for (auto id : out.removed_id) {
    CHECK(k.floating[index.at(id)] == 1);
    removed_mass += erosion::particle_mass(in.state, index.at(id));
    largest = std::max(largest, erosion::particle_mass(in.state, index.at(id)));
  }
  CHECK(std::abs(removed_mass - mu * in.state.original_solid_mass) <= largest);
  // contact forces of the remaining skeleton, matched by particle ids
  std::map<std::pair<std::int64_t, std::int64_t>, double> before;
  double mean = 0;
  for (auto& ct : in.state.contacts) {
    before[test::contact_key(in.state, ct)] = ct.fn;
    mean += ct.fn;
  }
  mean /= double(in.state.contacts.size());
  double worst = 0;
  std::size_t matched = 0;
  for (auto& ct : out.state.contacts) {
    auto it = before.find(test::contact_key(out.state, ct));
    if (it == before.end())
      continue;
    ++matched;
    worst = std::max(worst, std::abs(ct.fn - it->second) / mean);
  }
  CHECK(matched > in.state.contacts.size() / 2);
  // unchanged within the equilibrium tolerance (unbalanced force ratio 0.01, servo 1 %)
  CHECK(worst < 0.05);
}

TEST_CASE("extraction refuses bad input and writes nothing", "[extract]") {
  auto d = test::temp_dir("extract4");
  const std::string o = " -o " + d + "/x.h5";
  CHECK(run_tool("extract-random", "-i " + compacted() + o + " --mu-e 0.5") ==
        2); // more than the fines
  CHECK(run_tool("extract-random", "-i " + compacted() + o + " --mu-e 0.02 --delta-mu-e 0.05") ==
        2);
  CHECK(run_tool("extract-random", "-i " + compacted() + o + " --mu-e 0.02 --delta-mu-e 0") == 2);
  CHECK(run_tool("extract-random", "-i " + compacted() + o + " --mu-e 0.02 --density-scaling 0") ==
        2);
  CHECK(run_tool("extract-random", "-i " + compacted() + o + " --mu-e 0.02 --servo-inertia -1") ==
        2);
  CHECK(run_tool("extract-forcechain", "-i " + compacted() + o + " --mu-e 0.02 --criterion nope") ==
        2);
  // a sample without fines
  static std::string nofines = fixture("nofines", "--coarse 20 --fc 0 --seed 1");
  CHECK(run_tool("extract-random", "-i " + nofines + o + " --mu-e 0.01") == 3);
  // an un-equilibrated input: the compacted state with its walls pushed 2 % inwards
  auto sf = io::read_state_file(compacted());
  sf.state.box.hi -= 0.02 * sf.state.box.size();
  for (auto& x : sf.state.pos)
    x = x.cwiseMin(sf.state.box.hi);
  io::write_state_file(d + "/pushed.h5", sf);
  CHECK(run_tool("extract-random", "-i " + d + "/pushed.h5" + o + " --mu-e 0.01") == 3);
  // a fresh (uncompacted) sample
  REQUIRE(run_tool("generate", "-o " + d + "/fresh.h5 --coarse 2 --fc 0.2") == 0);
  CHECK(run_tool("extract-random", "-i " + d + "/fresh.h5" + o + " --mu-e 0.01") == 3);
  CHECK_FALSE(fs::exists(d + "/x.h5"));
}
