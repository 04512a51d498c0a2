#include "io/analysis_io.hpp"
#include "core/version.hpp"
#include "io/h5.hpp"
#include "io/json.hpp"
#include "io/state_io.hpp"
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace erodem::io {

using measure::deviator_stress;
using measure::mean_stress;

std::vector<Scalar> analysis_scalars(const measure::MicroAnalysis& a) {
  const auto& v = a.voids;
  const auto& z = a.coordination;
  const auto& fb = a.fabric;
  const auto& h = a.stress;
  const auto& fr = a.fractions;
  const auto& nw = a.networks;
  const auto& sk = a.skeleton_stats;
  const auto& c = a.category;
  const Mat3 in = h.interior();
  const double p = mean_stress(h.total), q = deviator_stress(h.total);
  const double pw = mean_stress(a.wall_stress), qw = deviator_stress(a.wall_stress);
  auto d = [](std::int64_t n) { return static_cast<double>(n); };
  return {
      {"N", d(z.N), "particles"},
      {"N_C", d(z.N_C), "coarse particles"},
      {"N_F", d(z.N_F), "fine particles"},
      {"n_CC", d(z.n_CC), "coarse-coarse contacts"},
      {"n_CF", d(z.n_CF), "coarse-fine contacts"},
      {"n_FF", d(z.n_FF), "fine-fine contacts"},
      {"n_wall", d(z.n_wall), "particle-wall contacts"},
      {"V", v.V, "box volume between the inner faces (m3)"},
      {"V_s", v.V_s, "solid volume (m3)"},
      {"mass", v.mass, "solid mass (kg)"},
      {"mass_fine", v.mass_fine, "fine mass m_F (kg)"},
      {"mass_coarse", v.mass_coarse, "coarse mass m_C (kg)"},
      {"fc", v.fc, "current fine content m_F/(m_F+m_C) (-)"},
      {"e", v.e, "void ratio (V - V_s)/V_s (-), METHODS 3.4"},
      {"porosity", v.n, "porosity n = (V - V_s)/V (-)"},
      {"e_c", v.e_c, "intergranular void ratio (e + fc)/(1 - fc) (-); NaN at fc = 1"},
      {"e_f", v.e_f, "interfine void ratio e/fc (-); NaN at fc = 0"},
      {"D_max", a.size.D_max, "largest diameter (m)"},
      {"Gr", a.size.Gr, "gap ratio D_min(coarse)/d_max(fine) in the sample (-)"},
      {"L_over_D_max", a.size.L_over_D_max, "V^(1/3)/D_max (-)"},
      {"N_C_CC", z.N_C_CC, "2 n_CC / N_C"},
      {"N_C_CF_study", z.N_C_CF_study, "the study's formula 2 n_CF / N_C"},
      {"N_C_CF", z.N_C_CF, "n_CF / N_C (each C-F contact once per coarse particle)"},
      {"N_F_FC", z.N_F_FC, "n_CF / N_F"},
      {"N_F_FF", z.N_F_FF, "2 n_FF / N_F"},
      {"Z", z.Z, "mean coordination 2 n_pp / N (particle contacts)"},
      {"Z_mech", z.Z_mech, "mechanical coordination: mean over particles with >= 2 contacts"},
      {"n_rattlers", d(z.n_rattlers), "particles with < 2 particle contacts"},
      {"H_d", fb.H_d(), "fabric anisotropy (H_1 - H_3)/tr(H) (-)"},
      {"H_d_CC_contribution", fb.cc.anisotropy_contribution, "(H_1^CC - H_3^CC)/tr(H)"},
      {"H_d_CF_contribution", fb.cf.anisotropy_contribution, "(H_1^CF - H_3^CF)/tr(H)"},
      {"H_d_FF_contribution", fb.ff.anisotropy_contribution, "(H_1^FF - H_3^FF)/tr(H)"},
      {"H_d_CC_own", fb.cc.anisotropy_own, "(H_1^CC - H_3^CC)/tr(H^CC)"},
      {"H_d_CF_own", fb.cf.anisotropy_own, "(H_1^CF - H_3^CF)/tr(H^CF)"},
      {"H_d_FF_own", fb.ff.anisotropy_own, "(H_1^FF - H_3^FF)/tr(H^FF)"},
      {"wall_s1", a.wall_stress[0], "wall stress on axis 1 (Pa), METHODS 2.3"},
      {"wall_s2", a.wall_stress[1], "wall stress on axis 2 (Pa)"},
      {"wall_s3", a.wall_stress[2], "wall stress on axis 3 (Pa)"},
      {"wall_p", pw, "p of the wall stresses (Pa)"},
      {"wall_q", qw, "q of the wall stresses (Pa)"},
      {"p", p, "p of the homogenised stress, all contacts (Pa)"},
      {"q", q, "q of the homogenised stress (Pa)"},
      {"q_over_p", q / p, "q/p of the homogenised stress (-)"},
      {"p_CC", mean_stress(h.cc), "p of sigma^CC (Pa)"},
      {"q_CC", deviator_stress(h.cc), "q of sigma^CC (Pa)"},
      {"p_CF", mean_stress(h.cf), "p of sigma^CF (Pa)"},
      {"q_CF", deviator_stress(h.cf), "q of sigma^CF (Pa)"},
      {"p_FF", mean_stress(h.ff), "p of sigma^FF (Pa)"},
      {"q_FF", deviator_stress(h.ff), "q of sigma^FF (Pa)"},
      {"p_wall", mean_stress(h.wall), "p of sigma^wall (Pa)"},
      {"q_wall", deviator_stress(h.wall), "q of sigma^wall (Pa)"},
      {"p_interior", mean_stress(in), "p of sigma^CC + sigma^CF + sigma^FF (Pa)"},
      {"q_interior", deviator_stress(in), "q of sigma^CC + sigma^CF + sigma^FF (Pa)"},
      {"homogenised_vs_wall_mismatch", a.homogenised_vs_wall_mismatch,
       "max_i |sigma_ii - wall_s_i| / |wall_p| (-), METHODS 7"},
      {"phi_F", fr.phi_F, "fine solid volume fraction V_s^F/V (-)"},
      {"phi_C", fr.phi_C, "coarse solid volume fraction V_s^C/V (-)"},
      {"p_F_intrinsic", mean_stress(fr.intrinsic_F), "p of sigma^F (Pa)"},
      {"q_F_intrinsic", deviator_stress(fr.intrinsic_F), "q of sigma^F (Pa)"},
      {"p_C_intrinsic", mean_stress(fr.intrinsic_C), "p of sigma^C (Pa)"},
      {"q_C_intrinsic", deviator_stress(fr.intrinsic_C), "q of sigma^C (Pa)"},
      {"p_F_partial", mean_stress(fr.partial_F), "p of hat sigma^F (Pa)"},
      {"q_F_partial", deviator_stress(fr.partial_F), "q of hat sigma^F (Pa)"},
      {"p_C_partial", mean_stress(fr.partial_C), "p of hat sigma^C (Pa)"},
      {"q_C_partial", deviator_stress(fr.partial_C), "q of hat sigma^C (Pa)"},
      {"alpha", fr.alpha, "stress reduction factor p^F/p (fines' partial stress) (-)"},
      {"fn_mean", nw.fn_mean, "mean normal force of particle contacts (N)"},
      {"n_strong", d(nw.n_strong), "strong particle contacts (f_n > mean)"},
      {"n_weak", d(nw.n_weak), "weak particle contacts"},
      {"weak_percent", nw.weak_percent, "weak contacts / particle contacts (%)"},
      {"strong_fraction_CC", nw.strong_fraction[0], "C-C share of the strong contacts (-)"},
      {"strong_fraction_CF", nw.strong_fraction[1], "C-F share of the strong contacts (-)"},
      {"strong_fraction_FF", nw.strong_fraction[2], "F-F share of the strong contacts (-)"},
      {"p_strong", mean_stress(nw.sigma_strong), "p of the strong network (Pa)"},
      {"q_strong", deviator_stress(nw.sigma_strong), "q of the strong network (Pa)"},
      {"p_weak", mean_stress(nw.sigma_weak), "p of the weak network (Pa)"},
      {"q_weak", deviator_stress(nw.sigma_weak), "q of the weak network (Pa)"},
      {"p_share_strong", nw.p_share_strong, "p_strong / p_interior (-)"},
      {"p_share_weak", nw.p_share_weak, "p_weak / p_interior (-)"},
      {"q_share_strong", nw.q_share_strong, "q_strong / q_interior (-)"},
      {"q_share_weak", nw.q_share_weak, "q_weak / q_interior (-)"},
      {"skeleton_percent", sk.skeleton_percent, "skeleton mass / solid mass (%)"},
      {"loose_fines_percent", sk.loose_fines_percent, "loose fines mass / solid mass (%)"},
      {"loose_coarse_percent", sk.loose_coarse_percent, "loose coarse mass / solid mass (%)"},
      {"floating_fines_percent", sk.floating_fines_percent,
       "floating fines (no contact) mass / solid mass (%)"},
      {"n_skeleton", d(sk.n_skeleton), "skeleton particles (>= 2 strong contacts)"},
      {"n_loose", d(sk.n_loose), "loose particles (floating included)"},
      {"n_floating", d(sk.n_floating), "particles without contact"},
      {"p_skeleton", mean_stress(sk.sigma_skeleton), "p carried by the skeleton (Pa)"},
      {"q_skeleton", deviator_stress(sk.sigma_skeleton), "q carried by the skeleton (Pa)"},
      {"p_loose", mean_stress(sk.sigma_loose), "p carried by the loose fraction (Pa)"},
      {"q_loose", deviator_stress(sk.sigma_loose), "q carried by the loose fraction (Pa)"},
      {"category", double(c.category), "micro-structure category 1..4 (0: no stress)"},
      {"share_CC", c.share[0], "C-C share of q (or p, see category_basis) (-)"},
      {"share_CF", c.share[1], "C-F share on the category basis (-)"},
      {"share_FF", c.share[2], "F-F share on the category basis (-)"},
      {"q_share_CC", c.q_share[0], "q^CC / q_interior (-)"},
      {"q_share_CF", c.q_share[1], "q^CF / q_interior (-)"},
      {"q_share_FF", c.q_share[2], "q^FF / q_interior (-)"},
      {"p_share_CC", c.p_share[0], "p^CC / p_interior (-)"},
      {"p_share_CF", c.p_share[1], "p^CF / p_interior (-)"},
      {"p_share_FF", c.p_share[2], "p^FF / p_interior (-)"},
  };
}

namespace {

std::vector<double> mat(const Mat3& m) {
  std::vector<double> v(9);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      v[3 * i + j] = m(i, j);
  return v;
}
std::vector<double> vec(const Vec3& x) {
  return {x[0], x[1], x[2]};
}

void write_entry(h5::File& f, const AnalysisEntry& e, bool particles) {
  const measure::MicroAnalysis& a = e.a;
  const std::string g = "/analyses/" + e.label;
  f.group(g);
  f.attr(g, "time", e.time);
  f.attr(g, "step", e.step);
  for (const Scalar& s : analysis_scalars(a))
    f.attr(g, s.name, s.value);
  f.attr(g, "category_name", a.category.name);
  f.attr(g, "category_basis", a.category.basis);

  // H5MD units (data-schema/analysis.md "Units"; dimensionless datasets carry none)
  f.write(g + "/wall_stress", vec(a.wall_stress));
  f.attr(g + "/wall_stress", "unit", "Pa");
  const std::string st = g + "/stress";
  f.group(st);
  const auto& h = a.stress;
  const auto& fr = a.fractions;
  const std::pair<const char*, Mat3> parts[] = {
      {"total", h.total},
      {"CC", h.cc},
      {"CF", h.cf},
      {"FF", h.ff},
      {"wall", h.wall},
      {"interior", h.interior()},
      {"strong", a.networks.sigma_strong},
      {"weak", a.networks.sigma_weak},
      {"skeleton", a.skeleton_stats.sigma_skeleton},
      {"loose", a.skeleton_stats.sigma_loose},
      {"fine_intrinsic", fr.intrinsic_F},
      {"coarse_intrinsic", fr.intrinsic_C},
      {"fine_partial", fr.partial_F},
      {"coarse_partial", fr.partial_C},
  };
  for (const auto& [name, m] : parts) {
    f.write(st + "/" + name, mat(m), {3, 3});
    f.attr(st + "/" + name, "unit", "Pa");
  }

  const std::pair<const char*, const measure::FabricPart*> fab[] = {
      {"CC", &a.fabric.cc}, {"CF", &a.fabric.cf}, {"FF", &a.fabric.ff}, {"total", &a.fabric.total}};
  for (const auto& [name, fp] : fab) {
    const std::string fg = g + "/fabric/" + name;
    f.group(fg);
    f.write(fg + "/H", mat(fp->H), {3, 3});
    f.write(fg + "/principal", vec(fp->principal));
    f.attr(fg + "/H", "unit", "m");
    f.attr(fg + "/principal", "unit", "m");
    f.attr(fg, "n_contacts", fp->n_contacts);
  }

  const std::string pg = g + "/force_pdf";
  f.group(pg);
  f.write(pg + "/edges", a.pdf.edges);
  f.write(pg + "/pdf", a.pdf.pdf);
  f.attr(pg, "n", a.pdf.n);
  f.attr(pg, "overflow", a.pdf.overflow);
  f.attr(pg, "x_max_observed", a.pdf.x_max_observed);

  if (!particles)
    return;
  const std::string pp = g + "/particles";
  f.group(pp);
  const hsize_t n = e.ids.size();
  f.write(pp + "/id", e.ids);
  f.write(pp + "/n_contacts", a.skeleton.n_contacts);
  f.write(pp + "/n_strong", a.skeleton.n_strong);
  std::vector<std::uint8_t> cls(n);
  for (std::size_t i = 0; i < n; ++i)
    cls[i] = a.skeleton.floating[i] ? 2 : (a.skeleton.in_skeleton[i] ? 0 : 1);
  f.write(pp + "/class", cls);
  std::vector<double> M(9 * n), sp(9 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        M[9 * i + 3 * r + c] = a.moments.M[i](r, c);
        sp[9 * i + 3 * r + c] = a.particle_stress[i](r, c);
      }
  f.write(pp + "/internal_moment", M, {n, 3, 3});
  f.write(pp + "/mean_internal_moment", a.moments.m);
  f.write(pp + "/particle_stress", sp, {n, 3, 3});
  f.attr(pp + "/internal_moment", "unit", "N m");
  f.attr(pp + "/mean_internal_moment", "unit", "N m");
  f.attr(pp + "/particle_stress", "unit", "Pa");
}

/// a summary value: integral values (counts) as JSON integers, others as doubles that
/// round-trip; NaN and infinities as null (JSON has neither)
Json json_number(double v) {
  if (!std::isfinite(v))
    return nullptr;
  if (v == std::floor(v) && std::fabs(v) < 0x1p53)
    return static_cast<std::int64_t>(v);
  return v;
}

} // namespace

std::string analysis_summary_json(const AnalysisFile& f) {
  Json analyses = Json::object();
  for (const AnalysisEntry& e : f.entries) {
    Json a = Json::object();
    a["time"] = json_number(e.time);
    a["step"] = e.step;
    a["category_name"] = e.a.category.name;
    a["category_basis"] = e.a.category.basis;
    for (const Scalar& s : analysis_scalars(e.a))
      a[s.name] = json_number(s.value);
    analyses[e.label] = std::move(a);
  }
  Json j = Json::object();
  j["schema"] = "erodem.analysis.summary";
  j["source"] = f.source_path;
  j["source_kind"] = f.source_kind;
  j["analyses"] = std::move(analyses);
  return dump_json(j, 2) + "\n";
}

void write_analysis_file(const std::string& path, const std::string& summary_json_path,
                         const AnalysisFile& af) {
  for (const AnalysisEntry& e : af.entries) {
    if (e.label.empty() || e.label.find('/') != std::string::npos || e.label == ".")
      throw Error(Exit::internal, "analysis label '" + e.label + "' is not a group name");
    if (af.particles && e.ids.size() != e.a.moments.M.size())
      throw Error(Exit::internal, "analysis '" + e.label + "': ids and particles differ");
  }
  h5::AtomicOutput out(path);
  h5::AtomicOutput js(summary_json_path);
  {
    h5::File f = h5::File::create(out.temp_path());
    f.attr("/", "schema", analysis_schema);
    f.attr("/", "schema_version", std::int64_t(analysis_schema_version));
    f.attr("/", "source_kind", af.source_kind);
    f.attr("/", "source_path", af.source_path);
    f.attr("/", "units", std::int64_t(1)); // datasets carry H5MD `unit` attributes
    f.group("/source_summary");
    for (const auto& [k, v] : af.source_summary)
      f.attr("/source_summary", k, v);
    f.group("/analyses");
    std::vector<std::string> labels;
    for (const AnalysisEntry& e : af.entries) {
      write_entry(f, e, af.particles);
      labels.push_back(e.label);
    }
    f.write_strings("/labels", labels);
    write_provenance(f, af.provenance);
  }
  {
    std::ofstream o(js.temp_path(), std::ios::binary);
    o << analysis_summary_json(af);
    o.close();
    if (!o)
      throw IoError(summary_json_path + ": cannot write");
  }
  h5::commit_together(out, js);
}

AnalysisScalars read_analysis_scalars(const std::string& path) {
  h5::File f = h5::File::open_read(path);
  if (!f.has_attr("/", "schema"))
    f.fail("/", "no 'schema' attribute: not an erodem file");
  const std::string schema = f.attr_string("/", "schema");
  if (schema != analysis_schema)
    f.fail("/", "is a '" + schema + "' file, not an analysis file (" + analysis_schema + ")");
  const std::int64_t ver = f.attr_int("/", "schema_version");
  if (ver > analysis_schema_version || ver < 1)
    f.fail("/", "schema version " + std::to_string(ver) + " is not supported (this build reads " +
                    std::to_string(analysis_schema_version) + ")");
  AnalysisScalars r;
  r.path = path;
  r.source_kind = f.attr_string("/", "source_kind");
  for (const auto& k : f.attr_names("/source_summary"))
    r.source_summary[k] = f.attr_double("/source_summary", k);
  r.labels = f.read_strings("/labels");
  for (const auto& label : r.labels) {
    const std::string g = "/analyses/" + label;
    auto& m = r.values[label];
    for (const auto& k : f.attr_names(g))
      if (k != "category_name" && k != "category_basis" && k != "step")
        m[k] = f.attr_double(g, k);
    m["step"] = double(f.attr_int(g, "step"));
    // files of before 2026-12-17 name the same quantity stress_mismatch
    if (m.count("homogenised_vs_wall_mismatch") == 0 && m.count("stress_mismatch") != 0)
      m["homogenised_vs_wall_mismatch"] = m.at("stress_mismatch");
  }
  return r;
}

measure::Replicate read_replicate(const std::string& path, const std::string& label,
                                  const std::string& qp_key, const std::string& shear_path) {
  const AnalysisScalars a = read_analysis_scalars(path);
  auto it = a.values.find(label);
  if (it == a.values.end())
    throw InputError(path + ": no analysis '" + label + "'");
  const auto& v = it->second;
  auto get = [](const std::map<std::string, double>& m, const std::string& k) {
    auto i = m.find(k);
    return i == m.end() ? std::numeric_limits<double>::quiet_NaN() : i->second;
  };
  measure::Replicate r;
  r.porosity = get(v, "porosity");
  r.N_C_CC = get(v, "N_C_CC");
  r.qp_max = get(a.source_summary, qp_key);
  if (!shear_path.empty()) {
    const std::vector<InputRef> analysed = read_provenance(h5::File::open_read(path)).inputs;
    ReadOptions opt;
    opt.snapshots = false;
    opt.accept_kinds = {"sheared"};
    const StateFile sh = read_state_file(shear_path, opt);
    if (analysed.empty() || sh.provenance.inputs.empty() ||
        sh.provenance.inputs.front().sha256 != analysed.front().sha256)
      throw InputError(shear_path + ": was not sheared from the state that " + path +
                       " analysed (their input SHA-256 differ)");
    r.qp_max = sh.summary.has(qp_key) ? sh.summary.values.at(qp_key)
                                      : std::numeric_limits<double>::quiet_NaN();
  }
  r.L_over_D = get(v, "L_over_D_max");
  r.fc_percent = 100.0 * get(v, "fc");
  r.Gr = get(v, "Gr");
  r.n_particles = get(v, "N");
  return r;
}

const char* const kRevCsvHeader =
    "set,n,L_over_D_max,fc_percent,Gr,particles,porosity,cv_porosity,N_C_CC,cv_N_C_CC,qp_max,"
    "cv_qp_max,cv_fit_quantity,cv_study_gr3,cv_study_all_gr,min_L_over_D_study,"
    "min_particles_study";

std::vector<measure::ReplicateSetStats> read_rev_sets_csv(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f)
    throw IoError(path + ": cannot open for reading");
  std::string line;
  if (!std::getline(f, line))
    throw InputError(path + ": empty, not a rev-stats CSV");
  if (!line.empty() && line.back() == '\r')
    line.pop_back();
  if (line != kRevCsvHeader)
    throw InputError(path + ": line 1 is not rev-stats' CSV header (" + kRevCsvHeader + ")");
  std::vector<measure::ReplicateSetStats> out;
  for (int ln = 2; std::getline(f, line); ++ln) {
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    if (line.empty())
      continue;
    const std::string where = path + ":" + std::to_string(ln) + ": ";
    std::vector<double> c;
    std::istringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size())
        throw InputError(where + "column " + std::to_string(c.size() + 1) + " ('" + cell +
                         "') is not a number");
      c.push_back(v);
    }
    if (line.back() == ',')
      throw InputError(where + "ends with an empty cell");
    if (c.size() != 17)
      throw InputError(where + "has " + std::to_string(c.size()) + " cells, the header 17");
    measure::ReplicateSetStats s;
    if (!(c[1] >= 2) || c[1] != std::floor(c[1]) || c[1] > 1e9)
      throw InputError(where + "n must be an integer >= 2 (replicates of the set)");
    s.n = static_cast<int>(c[1]);
    s.L_over_D = c[2];
    s.fc_percent = c[3];
    s.Gr = c[4];
    s.n_particles = c[5];
    s.porosity = c[6];
    s.cv_porosity = c[7];
    s.N_C_CC = c[8];
    s.cv_N_C_CC = c[9];
    s.qp_max = c[10];
    s.cv_qp_max = c[11];
    out.push_back(s);
  }
  if (f.bad())
    throw IoError(path + ": read error");
  if (out.empty())
    throw InputError(path + ": no rows after the header");
  return out;
}

} // namespace erodem::io
