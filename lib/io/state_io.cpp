#include "io/state_io.hpp"
#include "core/material_check.hpp"
#include "core/version.hpp"
#include "dem/neighbour.hpp"
#include "io/h5.hpp"
#include "io/json.hpp"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <unordered_map>

namespace erodem::io {

double Summary::get(const std::string& k) const {
  auto it = values.find(k);
  if (it == values.end())
    throw InputError("summary value '" + k + "' missing");
  return it->second;
}

std::string now_iso8601() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string join_argv(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    if (i)
      s.push_back(' ');
    s.append(argv[i]);
  }
  return s;
}

InputRef input_ref(const std::string& path) {
  return {path, h5::sha256_file(path)};
}

namespace {

std::vector<double> flat(const std::vector<Vec3>& v) {
  std::vector<double> out(3 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k)
      out[3 * i + k] = v[i][k];
  return out;
}
std::vector<Vec3> unflat(const std::vector<double>& d) {
  std::vector<Vec3> out(d.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = Vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
  return out;
}
std::vector<double> v3(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

/// particles, walls, contacts, stage attributes of one state under `root` ("" or "/snapshots/x")
void write_state_group(h5::File& f, const std::string& root, const State& s) {
  const hsize_t n = s.size();
  const std::string p = root + "/particles/all";
  f.group(p);
  f.write(p + "/id", s.id);
  f.write(p + "/radius", s.radius);
  f.write(p + "/fraction", s.fraction);
  f.write(p + "/position", flat(s.pos), {n, 3});
  f.write(p + "/velocity", flat(s.vel), {n, 3});
  f.write(p + "/angular_velocity", flat(s.angvel), {n, 3});
  // H5MD units (data-schema/state.md "Units"; the validator checks them against the schema)
  f.attr(p + "/radius", "unit", "m");
  f.attr(p + "/position", "unit", "m");
  f.attr(p + "/velocity", "unit", "m s-1");
  f.attr(p + "/angular_velocity", "unit", "rad s-1");
  // H5MD box description (non-periodic cuboid); the walls group holds its position.
  f.group(p + "/box");
  f.attr(p + "/box", "dimension", std::int64_t(3));
  f.attr(p + "/box", "boundary", std::vector<std::string>{"none", "none", "none"});
  f.write(p + "/box/edges", v3(s.box.size()));
  f.write(p + "/box/offset", v3(s.box.lo));
  f.attr(p + "/box/edges", "unit", "m");
  f.attr(p + "/box/offset", "unit", "m");

  const std::string w = root + "/walls";
  f.group(w);
  f.write(w + "/lo", v3(s.box.lo));
  f.write(w + "/hi", v3(s.box.hi));
  f.write(w + "/reference_size", v3(s.box.reference_size));
  f.write(w + "/control", std::vector<std::uint8_t>{static_cast<std::uint8_t>(s.box.control[0]),
                                                    static_cast<std::uint8_t>(s.box.control[1]),
                                                    static_cast<std::uint8_t>(s.box.control[2])});
  f.write(w + "/strain_rate", v3(s.box.strain_rate));
  f.write(w + "/stress_target", v3(s.box.stress_target));
  f.write(w + "/servo_velocity",
          std::vector<double>(s.box.servo_velocity.begin(), s.box.servo_velocity.end()));
  for (const char* q : {"/lo", "/hi", "/reference_size"})
    f.attr(w + q, "unit", "m");
  f.attr(w + "/strain_rate", "unit", "s-1");
  f.attr(w + "/stress_target", "unit", "Pa");
  f.attr(w + "/servo_velocity", "unit", "m s-1");

  const std::string c = root + "/contacts";
  f.group(c);
  const hsize_t m = s.contacts.size();
  std::vector<std::int64_t> pair(2 * m);
  std::vector<double> fn(m), ft(3 * m);
  for (std::size_t k = 0; k < m; ++k) {
    const Contact& ct = s.contacts[k];
    pair[2 * k] = s.id.at(static_cast<std::size_t>(ct.a));
    pair[2 * k + 1] = ct.b >= 0 ? s.id.at(static_cast<std::size_t>(ct.b)) : ct.b;
    fn[k] = ct.fn;
    for (int d = 0; d < 3; ++d)
      ft[3 * k + d] = ct.ft[d];
  }
  f.write(c + "/pair", pair, {m, 2});
  f.write(c + "/normal_force", fn);
  f.write(c + "/tangential_force", ft, {m, 3});
  f.attr(c + "/normal_force", "unit", "N");
  f.attr(c + "/tangential_force", "unit", "N");

  const std::string st = root.empty() ? "/stage" : root + "/stage";
  f.group(st);
  f.attr(st, "time", s.time);
  f.attr(st, "step", s.step);
  f.attr(st, "dt", s.dt);
  f.attr(st, "original_solid_mass", s.original_solid_mass);
}

State read_state_group(const h5::File& f, const std::string& root) {
  State s;
  const std::string p = root + "/particles/all";
  if (!f.is_group(p))
    f.fail(p, "missing (not a state?)");
  auto ids = f.read_int64(p + "/id", {0});
  const hsize_t n = ids.size();
  s.resize(n);
  s.id = ids;
  s.radius = f.read_double(p + "/radius", {n});
  s.fraction = f.read_uint8(p + "/fraction", {n});
  s.pos = unflat(f.read_double(p + "/position", {n, 3}));
  s.vel = unflat(f.read_double(p + "/velocity", {n, 3}));
  s.angvel = unflat(f.read_double(p + "/angular_velocity", {n, 3}));

  const std::string w = root + "/walls";
  auto lo = f.read_double(w + "/lo", {3}), hi = f.read_double(w + "/hi", {3});
  auto ref = f.read_double(w + "/reference_size", {3});
  auto ctl = f.read_uint8(w + "/control", {3});
  auto sr = f.read_double(w + "/strain_rate", {3}), tg = f.read_double(w + "/stress_target", {3});
  for (int k = 0; k < 3; ++k) {
    s.box.lo[k] = lo[k];
    s.box.hi[k] = hi[k];
    s.box.reference_size[k] = ref[k];
    if (ctl[k] > 2)
      f.fail(w + "/control", "value " + std::to_string(ctl[k]) + " is not 0, 1 or 2");
    s.box.control[k] = static_cast<AxisControl>(ctl[k]);
    s.box.strain_rate[k] = sr[k];
    s.box.stress_target[k] = tg[k];
  }
  if (f.exists(w + "/servo_velocity")) { // absent in files of before 2026-12-16: 0
    auto sv = f.read_double(w + "/servo_velocity", {6});
    for (int i = 0; i < 6; ++i) {
      if (!std::isfinite(sv[i]))
        f.fail(w + "/servo_velocity", "value " + std::to_string(i) + " is not finite");
      s.box.servo_velocity[i] = sv[i];
    }
  }

  const std::string c = root + "/contacts";
  auto pair = f.read_int64(c + "/pair", {0, 2});
  const hsize_t m = pair.size() / 2;
  auto fn = f.read_double(c + "/normal_force", {m});
  auto ft = f.read_double(c + "/tangential_force", {m, 3});
  std::unordered_map<std::int64_t, std::int64_t> index;
  index.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (!index.emplace(s.id[i], static_cast<std::int64_t>(i)).second)
      f.fail(p + "/id", "duplicate particle id " + std::to_string(s.id[i]));
  s.contacts.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    Contact& ct = s.contacts[k];
    auto ia = index.find(pair[2 * k]);
    if (ia == index.end())
      f.fail(c + "/pair", "row " + std::to_string(k) + " names unknown particle id " +
                              std::to_string(pair[2 * k]));
    ct.a = ia->second;
    std::int64_t b = pair[2 * k + 1];
    if (b < 0) {
      if (b < -n_walls)
        f.fail(c + "/pair",
               "row " + std::to_string(k) + ": wall code " + std::to_string(b) + " is not -1..-6");
      ct.b = b;
    } else {
      auto ib = index.find(b);
      if (ib == index.end())
        f.fail(c + "/pair",
               "row " + std::to_string(k) + " names unknown particle id " + std::to_string(b));
      ct.b = ib->second;
    }
    ct.fn = fn[k];
    ct.ft = Vec3(ft[3 * k], ft[3 * k + 1], ft[3 * k + 2]);
  }

  const std::string st = root.empty() ? "/stage" : root + "/stage";
  s.time = f.attr_double(st, "time");
  s.step = f.attr_int(st, "step");
  s.dt = f.attr_double(st, "dt");
  s.original_solid_mass = f.attr_double(st, "original_solid_mass");
  return s;
}

} // namespace

Provenance read_provenance(const h5::File& f) {
  Provenance pv;
  const std::string g = "/provenance";
  pv.tool = f.attr_string(g, "tool");
  pv.project_version = f.attr_string(g, "project_version");
  pv.command_line = f.attr_string(g, "command_line");
  pv.parameters_json = f.attr_string(g, "parameters");
  if (f.attr_int(g, "has_seed"))
    pv.seed = static_cast<std::uint64_t>(f.attr_int(g, "seed"));
  pv.wall_time_s = f.attr_double(g, "wall_time_s");
  pv.created = f.attr_string(g, "created");
  auto paths = f.read_strings(g + "/input_path");
  auto hashes = f.read_strings(g + "/input_sha256");
  if (paths.size() != hashes.size())
    f.fail(g, "input_path and input_sha256 differ in length");
  for (std::size_t i = 0; i < paths.size(); ++i)
    pv.inputs.push_back({paths[i], hashes[i]});
  return pv;
}

void write_provenance(h5::File& f, const Provenance& pv) {
  if (!pv.parameters_json.empty() &&
      !nlohmann::json::parse(pv.parameters_json, nullptr, false).is_object())
    throw Error(Exit::internal, "provenance parameters are not a JSON object");
  f.group("/provenance");
  f.attr("/provenance", "tool", pv.tool);
  f.attr("/provenance", "project_version",
         pv.project_version.empty() ? std::string(version()) : pv.project_version);
  f.attr("/provenance", "command_line", pv.command_line);
  f.attr("/provenance", "parameters",
         pv.parameters_json.empty() ? std::string("{}") : pv.parameters_json);
  f.attr("/provenance", "has_seed", std::int64_t(pv.seed.has_value()));
  f.attr("/provenance", "seed", static_cast<std::int64_t>(pv.seed.value_or(0)));
  f.attr("/provenance", "wall_time_s", pv.wall_time_s);
  f.attr("/provenance", "created", pv.created.empty() ? now_iso8601() : pv.created);
  std::vector<std::string> paths, hashes;
  for (auto& in : pv.inputs) {
    paths.push_back(in.path);
    hashes.push_back(in.sha256);
  }
  f.write_strings("/provenance/input_path", paths);
  f.write_strings("/provenance/input_sha256", hashes);
}

void validate_state(const State& s, const std::string& where) {
  auto bad = [&](const std::string& what) { throw InputError(where + ": " + what); };
  const std::size_t n = s.size();
  if (s.id.size() != n || s.pos.size() != n || s.vel.size() != n || s.angvel.size() != n ||
      s.fraction.size() != n)
    bad("per-particle arrays differ in length");
  double edge = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(s.box.lo[k]) || !std::isfinite(s.box.hi[k]) || !(s.box.hi[k] > s.box.lo[k]))
      bad("walls: box is empty or not finite on axis " + std::to_string(k + 1));
    edge = std::min(edge, s.box.hi[k] - s.box.lo[k]);
  }
  if (!std::isfinite(s.dt) || s.dt < 0)
    bad("/stage@dt = " + std::to_string(s.dt) + " (must be finite and >= 0)");
  for (std::size_t i = 0; i < n; ++i) {
    const std::string who =
        "particle id " + std::to_string(s.id[i]) + " (index " + std::to_string(i) + ")";
    if (!std::isfinite(s.radius[i]) || !(s.radius[i] > 0))
      bad("/particles/all/radius: " + who + " has radius " + std::to_string(s.radius[i]) +
          " (must be finite and > 0)");
    // a radius above the smallest edge overlaps both walls of that axis by more than
    // half of it (the health check stops at half): no DEM state, and no cloud
    if (s.radius[i] > edge)
      bad("/particles/all/radius: " + who + " has radius " + std::to_string(s.radius[i]) +
          " m, larger than the box (smallest edge " + std::to_string(edge) + " m)");
    if (!s.pos[i].allFinite())
      bad("/particles/all/position: " + who + " is not finite");
    if (!s.vel[i].allFinite() || !s.angvel[i].allFinite())
      bad("/particles/all/velocity: " + who + " is not finite");
    if (s.fraction[i] > 1)
      bad("/particles/all/fraction: " + who + " has fraction " + std::to_string(s.fraction[i]) +
          " (0 coarse, 1 fine)");
    for (int k = 0; k < 3; ++k)
      if (s.pos[i][k] < s.box.lo[k] || s.pos[i][k] > s.box.hi[k])
        bad("/particles/all/position: " + who + " lies outside the box on axis " +
            std::to_string(k + 1));
  }
  // impossible overlaps: a pair overlapping by the smaller radius or more (two particles
  // at one centre, one inside the other). The DEM's health check stops far below this
  // (dem::Options::max_overlap, 0.9 of the smaller radius), so no erodem run writes one.
  {
    const dem::PairList pl = dem::find_pairs(s.pos, s.radius, 0.0, 0);
    for (std::size_t k = 0; k < pl.a.size(); ++k) {
      const std::int32_t a = pl.a[k], b = pl.b[k];
      const double delta = s.radius[a] + s.radius[b] - (s.pos[b] - s.pos[a]).norm();
      if (delta >= std::min(s.radius[a], s.radius[b]))
        bad("/particles/all/position: particles id " + std::to_string(s.id[a]) + " and id " +
            std::to_string(s.id[b]) + " overlap by " + std::to_string(delta) +
            " m, at least the smaller radius (" +
            std::to_string(std::min(s.radius[a], s.radius[b])) + " m): not a packing");
    }
  }
  for (std::size_t k = 0; k < s.contacts.size(); ++k) {
    const Contact& c = s.contacts[k];
    if (!std::isfinite(c.fn) || c.fn < 0 || !c.ft.allFinite())
      bad("/contacts: row " + std::to_string(k) + " has a negative or non-finite force");
    if (c.a < 0 || static_cast<std::size_t>(c.a) >= n ||
        (c.b >= 0 && static_cast<std::size_t>(c.b) >= n) || c.b < -n_walls)
      bad("/contacts: row " + std::to_string(k) + " refers to no particle");
  }
}

void write_state_file(const std::string& path, const StateFile& sf) {
  validate_state(sf.state, "internal: state to write to " + path);
  h5::AtomicOutput out(path);
  {
    h5::File f = h5::File::create(out.temp_path());
    f.attr("/", "schema", state_schema);
    f.attr("/", "schema_version", std::int64_t(state_schema_version));
    f.attr("/", "units", std::int64_t(1)); // datasets carry H5MD `unit` attributes
    f.attr("/", "kind", sf.kind);
    // H5MD header (reference layout, see data-schema/state.md)
    f.group("/h5md");
    f.attr("/h5md", "version", std::vector<std::int64_t>{1, 1});
    f.group("/h5md/author");
    f.attr("/h5md/author", "name", "erodem");
    f.group("/h5md/creator");
    f.attr("/h5md/creator", "name", "erodem");
    f.attr("/h5md/creator", "version", version());

    write_state_group(f, "", sf.state);
    f.group("/material");
    const Material& m = sf.state.material;
    f.attr("/material", "density", m.density);
    f.attr("/material", "kn_over_d", m.kn_over_d);
    f.attr("/material", "kt_over_kn", m.kt_over_kn);
    f.attr("/material", "friction_deg", m.friction_deg);
    f.attr("/material", "damping", m.damping);
    f.attr("/material", "dt_safety", m.dt_safety);

    f.group("/summary");
    for (auto& [k, v] : sf.summary.values)
      f.attr("/summary", k, v);
    for (auto& [k, v] : sf.summary.text)
      f.attr("/summary", k, v);

    // H5MD observables: one group per column with step, time, value.
    const Series& se = sf.series;
    if (se.rows() > 0) {
      f.group("/observables");
      std::vector<double> steps, times;
      for (std::size_t i = 0; i < se.names.size(); ++i) {
        if (se.names[i] == "step")
          steps = se.columns[i];
        if (se.names[i] == "time")
          times = se.columns[i];
      }
      const std::size_t rows = se.rows();
      std::vector<std::int64_t> step_i(rows);
      for (std::size_t r = 0; r < rows; ++r)
        step_i[r] = steps.empty() ? std::int64_t(r) : std::int64_t(steps[r]);
      if (times.empty())
        times.assign(rows, 0.0);
      std::vector<std::string> order;
      for (std::size_t i = 0; i < se.names.size(); ++i) {
        if (se.names[i] == "step" || se.names[i] == "time")
          continue;
        if (se.columns[i].size() != rows)
          throw Error(Exit::internal, "series column " + se.names[i] + " has a different length");
        const std::string g = "/observables/" + se.names[i];
        f.write(g + "/value", se.columns[i]);
        f.write(g + "/step", step_i);
        f.write(g + "/time", times);
        f.attr(g + "/time", "unit", "s");
        order.push_back(se.names[i]);
      }
      f.attr("/observables", "columns", order);
    }
    if (!sf.snapshots.empty()) {
      f.group("/snapshots");
      std::vector<std::string> labels;
      for (auto& sn : sf.snapshots) {
        validate_state(sn.state, "internal: snapshot " + sn.label);
        write_state_group(f, "/snapshots/" + sn.label, sn.state);
        labels.push_back(sn.label);
      }
      f.attr("/snapshots", "labels", labels);
    }
    if (!sf.removed_id.empty()) {
      if (sf.removed_step.size() != sf.removed_id.size())
        throw Error(Exit::internal, "removed_id/removed_step differ in length");
      f.write("/removed/id", sf.removed_id);
      f.write("/removed/step", sf.removed_step);
    }
    write_provenance(f, sf.provenance);
  }
  out.commit();
}

StateFile read_state_file(const std::string& path, const ReadOptions& opt) {
  h5::File f = h5::File::open_read(path);
  StateFile sf;
  if (!f.has_attr("/", "schema"))
    f.fail("/", "no 'schema' attribute: not an erodem file");
  std::string schema = f.attr_string("/", "schema");
  if (schema != state_schema)
    f.fail("/", "is a '" + schema + "' file, not a state file (" + state_schema + ")");
  std::int64_t ver = f.attr_int("/", "schema_version");
  if (ver > state_schema_version)
    f.fail("/", "schema version " + std::to_string(ver) + " is newer than this build supports (" +
                    std::to_string(state_schema_version) + ")");
  if (ver < 1)
    f.fail("/", "invalid schema version " + std::to_string(ver));
  sf.kind = f.attr_string("/", "kind");
  if (!opt.accept_kinds.empty()) {
    bool ok = false;
    std::string list;
    for (auto& k : opt.accept_kinds) {
      ok |= k == sf.kind;
      if (!list.empty())
        list.append(", ");
      list.append(k);
    }
    if (!ok)
      f.fail("/", "kind is '" + sf.kind + "', expected one of: " + list);
  }
  sf.state = read_state_group(f, "");
  Material& m = sf.state.material;
  m.density = f.attr_double("/material", "density");
  m.kn_over_d = f.attr_double("/material", "kn_over_d");
  m.kt_over_kn = f.attr_double("/material", "kt_over_kn");
  m.friction_deg = f.attr_double("/material", "friction_deg");
  m.damping = f.attr_double("/material", "damping");
  m.dt_safety = f.attr_double("/material", "dt_safety");
  if (const std::string bad = material_problem(m); !bad.empty())
    f.fail("/material", bad);
  validate_state(sf.state, path);

  for (auto& name : f.attr_names("/summary")) {
    if (f.has_attr("/summary", name)) {
      try {
        sf.summary.values[name] = f.attr_double("/summary", name);
      } catch (const InputError&) {
        sf.summary.text[name] = f.attr_string("/summary", name);
      }
    }
  }
  if (f.is_group("/observables")) {
    std::vector<std::int64_t> steps;
    std::vector<double> times;
    // in writing order (the columns attribute), so that a resumed run writes its columns in
    // the order of an uninterrupted one; children() would be alphabetical
    std::vector<std::string> names = f.children("/observables");
    if (f.has_attr("/observables", "columns")) {
      std::vector<std::string> cols = f.attr_strings("/observables", "columns");
      std::vector<std::string> a = cols, b = names;
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      if (a == b)
        names = std::move(cols);
    }
    for (auto& name : names) {
      const std::string g = "/observables/" + name;
      auto v = f.read_double(g + "/value", {0});
      if (steps.empty()) {
        steps = f.read_int64(g + "/step", {v.size()});
        times = f.read_double(g + "/time", {v.size()});
      }
      if (v.size() != steps.size())
        f.fail(g + "/value", "length differs from the other observables");
      sf.series.names.push_back(name);
      sf.series.columns.push_back(std::move(v));
    }
    sf.series.names.push_back("step");
    sf.series.columns.emplace_back(steps.begin(), steps.end());
    sf.series.names.push_back("time");
    sf.series.columns.push_back(times);
  }
  if (opt.snapshots && f.is_group("/snapshots")) {
    // in writing order (the labels attribute); children() would be alphabetical
    const auto labels = f.has_attr("/snapshots", "labels") ? f.attr_strings("/snapshots", "labels")
                                                           : f.children("/snapshots");
    for (auto& label : labels) {
      Snapshot sn{label, read_state_group(f, "/snapshots/" + label)};
      sn.state.material = sf.state.material;
      validate_state(sn.state, path + ": /snapshots/" + label);
      sf.snapshots.push_back(std::move(sn));
    }
  }
  if (f.is_group("/removed")) {
    sf.removed_id = f.read_int64("/removed/id", {0});
    sf.removed_step = f.read_int64("/removed/step", {sf.removed_id.size()});
  }
  sf.provenance = read_provenance(f);
  return sf;
}

} // namespace erodem::io
