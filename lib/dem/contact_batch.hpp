#pragma once
// The pair pass's contact law in SIMD lanes (README "Performance"): the touching pairs of a
// block, W at a time (4 doubles with AVX2, 8 with AVX-512), each lane doing the same IEEE
// operations in the same order as the scalar `contact_law` (contact_law.hpp; no FMA: the
// build has -ffp-contract=off; sqrt and division are correctly rounded in the lanes too), the
// branches as masks. So the forces, the history and the lever arms are bitwise those of the
// scalar law, and everything downstream (the gather, the integration, every file) is the same.
// The lanes are compiled in their own translation units (-mavx2, -mavx512f) that include no
// Eigen nor any other inline code shared with the rest of the library, and are called only
// after a run-time check of the CPU: the binaries stay portable (no -march=native).
#include <cstddef>
#include <cstdint>

namespace erodem::dem {

/// Which pair-pass kernel the simulation uses (Options::kernel).
enum class Kernel {
  automatic, ///< avx2 where the CPU has it, else scalar (avx512 was not faster, README)
  scalar,    ///< the scalar loops: `contact_law` pair by pair, Eigen (the reference)
  avx2,      ///< 4 lanes (falls back to scalar without AVX2)
  avx512     ///< the pair lanes 8 wide, the rest as avx2 (falls back to avx2, then scalar)
};
const char* kernel_name(Kernel k);
/// the kernel that runs for a request on this CPU (never `automatic`)
Kernel resolve_kernel(Kernel requested);

/// The pair and particle arrays the lanes read and write: Vec3 arrays as 3 doubles each
/// (Eigen::Vector3d is an array of 3 doubles; std::vector<Vec3> is contiguous).
struct PairBatch {
  const std::int32_t *a = nullptr, *b = nullptr; ///< the pairs' particles
  const double *v = nullptr, *w = nullptr;       ///< particles: velocity, spin (positions: xr)
  const double* r = nullptr;                     ///< particles: radius
  const double* xr = nullptr; ///< particles: x, y, z, radius (4 doubles each, 32-byte aligned)
  /// pairs: K_n and K_t, series_stiffness of the particles' k_n, k_t (METHODS 2.1; the same
  /// IEEE operations as in the law, done once per Verlet build)
  const double *kn_pair = nullptr, *kt_pair = nullptr;
  /// pairs: PairRec, 8 doubles each (ft, n, fn, delta; in/out): ft and n the history, fn and
  /// delta out
  double* rec = nullptr;
  std::uint8_t* live = nullptr; ///< pairs: PairArrays::live (in/out, the distance test's)
  double dt = 0.0, tan_phi = 0.0;
};

/// `contact_law<friction>` on the pairs idx[0..m), every one touching (|x_b - x_a|^2 < (r_a +
/// r_b)^2, as the pair pass tests it), results stored as the scalar pass stores them (the
/// record's n, fn, delta; with friction also ft). Returns the largest delta /
/// min(r_a, r_b) of those pairs, or `worst` if larger (NaN ratios ignored, as std::max does).
/// k must be avx2 or avx512 (resolved).
double contact_batch(Kernel k, bool friction, const PairBatch& p, const std::int32_t* idx,
                     std::size_t m, double worst);

/// The pair pass's distance test on the pairs [c0, c1) (at most 256), bitwise the scalar one
/// (not |x_b - x_a|^2 >= (r_a + r_b)^2, in Eigen's order: NaN touches): the touching pairs'
/// indices to idx (room for c1 - c0 + 4), their count returned; the pairs that do not touch and
/// have fn != 0 (they just separated) to sep (room for c1 - c0), their count to nsep (fn is read
/// only where the pair is live and does not touch: fn != 0 implies live). It also
/// keeps p.live (PairArrays::live): a touching pair is live, one that does not touch and has
/// fn != 0 (its record is cleared: `sep`) is not, one that does not touch with fn == 0 keeps its
/// flag (its record is kept); the pairs whose flag changed to chg (room for c1 - c0), their count
/// to nchg.
std::size_t touching_avx2(const PairBatch& p, std::int64_t c0, std::int64_t c1, std::int32_t* idx,
                          std::int32_t* sep, std::size_t& nsep, std::int32_t* chg,
                          std::size_t& nchg);

/// The integration's arrays (Simulation::run): per particle f, t (in), v, w (in/out), the
/// position in xr (in/out: the one copy the leapfrog reads and writes; Simulation::x_ follows
/// it by sync_x), 1/m, 1/I, radius.
struct ParticleBatch {
  const double *f = nullptr, *t = nullptr;
  const double *inv_m = nullptr, *inv_i = nullptr, *r = nullptr;
  double *v = nullptr, *w = nullptr;
  double* xr = nullptr;                   ///< in/out: x with the radius (PairBatch::xr)
  double dt = 0.0, zeta = 0.0, lim = 0.0; ///< time step, damping, blow-up limit (radii)
};
/// The leapfrog step of Simulation::run<friction, damping> on the particles [i0, i1), in
/// 4 AVX2 lanes (any SIMD kernel), bitwise the scalar loop's; dmax2 := max(dmax2, the largest
/// squared move of this step, |dt v|^2), bad := bad || a move past the limit (or NaN).
void integrate_avx2(bool friction, bool damping, const ParticleBatch& p, std::int64_t i0,
                    std::int64_t i1, double& dmax2, bool& bad);
/// integrate_avx2 on the particles list[0..m) (each once), in that order
void integrate_list_avx2(bool friction, bool damping, const ParticleBatch& p,
                         const std::int32_t* list, std::int64_t m, double& dmax2, bool& bad);

/// the distance of the gather's prefetch, in entries (it stays within the entries of the
/// particles gathered; GatherBatch::entry also has that many past its end, pair 0)
inline constexpr std::int32_t kGatherAhead = 64;
/// The gather's arrays (Simulation::gather_particles): per particle its Verlet pairs in one
/// list, the pairs with a == i then those with b == i, each part by ascending pair (entry:
/// the pair, bit 31 set for b == i); the particles visited in `order` (by their number of
/// entries, so that the loop's trip count repeats and its exit is predicted), particle
/// order[p] owning the entries [start[p], start[p + 1]); the pairs' records and the radii
/// (the forces and lever arms are made from them: PairRec), the wall contacts; out f, t per
/// particle.
struct GatherBatch {
  const std::int32_t *order = nullptr, *start = nullptr, *nlive = nullptr;
  const std::uint32_t* entry = nullptr;
  const std::int32_t* wstart = nullptr;
  const std::int8_t* ww = nullptr;
  const double* wfn = nullptr;
  const double* rec = nullptr; ///< pairs: PairRec, 8 doubles each (ft, n, fn, delta)
  const double* r = nullptr;   ///< particles: radius
  double *f = nullptr, *t = nullptr;
};
/// Simulation::gather_particles<friction> on the particles order[p0, p1), a Vec3 per AVX2
/// register (the same operations in the same order: x - y as x + (-y), the same IEEE
/// operation; each pair's force, n x ft and lever arm made as the law makes them, PairRec),
/// bitwise the scalar loop's. Only a particle's live entries are summed: particle
/// order[p] owns the slots [start[p], start[p + 1]), its live pairs (PairArrays::live) first,
/// nlive[p] of them, in the order above. A pair that is not live has ft = 0 and fn = 0 (its n
/// and delta finite), so its force and n x ft are +-0, and leaving it out changes no bit: the sums
/// start at +0, a sum of doubles that starts at +0 is never -0 (round to nearest: x + y = -0 only
/// for x = y = -0), and s + (+-0) = s for every s != -0 (NaN and infinities included), as is s + la
/// * (+-0) with the lever arm la finite.

void gather_avx2(bool friction, const GatherBatch& g, std::int64_t p0, std::int64_t p1);

// the per-ISA entry points (contact_batch_avx2.cpp, contact_batch_avx512.cpp)
double contact_batch_avx2(bool friction, const PairBatch& p, const std::int32_t* idx, std::size_t m,
                          double worst);
double contact_batch_avx512(bool friction, const PairBatch& p, const std::int32_t* idx,
                            std::size_t m, double worst);

} // namespace erodem::dem
