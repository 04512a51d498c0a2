// erodem-export: a state or pore-network file in the formats other tools read
// (data-schema/export.md). Named erodem-export, not `export` (DESIGN), because `export` is a
// shell builtin: typed at a prompt it would set variables instead of running this tool.
#include "common.hpp"
#include "io/export.hpp"
#include "io/h5.hpp"
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

using namespace erodem;
namespace fs = std::filesystem;

namespace {
void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream o(path, std::ios::binary);
  o << text;
  o.close();
  if (!o)
    throw IoError(path + ": cannot write");
}

/// the name of `target` as seen from the folder of `from` (XDMF resolves HDF paths so)
std::string relative_to_folder_of(const std::string& target, const std::string& from) {
  const fs::path dir = fs::absolute(from).parent_path();
  return fs::absolute(target)
      .lexically_normal()
      .lexically_relative(dir.lexically_normal())
      .string();
}
} // namespace

int main(int argc, char** argv) {
  return tool_main("erodem-export", argc, argv, [&](CLI::App& app) {
    app.description(
        "Export a state file (any kind) or a pore-network file for other tools:\n"
        "  xdmf    (default) OUT.xdmf for ParaView, pointing into the input in place, plus\n"
        "          OUT.xdmf.h5 with the derived arrays (contact index pairs, box, classes).\n"
        "          State: particles (radius, velocity, fraction, id, class with --analysis),\n"
        "          contacts as lines (normal and tangential force), walls as a box; a shear\n"
        "          file's snapshots as a time series. Pore network: pores as points, \n"
        "          constrictions as lines. Keep the input where it is (relative path).\n"
        "  text    x y z r per line in m (generate --from-text, YADE ymport.text)\n"
        "  lammps  LAMMPS data file, atom_style sphere (type 1 coarse, 2 fine; id + 1)\n"
        "  openpnm (pore network) OUT_node1.dat, _node2.dat, _link1.dat, _link2.dat: the\n"
        "          Statoil files OpenPNM (network_from_statoil) and pnflow read; inlets and\n"
        "          outlets on the walls of --axis");
    auto in = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto format = std::make_shared<std::string>("xdmf");
    auto analysis = std::make_shared<std::string>();
    auto axis = std::make_shared<int>(1);
    auto snapshot = std::make_shared<std::string>();
    add_input(app, *in, "input state or pore-network file (HDF5)");
    app.add_option("-o,--output", *out,
                   "output file (xdmf: the .xdmf; openpnm: the prefix of the four files)")
        ->required();
    app.add_option("--format", *format, "xdmf | text | lammps | openpnm")
        ->check(CLI::IsMember({"xdmf", "text", "lammps", "openpnm"}))
        ->capture_default_str();
    app.add_option("--analysis", *analysis,
                   "xdmf of a state: analysis file of the same state (analyze-micro) whose "
                   "particle classes (0 skeleton, 1 loose, 2 floating) to add");
    app.add_option("--snapshot", *snapshot,
                   "text, lammps: export this snapshot of the file instead of its final state");
    app.add_option("--axis", *axis, "openpnm: flow axis (1, 2 or 3), inlet at its lower wall")
        ->check(interval(1, 3))
        ->capture_default_str();
    return [=]() -> int {
      WallTimer timer;
      // what the options alone decide, before any file is opened
      if (!analysis->empty() && *format != "xdmf")
        throw UsageError("--analysis applies to the xdmf export of a state");
      if (!snapshot->empty() && *format != "text" && *format != "lammps")
        throw UsageError("--snapshot applies to --format text and lammps (xdmf exports all)");
      std::string schema;
      {
        h5::File f = h5::File::open_read(*in);
        if (!f.has_attr("/", "schema"))
          f.fail("/", "no schema attribute: not an erodem file");
        schema = f.attr_string("/", "schema");
      }
      const bool net = schema == io::porenet_schema;
      if (!net && schema != "erodem.state")
        throw InputError(*in + ": schema '" + schema +
                         "' cannot be exported (state or pore-network files only)");
      if (net && (*format == "text" || *format == "lammps"))
        throw UsageError("--format " + *format + " needs a state file; " + *in +
                         " is a pore network (use xdmf or openpnm)");
      if (!net && *format == "openpnm")
        throw UsageError("--format openpnm needs a pore-network file (build-porenet); " + *in +
                         " is a state");
      if (!analysis->empty() && net)
        throw UsageError("--analysis applies to the xdmf export of a state, not of a pore network");

      // the outputs
      std::vector<std::string> outs;
      if (*format == "xdmf")
        outs = {*out, *out + ".h5"};
      else if (*format == "openpnm")
        for (const char* s : {"_node1.dat", "_node2.dat", "_link1.dat", "_link2.dat"})
          outs.push_back(*out + s);
      else
        outs = {*out};
      std::vector<PathArg> ins{{"input", *in}}, os;
      if (!analysis->empty())
        ins.push_back({"--analysis", *analysis});
      for (const auto& o : outs) {
        h5::check_writable(o, "--output");
        os.push_back({"--output", o});
      }
      check_distinct_files(ins, os);

      std::vector<std::unique_ptr<h5::AtomicOutput>> ao;
      for (const auto& o : outs)
        ao.push_back(std::make_unique<h5::AtomicOutput>(o));
      std::string what;
      if (net) {
        const io::PorenetFile pf = io::read_porenet_file(*in);
        if (*format == "xdmf") {
          const io::XdmfExport x =
              io::porenet_xdmf(pf, ao[1]->temp_path(), relative_to_folder_of(outs[1], outs[0]));
          write_text_file(ao[0]->temp_path(), x.xml);
        } else {
          const io::StatoilFiles s = io::porenet_statoil(pf, *axis - 1);
          write_text_file(ao[0]->temp_path(), s.node1);
          write_text_file(ao[1]->temp_path(), s.node2);
          write_text_file(ao[2]->temp_path(), s.link1);
          write_text_file(ao[3]->temp_path(), s.link2);
        }
        what = std::to_string(pf.graph.pores.size()) + " pores, " +
               std::to_string(pf.graph.constrictions.size()) + " constrictions";
      } else {
        io::ReadOptions ro;
        ro.snapshots = *format == "xdmf" || !snapshot->empty();
        const io::StateFile sf = io::read_state_file(*in, ro);
        const State* st = &sf.state;
        if (!snapshot->empty()) {
          st = nullptr;
          for (const auto& sn : sf.snapshots)
            if (sn.label == *snapshot)
              st = &sn.state;
          if (!st)
            throw InputError(*in + ": no snapshot '" + *snapshot + "'");
        }
        if (*format == "xdmf") {
          std::unique_ptr<io::ClassesByLabel> cl;
          if (!analysis->empty())
            cl = std::make_unique<io::ClassesByLabel>(io::read_particle_classes(*analysis));
          const io::XdmfExport x =
              io::state_xdmf(sf, relative_to_folder_of(*in, outs[0]), ao[1]->temp_path(),
                             relative_to_folder_of(outs[1], outs[0]), cl.get());
          write_text_file(ao[0]->temp_path(), x.xml);
          what = std::to_string(sf.snapshots.size() + 1) + " states (snapshots and final)";
        } else if (*format == "text") {
          write_text_file(ao[0]->temp_path(), io::state_text(*st));
        } else {
          write_text_file(ao[0]->temp_path(), io::state_lammps_data(*st, *in));
        }
        if (what.empty())
          what = std::to_string(st->size()) + " particles";
      }
      std::vector<h5::AtomicOutput*> raw;
      for (auto& a : ao)
        raw.push_back(a.get());
      h5::commit_together(raw);
      std::printf("wrote %s%s (%s, %s) in %.3f s\n", outs[0].c_str(),
                  outs.size() > 1 ? " and its companions" : "", format->c_str(), what.c_str(),
                  timer.seconds());
      return 0;
    };
  });
}
