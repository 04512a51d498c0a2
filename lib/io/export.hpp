#pragma once
// Export of states and pore networks to the formats other tools read (data-schema/export.md):
// XDMF for ParaView (pointing into the HDF5 file in place), `x y z r` text (generate
// --from-text, YADE's ymport.text), LAMMPS data files (atom_style sphere) and the Statoil
// pore-network files that OpenPNM and pnflow import.
#include "io/porenet_io.hpp"
#include "io/state_io.hpp"
#include <map>
#include <string>
#include <vector>

namespace erodem::io {

/// One line per particle, `x y z r` in m, %.17g (exact round trip through generate --from-text).
std::string state_text(const State& s);

/// LAMMPS data file (`atom_style sphere`: atom-ID atom-type diameter density x y z), box =
/// the walls' inner faces, type 1 coarse and 2 fine, ids = erodem ids + 1 (LAMMPS ids start at 1).
std::string state_lammps_data(const State& s, const std::string& title);

/// Particle classes of an analysis file (METHODS 4: 0 skeleton, 1 loose, 2 floating) by
/// label ("final", a snapshot label), each as id -> class.
using ClassesByLabel = std::map<std::string, std::map<std::int64_t, int>>;
ClassesByLabel read_particle_classes(const std::string& analysis_path);

/// The XDMF 3 document of a state file and the derived arrays it needs beside the in-place
/// ones (contact index pairs, wall box corners, classes), written to `companion_h5`.
/// `state_path_in_xdmf` and `companion_in_xdmf` are the HDF5 file names as the XDMF refers to
/// them (relative to the XDMF file's folder). Snapshots (a shear's) become a time series
/// ordered by simulated time, the final state last.
struct XdmfExport {
  std::string xml;
};
XdmfExport state_xdmf(const StateFile& f, const std::string& state_path_in_xdmf,
                      const std::string& companion_h5, const std::string& companion_in_xdmf,
                      const ClassesByLabel* classes);

/// The XDMF 3 document of a pore network: pores as points (inscribed radius, void volume,
/// volume, equivalent diameter) and constrictions as lines (radius, area); a boundary
/// constriction is a line from its pore to its own centre. Arrays in `companion_h5`.
XdmfExport porenet_xdmf(const PorenetFile& f, const std::string& companion_h5,
                        const std::string& companion_in_xdmf);

/// The four Statoil files (<prefix>_node1.dat, _node2.dat, _link1.dat, _link2.dat) of a pore
/// network, flow along `axis` (0-based): boundary constrictions on the lower wall of the axis
/// are inlets (pore -1), on the upper wall outlets (pore 0); those on other walls are left out.
struct StatoilFiles {
  std::string node1, node2, link1, link2;
  std::size_t n_pores = 0, n_throats = 0;
};
StatoilFiles porenet_statoil(const PorenetFile& f, int axis);

} // namespace erodem::io
