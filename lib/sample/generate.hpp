#pragma once
// Sample generation (METHODS 1.1 sizing, 3.1 the loose cloud).
#include "core/state.hpp"
#include "sample/psd.hpp"
#include <cstdint>
#include <optional>

namespace erodem::sample {

/// Largest sample one run generates: the DEM indexes particles and pairs with 32-bit integers
/// and needs about 1 kB of memory per particle (compact, study-size runs), so 20 million
/// particles is about 20 GB; requests above are refused before any particle is drawn.
inline constexpr std::int64_t max_particles = 20'000'000;

/// How the sample size is given (exactly one of the three, METHODS 1.1).
struct Sizing {
  std::optional<std::int64_t> n_coarse; ///< number of coarse particles N_c
  std::optional<std::int64_t> n_total;  ///< total particle budget
  std::optional<double> l_over_dmax;    ///< cube edge / largest diameter at `porosity`
  double porosity = 0.35;               ///< assumed porosity of the compacted sample (for L/D_max)
};

struct GenerateOptions {
  Sizing sizing;
  double initial_porosity = 0.6; ///< porosity of the box at full radii (the cloud is looser)
  double radius_factor = 0.5;    ///< radii are generated reduced by this factor (METHODS 3.1)
  std::uint64_t seed = 1;
  int max_attempts = 20000; ///< random trials to place one particle before giving up
  Material material;
};

struct GenerateReport {
  std::int64_t n_coarse = 0, n_fine = 0;
  double fc_target = 0, fc_actual = 0;
  double solid_volume = 0;  ///< at full radii (m3)
  double box_edge = 0;      ///< generated box edge (m)
  double expected_edge = 0; ///< cube edge at the assumed compacted porosity (m)
  double expected_l_over_dmax = 0;
  double d_max = 0;
};

/// Draws the diameters (coarse by count, then fines by mass until fc is met within one
/// fine particle's mass). Returns diameters and fractions, largest first.
void draw_diameters(const Psd& psd, const GenerateOptions& opt, double rho,
                    std::vector<double>& diameter, std::vector<std::uint8_t>& fraction,
                    GenerateReport& rep);

/// Random non-overlapping cloud of spheres with radii = radius_factor * d/2 inside a cube
/// of six fixed walls (random sequential addition, largest first, hierarchical grid for the
/// overlap test). Throws UsageError when the sizing is impossible or the cloud too dense.
State generate_cloud(const Psd& psd, const GenerateOptions& opt, GenerateReport& rep);

/// Imports a packing: lines "x y z r" (m; YADE export.text format, '#' comments).
/// Fines are r < fine_below/2. Box = bounding box of the spheres (walls touching).
State read_text_packing(const std::string& path, double fine_below, const Material& m);

/// Hierarchical grid (Ogarko & Luding 2012 idea: one uniform grid per size level, cell =
/// twice the level's largest radius) for overlap queries among spheres of very different sizes.
class OverlapGrid {
public:
  OverlapGrid(const Vec3& lo, const Vec3& hi, double r_min, double r_max);
  /// true when a sphere (c, r) overlaps any inserted sphere
  bool overlaps(const Vec3& c, double r) const;
  void insert(const Vec3& c, double r);

private:
  struct Level {
    double cell = 0, r_max = 0;
    std::array<std::int64_t, 3> n{};
    std::vector<std::vector<std::uint32_t>> cells;
  };
  int level_of(double r) const;
  Vec3 lo_;
  std::vector<Level> levels_;
  std::vector<Vec3> c_;
  std::vector<double> r_;
};

} // namespace erodem::sample
