// The stage module on its own (not through the tools): the phi_c search (Illinois regula
// falsi) on analytic monotone functions, a tiny compaction through the stage API and its
// resume from a checkpoint, the one checkpoint format's round trip, the inertia-number
// policy, a tiny extraction, the settings' errors naming quantities.
#include "core/spatial_order.hpp"
#include "dem/inertia.hpp"
#include "io/checkpoint.hpp"
#include "io/state_io.hpp"
#include "stage/compaction.hpp"
#include "stage/density_search.hpp"
#include "stage/extraction.hpp"
#include "stage/inertia.hpp"
#include "stage/triaxial.hpp"
#include "test_dem_util.hpp"
#include "tool_runner.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

using namespace erodem;
using namespace erodem::stage;

TEST_CASE("phi_c search converges on a monotone e(phi) and detects unreachable targets",
          "[stage]") {
  auto e_of = [](double phi) { return 0.5 + 0.2 * std::pow(phi / 35.0, 1.5); };
  SearchSetup s;
  s.target = 0.6;
  s.tol = 1e-4;
  std::vector<SearchPoint> pts;
  SearchStep st;
  for (int i = 0; i < 20; ++i) {
    st = search_next(s, pts);
    if (st.done)
      break;
    pts.push_back({st.next_phi, e_of(st.next_phi)});
  }
  REQUIRE(st.done);
  CHECK(st.converged);
  CHECK(std::abs(pts[st.best].value - 0.6) <= 1e-4);
  CHECK(pts.size() <= 8u); // Illinois: superlinear
  CHECK(pts[0].phi == 0.0);
  CHECK(pts[1].phi == 35.0);
  s.target = 0.8;
  std::vector<SearchPoint> ends{{0.0, e_of(0.0)}, {35.0, e_of(35.0)}};
  st = search_next(s, ends);
  CHECK(st.done);
  CHECK(st.unreachable);
  CHECK(void_ratio_for_relative_density(0.25, 0.8, 0.6) == Approx(0.75));
}

namespace {

/// a 64-particle cloud at 1/1.2 of its radii, as generate writes one (radius_factor)
State tiny_cloud() {
  State s = test::random_cloud(4, 0.8e-3, 1.0e-3, 2.6e-3, 11);
  for (double& r : s.radius)
    r /= 1.2;
  s.material.friction_deg = 35.0;
  s.material.damping = 0.2;
  return s;
}

CompactInput input_of(const State& s) {
  return {"tiny", &s, true, {{"radius_factor", 1 / 1.2}}, std::string(64, 'a')};
}

CompactSettings tiny_settings() {
  CompactSettings c;
  c.phi = 20.0;
  c.growth_steps = 2000;
  c.max_steps = 200000;
  c.unbalanced_tol = 0.01;
  return c;
}

} // namespace

TEST_CASE("a tiny compaction through the stage API reaches its target stress", "[stage]") {
  const State s = tiny_cloud();
  const CompactSettings c = tiny_settings();
  std::vector<Checkpoint> written;
  Checkpointing ck;
  ck.every = 1000;
  ck.write = [&](const Checkpoint& k) { written.push_back(k); };
  std::vector<std::string> notes;
  CompactHooks hooks;
  hooks.log.warn = [&](const std::string& m) { notes.push_back(m); };
  const CompactResult r = run_compact(c, input_of(s), {}, ck, hooks);
  for (const char* k : {"sigma_1", "sigma_2", "sigma_3"})
    CHECK(r.summary.at(k) == Approx(100e3).epsilon(0.01));
  CHECK(r.summary.at("p") == Approx(100e3).epsilon(0.01));
  CHECK(r.summary.at("unbalanced") < 0.01);
  CHECK(r.summary.at("phi_c") == 20.0);
  CHECK(r.state.material.friction_deg == 35.0);
  CHECK(r.state.original_solid_mass > 0);
  // written in Morton order with the ids kept (core/spatial_order.hpp): the same particles, each
  // grown to its nominal radius, its contacts with it
  {
    std::map<std::int64_t, std::size_t> at; // id -> index in the input
    for (std::size_t i = 0; i < s.size(); ++i)
      at[s.id[i]] = i;
    REQUIRE(r.state.size() == s.size());
    bool radii = true;
    for (std::size_t j = 0; j < r.state.size(); ++j) {
      const auto it = at.find(r.state.id[j]);
      REQUIRE(it != at.end());
      radii = radii && r.state.radius[j] == Approx(s.radius[it->second] * 1.2).epsilon(1e-12);
      at.erase(it);
    }
    CHECK(radii);
    CHECK(at.empty()); // every id once
    State sorted = r.state, input = s;
    spatial_order(sorted, false);
    spatial_order(input, false);
    CHECK(sorted.id == r.state.id); // already in that order
    CHECK(input.id != s.id);        // which the input was not: the check can fail
    for (const Contact& c : r.state.contacts)
      CHECK((c.b < 0 || c.a < c.b));
  }
  CHECK(r.series.rows() > 0);
  REQUIRE(written.size() >= 2);
  CHECK(written[0].stage == "compact");
  CHECK(written[0].input_sha256 == std::string(64, 'a'));

  SECTION("resumed from a checkpoint of the middle, it ends in the same state") {
    const Checkpoint mid = written[written.size() / 2];
    Checkpointing again;
    again.resume = [&](const Checkpoint& tags) -> std::optional<Checkpoint> {
      CHECK(key_difference(tags.parameters, mid.parameters).empty());
      return mid;
    };
    const CompactResult b = run_compact(c, input_of(s), {}, again, hooks);
    CHECK(b.state.pos == r.state.pos);
    CHECK(b.state.vel == r.state.vel);
    for (const auto& [k, v] : r.summary.values) {
      INFO(k);
      const double w = b.summary.values.at(k);
      CHECK((w == v || (std::isnan(w) && std::isnan(v)))); // no fines: e_f, N_F_FF are NaN
    }
    CHECK(b.series.columns == r.series.columns);
  }
  SECTION("re-sorted every 300 servo steps, a run resumed mid-servo ends in the same bytes") {
    CompactSettings c3 = c;
    c3.resort_every = 300;
    std::vector<Checkpoint> w3;
    Checkpointing ck3;
    ck3.every = 100;
    ck3.write = [&](const Checkpoint& k) { w3.push_back(k); };
    const CompactResult r3 = run_compact(c3, input_of(s), {}, ck3, hooks);
    // a checkpoint of the servo phase between two re-sorts, after at least one of them in it
    const Checkpoint* mid = nullptr;
    for (const Checkpoint& k : w3)
      if (k.get("phase") == 1 && std::int64_t(k.get("phase_steps")) > 600 &&
          std::int64_t(k.get("phase_steps")) % 300 != 0) {
        mid = &k;
        break;
      }
    REQUIRE(mid != nullptr);
    INFO("resumed at servo step " << mid->get("phase_steps") << " of "
                                  << r3.summary.at("servo_steps"));
    CHECK(r3.summary.at("servo_steps") > mid->get("phase_steps") + 300); // re-sorts to come
    Checkpointing again;
    again.resume = [&](const Checkpoint&) -> std::optional<Checkpoint> { return *mid; };
    const CompactResult b = run_compact(c3, input_of(s), {}, again, hooks);
    CHECK(b.state.pos == r3.state.pos);
    CHECK(b.state.vel == r3.state.vel);
    CHECK(b.state.id == r3.state.id);
    CHECK(b.series.columns == r3.series.columns);
    // the schedule is part of the run: the same physics in other last bits (the sums' order)
    CHECK(r3.summary.at("e") == Approx(r.summary.at("e")).margin(0.01));
    CHECK(!(r3.state.pos == r.state.pos));
  }
  SECTION("a search checkpoints every evaluation every ck.every steps from its start") {
    // an unreachable e_c: the two bracket ends are compacted (phi_c 0 and 35), then refused
    CompactSettings cs = c;
    cs.phi = -1.0;
    cs.target_ec = 100.0;
    std::vector<Checkpoint> ws;
    Checkpointing cks;
    cks.every = 1000;
    cks.write = [&](const Checkpoint& k) { ws.push_back(k); };
    CHECK_THROWS_AS(run_compact(cs, input_of(s), {}, cks, hooks), UsageError);
    std::map<double, std::vector<std::int64_t>> at; // current_phi -> total_steps of its writes
    for (const Checkpoint& k : ws)
      at[k.get("current_phi")].push_back(std::int64_t(k.get("total_steps")));
    REQUIRE(at.size() == 2);
    for (const auto& [phi, steps] : at) {
      INFO("phi_c " << phi << ": " << steps.size() << " checkpoints");
      REQUIRE(steps.size() >= 2);
      // the first after 1000 steps of its own evaluation, then about every 1000 (the interval is
      // rounded up to equilibrium checks)
      CHECK(steps.front() >= 1000);
      CHECK(steps.front() < 2000);
      for (std::size_t i = 1; i < steps.size(); ++i)
        CHECK(steps[i] - steps[i - 1] < 2000);
    }
  }
  SECTION("settings out of range are refused naming the quantity, not an option") {
    CompactSettings bad = c;
    bad.stress = -1;
    try {
      run_compact(bad, input_of(s), {}, {}, {});
      FAIL("not refused");
    } catch (const UsageError& e) {
      CHECK(std::string(e.what()).rfind("confining stress must be > 0", 0) == 0);
    }
  }
}

TEST_CASE("the one checkpoint format: round trip, parameter key, refusals", "[stage][io]") {
  const std::string d = test::temp_dir("stage_ckpt");
  const std::string path = io::checkpoint_path(d + "/out.h5");
  CHECK(path == d + "/out.h5.checkpoint");
  Checkpoint ck;
  ck.stage = "shear";
  ShearSettings ss;
  ss.triaxial.strain_rate = 0.3;
  ss.triaxial.snapshot_strains = {0.01, 0.02};
  ck.parameters = shear_parameter_key(ss);
  ck.input_sha256 = std::string(64, 'b');
  ck.state = test::random_cloud(2, 0.8e-3, 1.0e-3, 2.6e-3, 3);
  ck.state.step = 1234;
  ck.series.push("eps_1", 0.0);
  ck.series.push("eps_1", 1e-3);
  ck.snapshots.push_back({"checkpoint_best", ck.state});
  ck.progress = {{"next_record", 0.1 + 0.2}, {"best_qp", -1e300}, {"step0", 7}};
  io::write_checkpoint(path, ck, "in.h5");

  const Checkpoint back = io::read_checkpoint(path, ck, true);
  CHECK(back.stage == "shear");
  CHECK(back.parameters == ck.parameters); // identical key: names, order and every bit
  CHECK(back.input_sha256 == ck.input_sha256);
  CHECK(back.progress == ck.progress);
  CHECK(back.state.pos == ck.state.pos);
  CHECK(back.state.step == 1234);
  Series bs = back.series; // the file adds step and time columns
  CHECK(bs.columns[bs.column("eps_1")] == ck.series.columns[0]);
  REQUIRE(back.snapshots.size() == 1);
  CHECK(back.snapshots[0].label == "checkpoint_best");

  auto refused = [&](const Checkpoint& tags, const std::string& says) {
    try {
      io::read_checkpoint(path, tags, true);
      return false;
    } catch (const UsageError& e) {
      const std::string m = e.what();
      return m.find(path) != std::string::npos && m.find(says) != std::string::npos;
    }
  };
  Checkpoint other = ck;
  ShearSettings faster = ss;
  faster.triaxial.strain_rate = std::nextafter(0.3, 1.0); // one bit: not the same run
  other.parameters = shear_parameter_key(faster);
  CHECK(key_difference(other.parameters, ck.parameters) == "strain_rate");
  CHECK(refused(other, "strain_rate differs"));
  other = ck;
  other.input_sha256 = std::string(64, 'c');
  CHECK(refused(other, "another input"));
  other = ck;
  other.stage = "compact";
  CHECK(refused(other, "written by shear"));
  other = ck;
  other.parameters.pop_back(); // a key with a parameter less
  CHECK(refused(other, "differs"));

  // a checkpoint of before (compact's or shear's own tags, no format): refused, naming it
  io::StateFile old;
  old.kind = "checkpoint";
  old.state = ck.state;
  old.summary.set("checkpoint_params", std::string("--input=in.h5;strain_origin=input;"));
  old.summary.set("checkpoint_input_sha256", ck.input_sha256);
  io::write_state_file(path, old);
  CHECK(refused(ck, "older checkpoint format"));
}

TEST_CASE("the inertia-number policy: quasi-static below 1e-3, refused above 1e-2", "[stage]") {
  const State s = test::random_cloud(3, 0.8e-3, 1.0e-3, 2.6e-3, 5);
  const dem::Simulation sim(s, dem::Options{});
  const double p = 100e3, m = sim.mean_simulated_mass(), d = sim.mean_diameter();
  CHECK(quasi_static_inertia == 1e-3);
  CHECK(refused_inertia == 1e-2);
  auto at = [&](double I) {
    return check_inertia(sim, dem::strain_rate_for_inertia(I, m, d, p), p);
  };
  const InertiaCheck q = at(0.5e-3), w = at(2e-3), r = at(2e-2);
  CHECK(q.I_sim == Approx(0.5e-3));
  CHECK_FALSE(q.warn);
  CHECK_FALSE(q.refuse);
  CHECK(q.message.empty());
  CHECK(w.warn);
  CHECK_FALSE(w.refuse);
  CHECK(w.message.find("1e-3") != std::string::npos);
  CHECK(r.warn);
  CHECK(r.refuse);
  CHECK(r.message.rfind("strain rate", 0) == 0); // names the quantity
  CHECK(r.message.find("--") == std::string::npos);
  CHECK(q.I == Approx(inertia_number(sim, dem::strain_rate_for_inertia(0.5e-3, m, d, p), p)));
  // under density scaling the heavier integrated system is the one judged
  dem::Options o;
  o.density_scaling = 4.0;
  State mixed = test::random_cloud(3, 0.2e-3, 1.0e-3, 2.6e-3, 5);
  const dem::Simulation scaled(mixed, o);
  const InertiaCheck sc = check_inertia(scaled, 0.5, p);
  CHECK(sc.I_sim > sc.I);
}

TEST_CASE("shear settings out of range are refused naming the quantity", "[stage]") {
  auto message = [](const ShearSettings& s) {
    try {
      check_shear_settings(s);
      return std::string();
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
  };
  ShearSettings s;
  CHECK(message(s).empty());
  s.triaxial.confining = 0;
  CHECK(message(s).rfind("confining stress must be > 0", 0) == 0);
  s = {};
  s.friction = 95;
  CHECK(message(s).rfind("friction", 0) == 0);
  s = {};
  s.triaxial.target_eta = 3.5;
  CHECK(message(s).rfind("target eta", 0) == 0);
  s = {};
  s.triaxial.snapshot_strains = {0.5};
  CHECK(message(s).rfind("snapshot strain", 0) == 0);
  CHECK(shear_parameter_key(ShearSettings{}) == shear_parameter_key(ShearSettings{}));
  ShearSettings t;
  t.threads = 2; // the DEM gives the same bytes on any thread count: not in the key
  CHECK(shear_parameter_key(t) == shear_parameter_key(ShearSettings{}));
}

TEST_CASE("the extraction stage removes fines to mu_e and re-stabilises at the held stress",
          "[stage][extract]") {
  State cloud = test::random_cloud(4, 0.8e-3, 1.0e-3, 2.6e-3, 7, 0.4, 0.3e-3);
  cloud.material.friction_deg = 35.0;
  cloud.material.damping = 0.2;
  dem::Simulation sim(cloud);
  REQUIRE(test::compact_small(sim).converged);
  const State in = sim.state();
  ExtractionSettings s;
  s.mu_target = 0.006;
  s.dmu = 0.003;
  s.seed = 4;
  s.criteria.unbalanced_tol = 0.01;
  s.max_steps_per_step = 200000;
  std::vector<int> steps;
  const ExtractionResult r =
      run_extraction(s, in, [&](int k, double, const EquilibriumReport&) { steps.push_back(k); });
  CHECK(steps == std::vector<int>{1, 2});
  CHECK(r.all_converged);
  CHECK(r.series.rows() == 3); // the input, then one row per step
  CHECK(r.mu_e >= 0.006 * (1 - 1e-12));
  CHECK(r.state.size() + r.removed_id.size() == in.size());
  CHECK(r.state.original_solid_mass > 0);
  for (std::int64_t id : r.removed_id)
    for (std::size_t i = 0; i < in.size(); ++i)
      if (in.id[i] == id)
        CHECK(in.fraction[i] == fine);
  CHECK(r.summary.at("mu_e") == r.mu_e);
  CHECK(r.summary.text.at("criterion") == "random");
  CHECK(r.summary.at("n_removed") == double(r.removed_id.size()));
  for (int k = 0; k < 3; ++k)
    CHECK(r.hold[k] == in.box.stress_target[k]);
  CHECK(run_extraction(s, in).removed_id == r.removed_id); // the seed gives the same ids

  SECTION("settings out of range are refused naming the quantity, not an option") {
    auto message = [&](const ExtractionSettings& b) {
      try {
        run_extraction(b, in);
        return std::string();
      } catch (const UsageError& e) {
        return std::string(e.what());
      }
    };
    ExtractionSettings b = s;
    b.mu_target = 0;
    CHECK(message(b).rfind("mu_e must be > 0", 0) == 0);
    b = s;
    b.dmu = 2 * s.mu_target;
    CHECK(message(b).rfind("delta mu_e must be in", 0) == 0);
    b = s;
    b.mu_target = b.dmu = 0.9;
    CHECK(message(b).rfind("mu_e 0.9", 0) == 0); // more than the fines hold
  }
}
