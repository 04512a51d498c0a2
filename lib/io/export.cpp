#include "io/export.hpp"
#include "core/error.hpp"
#include "io/analysis_io.hpp"
#include "io/h5.hpp"
#include "porenet/flow.hpp"
#include <algorithm>
#include <cstdio>
#include <numbers>
#include <sstream>

namespace erodem::io {

namespace {
std::string g17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
    case '&':
      o += "&amp;";
      break;
    case '<':
      o += "&lt;";
      break;
    case '>':
      o += "&gt;";
      break;
    case '"':
      o += "&quot;";
      break;
    default:
      o += c;
    }
  }
  return o;
}

/// <DataItem> of an HDF5 dataset
std::string item(const std::string& file, const std::string& path, const std::string& dims,
                 const char* type, int precision) {
  return "<DataItem Dimensions=\"" + dims + "\" NumberType=\"" + type + "\" Precision=\"" +
         std::to_string(precision) + "\" Format=\"HDF\">" + xml_escape(file) + ":" +
         xml_escape(path) + "</DataItem>";
}

std::string attribute(const std::string& name, const char* kind, const char* centre,
                      const std::string& data) {
  return "<Attribute Name=\"" + name + "\" AttributeType=\"" + kind + "\" Center=\"" + centre +
         "\">" + data + "</Attribute>\n";
}

std::vector<std::int64_t> iota64(std::size_t n) {
  std::vector<std::int64_t> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = std::int64_t(i);
  return v;
}

/// the eight corners of the box (VTK hexahedron order) and its one cell
void box_corners(const Box& b, std::vector<double>& xyz) {
  const double x[2] = {b.lo.x(), b.hi.x()}, y[2] = {b.lo.y(), b.hi.y()},
               z[2] = {b.lo.z(), b.hi.z()};
  const int order[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                           {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (const auto& o : order) {
    xyz.push_back(x[o[0]]);
    xyz.push_back(y[o[1]]);
    xyz.push_back(z[o[2]]);
  }
}
} // namespace

std::string state_text(const State& s) {
  std::string out;
  out.reserve(s.size() * 80);
  for (std::size_t i = 0; i < s.size(); ++i)
    out += g17(s.pos[i].x()) + " " + g17(s.pos[i].y()) + " " + g17(s.pos[i].z()) + " " +
           g17(s.radius[i]) + "\n";
  return out;
}

std::string state_lammps_data(const State& s, const std::string& title) {
  std::string o = "LAMMPS data file (atom_style sphere) from erodem: " + title + "\n\n";
  o += std::to_string(s.size()) + " atoms\n2 atom types\n\n";
  const char* ax[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    o += g17(s.box.lo[k]) + " " + g17(s.box.hi[k]) + " " + ax[k] + "lo " + ax[k] + "hi\n";
  o += "\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < s.size(); ++i)
    o += std::to_string(s.id[i] + 1) + " " + std::to_string(s.fraction[i] == fine ? 2 : 1) + " " +
         g17(2.0 * s.radius[i]) + " " + g17(s.material.density) + " " + g17(s.pos[i].x()) + " " +
         g17(s.pos[i].y()) + " " + g17(s.pos[i].z()) + "\n";
  o += "\nVelocities\n\n";
  for (std::size_t i = 0; i < s.size(); ++i)
    o += std::to_string(s.id[i] + 1) + " " + g17(s.vel[i].x()) + " " + g17(s.vel[i].y()) + " " +
         g17(s.vel[i].z()) + " " + g17(s.angvel[i].x()) + " " + g17(s.angvel[i].y()) + " " +
         g17(s.angvel[i].z()) + "\n";
  return o;
}

ClassesByLabel read_particle_classes(const std::string& path) {
  h5::File f = h5::File::open_read(path);
  if (!f.has_attr("/", "schema") || f.attr_string("/", "schema") != analysis_schema)
    f.fail("/", "not an analysis file (schema " + std::string(analysis_schema) + ")");
  ClassesByLabel out;
  for (const std::string& label : f.children("/analyses")) {
    const std::string p = "/analyses/" + label + "/particles";
    if (!f.exists(p + "/class"))
      continue;
    const auto id = f.read_int64(p + "/id");
    const auto cls = f.read_uint8(p + "/class", {id.size()});
    auto& m = out[label];
    for (std::size_t i = 0; i < id.size(); ++i) {
      if (cls[i] > 2)
        f.fail(p + "/class", "value " + std::to_string(cls[i]) + " is not 0, 1 or 2");
      m[id[i]] = cls[i];
    }
  }
  if (out.empty())
    f.fail("/analyses", "no per-particle classes (analyze-micro --no-particles?)");
  return out;
}

XdmfExport state_xdmf(const StateFile& f, const std::string& state_in_xdmf,
                      const std::string& companion_h5, const std::string& companion_in_xdmf,
                      const ClassesByLabel* classes) {
  struct Frame {
    std::string label, root; // root: HDF5 group of the state ("" = the file root)
    const State* s;
    std::string class_label; // the analysis label that matches it
  };
  std::vector<Frame> frames;
  for (const Snapshot& sn : f.snapshots)
    if (!(sn.state.step == f.state.step && sn.state.time == f.state.time)) // shear's `end` = final
      frames.push_back({sn.label, "/snapshots/" + sn.label, &sn.state, sn.label});
  std::stable_sort(frames.begin(), frames.end(), [](const Frame& a, const Frame& b) {
    return a.s->time < b.s->time || (a.s->time == b.s->time && a.s->step < b.s->step);
  });
  frames.push_back({"final", "", &f.state, "final"});
  // analyze-micro calls the final state "final_state" when a snapshot is called "final"
  if (classes && classes->count("final_state"))
    frames.back().class_label = "final_state";

  h5::File c = h5::File::create(companion_h5);
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<Xdmf Version=\"3.0\">\n<Domain>\n";
  const bool series = frames.size() > 1;
  if (series)
    x << "<Grid Name=\"" << xml_escape(f.kind) << "\" GridType=\"Collection\" "
      << "CollectionType=\"Temporal\">\n";
  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const Frame& fr = frames[fi];
    const State& s = *fr.s;
    const std::size_t n = s.size();
    const std::string N = std::to_string(n);
    const std::string g = "/frames/" + std::to_string(fi);
    c.group(g);
    c.attr(g, "label", fr.label);
    c.attr(g, "time", s.time);
    const std::string pa = fr.root + "/particles/all";
    const std::string geom = "<Geometry GeometryType=\"XYZ\">" +
                             item(state_in_xdmf, pa + "/position", N + " 3", "Float", 8) +
                             "</Geometry>\n";
    x << "<Grid Name=\"" << xml_escape(fr.label) << "\" GridType=\"Collection\" "
      << "CollectionType=\"Spatial\">\n";
    if (series)
      x << "<Time Value=\"" << g17(s.time) << "\"/>\n";
    // particles: points with radius, velocity, fraction, id (in place) and class
    c.write(g + "/vertices", iota64(n), {n, 1});
    x << "<Grid Name=\"particles\" GridType=\"Uniform\">\n"
      << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
      << "\" NodesPerElement=\"1\">" << item(companion_in_xdmf, g + "/vertices", N + " 1", "Int", 8)
      << "</Topology>\n"
      << geom
      << attribute("radius", "Scalar", "Node", item(state_in_xdmf, pa + "/radius", N, "Float", 8))
      << attribute("velocity", "Vector", "Node",
                   item(state_in_xdmf, pa + "/velocity", N + " 3", "Float", 8))
      << attribute("angular_velocity", "Vector", "Node",
                   item(state_in_xdmf, pa + "/angular_velocity", N + " 3", "Float", 8))
      << attribute("fraction", "Scalar", "Node",
                   item(state_in_xdmf, pa + "/fraction", N, "UChar", 1))
      << attribute("id", "Scalar", "Node", item(state_in_xdmf, pa + "/id", N, "Int", 8));
    if (classes) {
      auto it = classes->find(fr.class_label);
      if (it != classes->end()) {
        // 0 skeleton, 1 loose, 2 floating; 3: not in the analysis (removed or added since)
        std::vector<std::uint8_t> cl(n, 3);
        for (std::size_t i = 0; i < n; ++i) {
          auto k = it->second.find(s.id[i]);
          if (k != it->second.end())
            cl[i] = std::uint8_t(k->second);
        }
        c.write(g + "/class", cl);
        x << attribute("class", "Scalar", "Node",
                       item(companion_in_xdmf, g + "/class", N, "UChar", 1));
      }
    }
    x << "</Grid>\n";
    // contacts between particles: lines (particle indices) with f_n and |f_t|
    std::vector<std::int64_t> ln;
    std::vector<double> fn, ft;
    for (const Contact& ct : s.contacts) {
      if (ct.b < 0)
        continue;
      ln.push_back(ct.a);
      ln.push_back(ct.b);
      fn.push_back(ct.fn);
      ft.push_back(ct.ft.norm());
    }
    const std::size_t m = fn.size();
    if (m > 0) {
      const std::string M = std::to_string(m);
      c.write(g + "/contact_pairs", ln, {m, 2});
      c.write(g + "/normal_force", fn);
      c.write(g + "/tangential_force", ft);
      x << "<Grid Name=\"contacts\" GridType=\"Uniform\">\n"
        << "<Topology TopologyType=\"Polyline\" NumberOfElements=\"" << m
        << "\" NodesPerElement=\"2\">"
        << item(companion_in_xdmf, g + "/contact_pairs", M + " 2", "Int", 8) << "</Topology>\n"
        << geom
        << attribute("normal_force", "Scalar", "Cell",
                     item(companion_in_xdmf, g + "/normal_force", M, "Float", 8))
        << attribute("tangential_force", "Scalar", "Cell",
                     item(companion_in_xdmf, g + "/tangential_force", M, "Float", 8))
        << "</Grid>\n";
    }
    // the walls: one hexahedron
    std::vector<double> corners;
    box_corners(s.box, corners);
    c.write(g + "/box_corners", corners, {8, 3});
    c.write(g + "/box_cell", iota64(8), {1, 8});
    x << "<Grid Name=\"walls\" GridType=\"Uniform\">\n"
      << "<Topology TopologyType=\"Hexahedron\" NumberOfElements=\"1\">"
      << item(companion_in_xdmf, g + "/box_cell", "1 8", "Int", 8) << "</Topology>\n"
      << "<Geometry GeometryType=\"XYZ\">"
      << item(companion_in_xdmf, g + "/box_corners", "8 3", "Float", 8) << "</Geometry>\n"
      << "</Grid>\n";
    x << "</Grid>\n";
  }
  if (series)
    x << "</Grid>\n";
  x << "</Domain>\n</Xdmf>\n";
  c.attr("/", "schema", "erodem.xdmf-companion");
  c.attr("/", "schema_version", std::int64_t(1));
  c.attr("/", "state_file", state_in_xdmf);
  return {x.str()};
}

XdmfExport porenet_xdmf(const PorenetFile& f, const std::string& companion_h5,
                        const std::string& companion_in_xdmf) {
  const auto& pores = f.graph.pores;
  const auto& cons = f.graph.constrictions;
  const std::size_t np = pores.size();
  std::vector<double> xyz, rad, vvol, vol, deq;
  for (const auto& p : pores) {
    for (int d = 0; d < 3; ++d)
      xyz.push_back(p.centre[d]);
    rad.push_back(p.radius);
    vvol.push_back(p.void_volume);
    vol.push_back(p.volume);
    deq.push_back(p.eq_diameter());
  }
  std::vector<std::int64_t> lines;
  std::vector<double> crad, carea;
  std::vector<std::uint8_t> boundary;
  std::size_t npts = np;
  for (const auto& k : cons) {
    lines.push_back(k.pore_a);
    if (k.pore_b >= 0) {
      lines.push_back(k.pore_b);
      boundary.push_back(0);
    } else { // a boundary constriction: a line from its pore to its centre
      for (int d = 0; d < 3; ++d)
        xyz.push_back(k.centre[d]);
      lines.push_back(std::int64_t(npts++));
      boundary.push_back(std::uint8_t(1 + wall_of_code(k.pore_b)));
    }
    crad.push_back(k.radius);
    carea.push_back(k.area);
  }
  // point data for the added boundary points: 0 (they are not pores)
  for (std::size_t i = np; i < npts; ++i) {
    rad.push_back(0);
    vvol.push_back(0);
    vol.push_back(0);
    deq.push_back(0);
  }
  h5::File c = h5::File::create(companion_h5);
  c.attr("/", "schema", "erodem.xdmf-companion");
  c.attr("/", "schema_version", std::int64_t(1));
  c.write("/points", xyz, {npts, 3});
  c.write("/vertices", iota64(np), {np, 1});
  c.write("/pore_inscribed_radius", rad);
  c.write("/pore_void_volume", vvol);
  c.write("/pore_volume", vol);
  c.write("/pore_equivalent_diameter", deq);
  const std::string P = std::to_string(npts), NP = std::to_string(np),
                    C = std::to_string(cons.size());
  const std::string geom = "<Geometry GeometryType=\"XYZ\">" +
                           item(companion_in_xdmf, "/points", P + " 3", "Float", 8) +
                           "</Geometry>\n";
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
    << "<Grid Name=\"porenet\" GridType=\"Collection\" CollectionType=\"Spatial\">\n";
  x << "<Grid Name=\"pores\" GridType=\"Uniform\">\n"
    << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << np
    << "\" NodesPerElement=\"1\">" << item(companion_in_xdmf, "/vertices", NP + " 1", "Int", 8)
    << "</Topology>\n"
    << geom;
  for (const char* a :
       {"pore_inscribed_radius", "pore_void_volume", "pore_volume", "pore_equivalent_diameter"})
    x << attribute(a + 5, "Scalar", "Node",
                   item(companion_in_xdmf, std::string("/") + a, P, "Float", 8));
  x << "</Grid>\n";
  if (!cons.empty()) {
    c.write("/constriction_pairs", lines, {cons.size(), 2});
    c.write("/constriction_radius", crad);
    c.write("/constriction_area", carea);
    c.write("/constriction_boundary", boundary);
    x << "<Grid Name=\"constrictions\" GridType=\"Uniform\">\n"
      << "<Topology TopologyType=\"Polyline\" NumberOfElements=\"" << cons.size()
      << "\" NodesPerElement=\"2\">"
      << item(companion_in_xdmf, "/constriction_pairs", C + " 2", "Int", 8) << "</Topology>\n"
      << geom
      << attribute("radius", "Scalar", "Cell",
                   item(companion_in_xdmf, "/constriction_radius", C, "Float", 8))
      << attribute("area", "Scalar", "Cell",
                   item(companion_in_xdmf, "/constriction_area", C, "Float", 8))
      << attribute("boundary_wall", "Scalar", "Cell",
                   item(companion_in_xdmf, "/constriction_boundary", C, "UChar", 1))
      << "</Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  return {x.str()};
}

} // namespace erodem::io

namespace erodem::io {

StatoilFiles porenet_statoil(const PorenetFile& f, int axis) {
  if (axis < 0 || axis > 2)
    throw UsageError("statoil export: the flow axis must be 1, 2 or 3");
  const auto& pores = f.graph.pores;
  const auto& cons = f.graph.constrictions;
  const std::size_t np = pores.size();
  const Vec3 lo = f.meta.box_lo, size = f.meta.box_hi - f.meta.box_lo;
  // a circular cross-section's shape factor G = A / P^2 = 1 / (4 pi) (OpenPNM: area = r^2/(4G))
  const double G = 1.0 / (4.0 * std::numbers::pi);
  auto e = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.9e", v);
    return std::string(b);
  };
  struct Throat {
    std::int64_t p1, p2; // 1-based pores; -1 inlet reservoir, 0 outlet reservoir
    std::size_t k;       // constriction
  };
  std::vector<Throat> th;
  std::vector<std::vector<std::size_t>> of_pore(np); // throat numbers (0-based) per pore
  std::vector<int> inlet(np, 0), outlet(np, 0);
  for (std::size_t k = 0; k < cons.size(); ++k) {
    const auto& c = cons[k];
    std::int64_t p2;
    if (c.pore_b >= 0) {
      p2 = c.pore_b + 1;
    } else {
      const int w = wall_of_code(c.pore_b);
      if (w / 2 != axis)
        continue; // a side wall: no reservoir there
      p2 = w % 2 == 0 ? -1 : 0;
      (w % 2 == 0 ? inlet : outlet)[std::size_t(c.pore_a)] = 1;
    }
    of_pore[std::size_t(c.pore_a)].push_back(th.size());
    if (c.pore_b >= 0)
      of_pore[std::size_t(c.pore_b)].push_back(th.size());
    th.push_back({c.pore_a + 1, p2, k});
  }
  StatoilFiles out;
  out.n_pores = np;
  out.n_throats = th.size();
  out.node1 = std::to_string(np) + " " + e(size.x()) + " " + e(size.y()) + " " + e(size.z()) + "\n";
  for (std::size_t i = 0; i < np; ++i) {
    const Vec3 x = pores[i].centre - lo;
    std::string row = std::to_string(i + 1) + " " + e(x.x()) + " " + e(x.y()) + " " + e(x.z()) +
                      " " + std::to_string(of_pore[i].size());
    for (std::size_t t : of_pore[i]) {
      const Throat& h = th[t];
      const std::int64_t other = h.p1 == std::int64_t(i + 1) ? h.p2 : h.p1;
      row.append(1, ' ').append(std::to_string(other));
    }
    row.append(1, ' ').append(std::to_string(inlet[i]));
    row.append(1, ' ').append(std::to_string(outlet[i]));
    for (std::size_t t : of_pore[i])
      row.append(1, ' ').append(std::to_string(t + 1));
    out.node1 += row + "\n";
    out.node2 += std::to_string(i + 1) + " " + e(pores[i].void_volume) + " " + e(pores[i].radius) +
                 " " + e(G) + " " + e(0.0) + "\n";
  }
  out.link1 = std::to_string(th.size()) + "\n";
  for (std::size_t t = 0; t < th.size(); ++t) {
    const Throat& h = th[t];
    const auto& c = cons[h.k];
    // lengths: centre to centre (a boundary throat: to the constriction on the wall), at least
    // the two inscribed radii; each pore's share is its inscribed radius, the throat the rest
    // (at least 1e-3 of the total)
    const double total = porenet::conduit_length(f.graph, c); // the flow's conduit length
    const porenet::ConduitSegments seg = porenet::conduit_segments(f.graph, c);
    const double l1 = seg.pore_a, l2 = seg.pore_b, lt = seg.throat;
    out.link1 += std::to_string(t + 1) + " " + std::to_string(h.p1) + " " + std::to_string(h.p2) +
                 " " + e(c.radius) + " " + e(G) + " " + e(total) + "\n";
    out.link2 += std::to_string(t + 1) + " " + std::to_string(h.p1) + " " + std::to_string(h.p2) +
                 " " + e(l1) + " " + e(l2) + " " + e(lt) + " " + e(0.0) + " " + e(0.0) + "\n";
  }
  return out;
}

} // namespace erodem::io
