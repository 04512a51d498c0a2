// Unit tests of lib/io: state round trip, atomic output, and rejection of bad files.
#include "core/error.hpp"
#include "io/h5.hpp"
#include "io/json.hpp"
#include "io/state_io.hpp"
#include "tool_runner.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sys/wait.h>
#include <unistd.h>

using namespace erodem;
namespace fs = std::filesystem;

namespace {
std::string tmpdir() {
  // removed at exit; made again where a test case has removed it
  static const std::string d = test::temp_dir("test_io");
  fs::create_directories(d);
  return d;
}

io::StateFile small_file() {
  io::StateFile sf;
  State& s = sf.state;
  s.resize(3);
  s.id = {10, 11, 12};
  s.radius = {1e-3, 2e-3, 0.5e-3};
  s.pos = {Vec3(0.002, 0.002, 0.002), Vec3(0.0049, 0.002, 0.002), Vec3(0.008, 0.008, 0.008)};
  s.vel[1] = Vec3(0.1, -0.2, 0.3);
  s.angvel[2] = Vec3(1, 2, 3);
  s.fraction = {coarse, coarse, fine};
  s.box.lo = Vec3(0, 0, 0);
  s.box.hi = Vec3(0.01, 0.01, 0.01);
  s.box.reference_size = Vec3(0.0101, 0.0102, 0.0103);
  s.box.strain_rate = Vec3(0.5, 0, 0);
  s.material = {2650.0, 1.5e8, 0.45, 22.5, 0.2, 0.6}; // every field off its default
  s.box.control = {AxisControl::strain, AxisControl::stress, AxisControl::stress};
  s.box.stress_target = Vec3(0, 1e5, 1e5);
  s.contacts.push_back({0, 1, 1.5, Vec3(0, 0.1, 0)});
  s.contacts.push_back({2, wall_code(5), 0.25, Vec3::Zero()});
  s.time = 1.25;
  s.step = 42;
  s.dt = 1e-6;
  s.original_solid_mass = 3.0;
  sf.kind = "compacted";
  sf.summary.set("e", 0.5);
  sf.summary.set("note", std::string("hello"));
  sf.series.push("eps_1", 0.0);
  sf.series.push("eps_1", 0.01);
  sf.series.push("q", 1.0);
  sf.series.push("q", 2.0);
  sf.provenance.tool = "test";
  sf.provenance.seed = 7;
  sf.provenance.parameters_json = R"({"a": 1})";
  sf.provenance.inputs.push_back({"in.h5", std::string(64, 'a')});
  return sf;
}
} // namespace

TEST_CASE("state file round trip keeps every field", "[io]") {
  auto path = tmpdir() + "/rt.h5";
  auto sf = small_file();
  io::write_state_file(path, sf);
  auto rd = io::read_state_file(path);
  CHECK(rd.kind == "compacted");
  const State& a = sf.state;
  const State& b = rd.state;
  REQUIRE(b.size() == 3);
  CHECK(b.id == a.id);
  CHECK(b.radius == a.radius);
  CHECK(b.fraction == a.fraction);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(b.pos[i] == a.pos[i]);
    CHECK(b.vel[i] == a.vel[i]);
    CHECK(b.angvel[i] == a.angvel[i]);
  }
  CHECK(b.box.lo == a.box.lo);
  CHECK(b.box.hi == a.box.hi);
  CHECK(b.box.control == a.box.control);
  CHECK(b.box.stress_target == a.box.stress_target);
  CHECK(b.box.reference_size == a.box.reference_size);
  CHECK(b.box.strain_rate == a.box.strain_rate);
  CHECK(b.material.density == a.material.density);
  CHECK(b.material.kn_over_d == a.material.kn_over_d);
  CHECK(b.material.kt_over_kn == a.material.kt_over_kn);
  CHECK(b.material.friction_deg == a.material.friction_deg);
  CHECK(b.material.damping == a.material.damping);
  CHECK(b.material.dt_safety == a.material.dt_safety);
  REQUIRE(b.contacts.size() == 2);
  for (std::size_t c = 0; c < 2; ++c) {
    CHECK(b.contacts[c].a == a.contacts[c].a);
    CHECK(b.contacts[c].b == a.contacts[c].b);
    CHECK(b.contacts[c].fn == a.contacts[c].fn);
    CHECK(b.contacts[c].ft == a.contacts[c].ft);
  }
  CHECK(b.contacts[1].b == wall_code(5));
  CHECK(b.time == 1.25);
  CHECK(b.step == 42);
  CHECK(b.dt == 1e-6);
  CHECK(b.original_solid_mass == 3.0);
  CHECK(rd.summary.get("e") == 0.5);
  CHECK(rd.summary.text.at("note") == "hello");
  CHECK(rd.series.columns[rd.series.column("q")] == std::vector<double>{1.0, 2.0});
  CHECK(rd.series.columns[rd.series.column("eps_1")] == std::vector<double>{0.0, 0.01});
  CHECK(rd.provenance.tool == "test");
  CHECK(rd.provenance.parameters_json == sf.provenance.parameters_json);
  REQUIRE(rd.provenance.inputs.size() == 1);
  CHECK(rd.provenance.inputs[0].path == "in.h5");
  CHECK(rd.provenance.inputs[0].sha256 == std::string(64, 'a'));
  CHECK(rd.provenance.seed == std::optional<std::uint64_t>(7));
}

TEST_CASE("bad files are rejected with the right error kind", "[io]") {
  auto d = tmpdir();
  CHECK_THROWS_AS(io::read_state_file(d + "/missing.h5"), IoError);
  { std::ofstream(d + "/text.h5") << "not hdf5 at all\n"; }
  CHECK_THROWS_AS(io::read_state_file(d + "/text.h5"), InputError);

  // truncated copy of a good file
  auto good = d + "/good.h5";
  io::write_state_file(good, small_file());
  auto size = fs::file_size(good);
  fs::copy_file(good, d + "/trunc.h5", fs::copy_options::overwrite_existing);
  fs::resize_file(d + "/trunc.h5", size / 2);
  CHECK_THROWS_AS(io::read_state_file(d + "/trunc.h5"), InputError);

  // another kind, newer version, mis-shaped dataset
  {
    auto f = h5::File::create(d + "/other.h5");
    f.attr("/", "schema", "erodem.porenet");
    f.attr("/", "schema_version", std::int64_t(1));
  }
  CHECK_THROWS_WITH(io::read_state_file(d + "/other.h5"), Catch::Contains("not a state file"));
  {
    auto f = h5::File::create(d + "/newer.h5");
    f.attr("/", "schema", io::state_schema);
    f.attr("/", "schema_version", std::int64_t(99));
  }
  CHECK_THROWS_WITH(io::read_state_file(d + "/newer.h5"), Catch::Contains("newer"));
  // wrong kind
  io::ReadOptions ro;
  ro.accept_kinds = {"sample"};
  CHECK_THROWS_WITH(io::read_state_file(good, ro), Catch::Contains("kind is 'compacted'"));
}

TEST_CASE("invalid particle data is rejected", "[io]") {
  auto d = tmpdir();
  auto sf = small_file();
  sf.state.radius[1] = -1.0;
  CHECK_THROWS_AS(io::write_state_file(d + "/neg.h5", sf), InputError);
  CHECK_FALSE(fs::exists(d + "/neg.h5"));
  sf = small_file();
  sf.state.radius[0] = std::nan("");
  CHECK_THROWS_WITH(io::validate_state(sf.state, "x"), Catch::Contains("radius"));
  sf = small_file();
  sf.state.pos[2] = Vec3(1, 0, 0);
  CHECK_THROWS_WITH(io::validate_state(sf.state, "x"), Catch::Contains("outside the box"));
  // impossible states (data-schema/state.md): two particles at one centre, one deep inside another,
  // a particle larger than the box, a time step that is not a number or negative
  sf = small_file();
  sf.state.pos[2] = sf.state.pos[0];
  CHECK_THROWS_WITH(io::validate_state(sf.state, "x"), Catch::Contains("id 10 and id 12 overlap"));
  sf = small_file();
  sf.state.pos[1] = Vec3(0.0029, 0.002, 0.002); // overlap 2.1 mm > the smaller radius 1 mm
  CHECK_THROWS_AS(io::validate_state(sf.state, "x"), InputError);
  sf = small_file();
  sf.state.pos[1] = Vec3(0.0039, 0.002, 0.002); // overlap 1.1 mm >= the smaller radius 1 mm
  CHECK_THROWS_AS(io::validate_state(sf.state, "x"), InputError);
  sf = small_file();
  sf.state.pos[1] = Vec3(0.0041, 0.002, 0.002); // overlap 0.9 mm: a (deep) contact, accepted
  CHECK_NOTHROW(io::validate_state(sf.state, "x"));
  sf = small_file();
  sf.state.radius[2] = 1.0;
  CHECK_THROWS_WITH(io::validate_state(sf.state, "x"), Catch::Contains("larger than the box"));
  sf = small_file();
  sf.state.dt = std::nan("");
  CHECK_THROWS_WITH(io::validate_state(sf.state, "x"), Catch::Contains("/stage@dt"));
  sf.state.dt = -1e-6;
  CHECK_THROWS_WITH(io::validate_state(sf.state, "x"), Catch::Contains("/stage@dt"));
  sf.state.dt = 0.0; // a fresh sample: no step taken yet
  CHECK_NOTHROW(io::validate_state(sf.state, "x"));
}

TEST_CASE("atomic output leaves nothing when not committed", "[io]") {
  auto path = tmpdir() + "/atomic.h5";
  {
    h5::AtomicOutput out(path);
    auto f = h5::File::create(out.temp_path());
    f.attr("/", "schema", "x");
    CHECK(fs::exists(out.temp_path()));
  }
  CHECK_FALSE(fs::exists(path));
  CHECK_FALSE(fs::exists(path + ".tmp-" + std::to_string(::getpid())));
  CHECK_THROWS_AS(h5::check_writable("/nonexistent_dir_xyz/out.h5"), IoError);
}

namespace {
// forks a child that makes an AtomicOutput for `final_path`, writes its temporary file and
// stops itself with `sig`; returns the child's pid after it ended by that signal
pid_t child_stopped_while_writing(const std::string& final_path, int sig) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    // a plain process: without the test framework's own fatal-signal handlers
    for (int s : {SIGTERM, SIGINT, SIGHUP, SIGQUIT})
      std::signal(s, SIG_DFL);
    h5::AtomicOutput out(final_path);
    std::ofstream(out.temp_path()) << "half a file";
    std::raise(sig);
    ::_exit(0); // not reached
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == sig);
  return pid;
}
} // namespace

TEST_CASE("a stopped or killed writer leaves no temporary file", "[io]") {
  const std::string d = tmpdir() + "/signals";
  fs::create_directories(d);
  const std::string fin = d + "/out.h5";
  // SIGTERM, SIGINT: the handler unlinks the temporary, then the signal ends the process
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    const pid_t pid = child_stopped_while_writing(fin, sig);
    CHECK_FALSE(fs::exists(fin + ".tmp-" + std::to_string(pid)));
    CHECK_FALSE(fs::exists(fin));
  }
  // SIGKILL cannot be handled: the next writer of the same name sweeps the debris of a
  // process that is gone, and leaves a live process's temporary alone
  const pid_t pid = child_stopped_while_writing(fin, SIGKILL);
  const std::string debris = fin + ".tmp-" + std::to_string(pid);
  CHECK(fs::exists(debris));
  const std::string live = fin + ".tmp-1"; // pid 1 exists
  std::ofstream(live) << "someone else's";
  {
    h5::AtomicOutput again(fin);
    CHECK_FALSE(fs::exists(debris));
    CHECK(fs::exists(live));
  }
  fs::remove(live);
  // two outputs committed together
  {
    h5::AtomicOutput a(d + "/a.h5"), b(d + "/b.h5");
    std::ofstream(a.temp_path()) << "a";
    std::ofstream(b.temp_path()) << "b";
    h5::commit_together(a, b);
  }
  CHECK(fs::exists(d + "/a.h5"));
  CHECK(fs::exists(d + "/b.h5"));
  CHECK(std::distance(fs::directory_iterator(d), fs::directory_iterator()) == 2);
  fs::remove_all(d);
}

TEST_CASE("a damaged file is refused by its content checksum, before HDF5 reads it", "[io]") {
  const std::string d = tmpdir() + "/checksum";
  fs::create_directories(d);
  const std::string good = d + "/good.h5";
  io::write_state_file(good, small_file());
  const std::string bytes = [&] {
    std::ifstream in(good, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }();
  REQUIRE(bytes.size() > 2048);
  CHECK(bytes.compare(0, 17, "erodem-sha256 v1 ") == 0);
  CHECK(bytes.compare(512, 4, "\x89HDF") == 0);
  // the stamp is the SHA-256 of everything after the 512-byte user block
  {
    std::ofstream(d + "/tail") << bytes.substr(512);
    CHECK(bytes.substr(17, 64) == h5::sha256_file(d + "/tail"));
  }
  CHECK_NOTHROW(io::read_state_file(good));
  // one flipped bit anywhere: user block, superblock, object headers, heaps, raw data
  const std::string bad = d + "/bad.h5";
  int refused = 0, n = 0;
  for (std::size_t i = 0; i < bytes.size(); i += 37, ++n) {
    std::string m = bytes;
    m[i] = static_cast<char>(m[i] ^ (1 << (i % 8)));
    std::ofstream(bad, std::ios::binary | std::ios::trunc) << m;
    try {
      io::read_state_file(bad);
    } catch (const InputError&) {
      ++refused;
    }
  }
  CHECK(refused == n);
  // a file whose user block was cleared (or one from another program) is read unchecked
  std::string cleared = bytes;
  std::fill(cleared.begin(), cleared.begin() + 512, '\0');
  std::ofstream(bad, std::ios::binary | std::ios::trunc) << cleared;
  CHECK(io::read_state_file(bad).state.size() == 3);
  fs::remove_all(d);
}

TEST_CASE("sha256 of a known string", "[io]") {
  auto p = tmpdir() + "/abc.txt";
  std::ofstream(p) << "abc";
  CHECK(h5::sha256_file(p) == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST_CASE("JSON text: doubles round-trip, NaN is null, any bytes give valid JSON", "[io]") {
  const double xs[] = {0.1,
                       1.0 / 3.0,
                       -2.5e-300,
                       std::numeric_limits<double>::denorm_min(),
                       std::numeric_limits<double>::max(),
                       6.02214076e23,
                       -0.0};
  io::Json j = io::Json::object();
  j["b"] = 1;
  j["a"] = io::Json::array();
  for (double x : xs)
    j["a"].push_back(x);
  j["nan"] = std::numeric_limits<double>::quiet_NaN();
  j["text"] = std::string("quote \" backslash \\ tab \t nul ") + '\0' + " bad \xff\xfe byte";
  const std::string t = io::dump_json(j);
  const auto r = io::Json::parse(t); // throws on invalid JSON
  REQUIRE(r.at("a").size() == std::size(xs));
  for (std::size_t i = 0; i < std::size(xs); ++i) {
    const double y = r.at("a")[i].get<double>();
    CHECK(y == xs[i]);
    CHECK(std::signbit(y) == std::signbit(xs[i]));
  }
  CHECK(r.at("nan").is_null());
  CHECK(r.begin().key() == "b"); // insertion order kept
  CHECK(r.at("text").get<std::string>().find("quote \" backslash \\ tab \t nul ") == 0);
  CHECK(io::dump_json(io::Json::parse(io::dump_json(j, 2))) == t);
}

TEST_CASE("same_json: equal values however spelled, text that is not JSON as text", "[io]") {
  // compact's checkpoint tag as the hand writer of before spelled it, and as dump_json does
  const std::string before = "{\"phi\": -1, \"dr\": 0.59999999999999998, \"threads\": 2, "
                             "\"unbalanced_measure\": 2}";
  io::Json j = io::Json::object();
  j["phi"] = -1.0;
  j["dr"] = 0.6;
  j["threads"] = 2;
  j["unbalanced_measure"] = 2.0;
  CHECK(io::same_json(before, io::dump_json(j)));
  CHECK(io::same_json(R"({"a": 1, "b": "x"})", R"({"b":"x","a":1e0})"));
  j["dr"] = 0.6000000000000001;
  CHECK(!io::same_json(before, io::dump_json(j)));
  CHECK(!io::same_json(R"({"a": 1})", R"({"a": "1"})"));
  CHECK(io::same_json("--input=a.h5;strain_origin=input;", "--input=a.h5;strain_origin=input;"));
  CHECK(!io::same_json("--input=a.h5;", "--input=b.h5;"));
}

TEST_CASE("provenance parameters that are not a JSON object are not written", "[io]") {
  auto d = tmpdir();
  for (const char* bad : {"{\"a\": ", "[1, 2]", "a=1;"}) {
    auto sf = small_file();
    sf.provenance.parameters_json = bad;
    try {
      io::write_state_file(d + "/badparams.h5", sf);
      FAIL("written with parameters " << bad);
    } catch (const Error& e) {
      CHECK(e.code() == Exit::internal);
    }
    CHECK(!fs::exists(d + "/badparams.h5"));
  }
}
