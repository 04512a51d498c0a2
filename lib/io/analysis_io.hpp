#pragma once
// The analysis file kind (data-schema/analysis.md, schema erodem.analysis): the
// METHODS 4 results of analyze-micro for one or more states of one input file,
// and a small JSON summary beside it.
#include "io/state_io.hpp"
#include "measure/micro.hpp"
#include "measure/rev.hpp"
#include <map>
#include <string>
#include <vector>

namespace erodem::io {

inline constexpr const char* analysis_schema = "erodem.analysis";
inline constexpr int analysis_schema_version = 1;

/// One analysed state ("final" or a snapshot label).
struct AnalysisEntry {
  std::string label;
  double time = 0.0;
  std::int64_t step = 0;
  std::vector<std::int64_t> ids; ///< particle ids, for the per-particle datasets
  measure::MicroAnalysis a;
};

struct AnalysisFile {
  std::string source_path;
  std::string source_kind;                      ///< kind of the analysed state file
  std::map<std::string, double> source_summary; ///< the input file's /summary values
  std::vector<AnalysisEntry> entries;
  bool particles = true; ///< write the per-particle datasets
  Provenance provenance;
};

/// A named scalar result (float64 attribute of /analyses/<label>).
struct Scalar {
  const char* name;
  double value;
  const char* doc;
};
/// Every scalar written for one analysis, in file order (one list for the file,
/// the JSON summary and the schema).
std::vector<Scalar> analysis_scalars(const measure::MicroAnalysis& a);

/// Writes the analysis file and the JSON summary atomically (both or neither).
void write_analysis_file(const std::string& path, const std::string& summary_json_path,
                         const AnalysisFile& f);

/// The JSON summary text (scalars of every entry).
std::string analysis_summary_json(const AnalysisFile& f);

/// What rev-stats needs from an analysis file: per label the scalars, plus the
/// input's summary values. Throws InputError for another kind or a newer version.
struct AnalysisScalars {
  std::string path, source_kind;
  std::vector<std::string> labels;
  std::map<std::string, std::map<std::string, double>> values; ///< label -> name -> value
  std::map<std::string, double> source_summary;
};
AnalysisScalars read_analysis_scalars(const std::string& path);

/// The REV values of one replicate: analysis `label` of the file, (q/p)_max from
/// its /source_summary value `qp_key` (NaN when absent). InputError without `label`.
/// With `shear_path`, (q/p)_max is the /summary value `qp_key` of that shear file instead,
/// which must have been sheared from the state the analysis file analysed (same SHA-256):
/// porosity and N_C^CC of the compacted sample, (q/p)_max of its shear (METHODS 4).
measure::Replicate read_replicate(const std::string& path, const std::string& label,
                                  const std::string& qp_key, const std::string& shear_path = {});

/// The header of rev-stats' per-set CSV (data-schema/analysis.md "rev-stats"), without newline.
extern const char* const kRevCsvHeader;

/// The per-set statistics of a CSV that rev-stats wrote (`-o`; data-schema/analysis.md): one
/// ReplicateSetStats per row (n, L/D_max, fc %, Gr, particles, the means and C_v of porosity,
/// N_C^CC and (q/p)_max; the other columns are derived and not read). IoError when it cannot
/// be read; InputError (naming the file and line) for another header, a row of another width,
/// a cell that is not a number (`nan` is one) or n < 2.
std::vector<measure::ReplicateSetStats> read_rev_sets_csv(const std::string& path);

} // namespace erodem::io
