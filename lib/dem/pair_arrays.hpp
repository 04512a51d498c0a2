#pragma once
// The per-pair data of the DEM (a structure of arrays, one entry per Verlet pair): the pair,
// the contact's record (history, last normal force and overlap) and its live flag. A new per-pair
// field is one member here and one line in `each_member`; the Verlet rebuild and the removal of
// particles carry every field through `gathered`.
#include "core/state.hpp"
#include <cstdint>
#include <type_traits>
#include <vector>

namespace erodem::dem {

/// A pair's contact record in one cache line (README "Performance"): the contact law reads and
/// writes it whole, and the gather reads it whole. The force and the torques are not stored:
/// the gather makes them from the record with the law's own operations (contact_law.hpp:
/// force on a = ft - fn n, torque on a = la (n x ft), on b = lb (n x ft), la = r_a - delta / 2,
/// lb = r_b - delta / 2; without friction force on a = -fn n), so they are bitwise the law's.
struct alignas(64) PairRec {
  Vec3 ft = Vec3::Zero(); ///< tangential force on a: the spring's history (METHODS 2.1)
  /// contact normal a -> b of the last evaluation: with friction the history that rotates ft,
  /// without friction the direction of the normal force
  Vec3 n = Vec3::Zero();
  double fn = 0.0;    ///< last normal force (N): > 0 while touching
  double delta = 0.0; ///< last overlap (m): the lever arms
};
static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(PairRec) == 8 * sizeof(double));

/// A pair's force and lever arms as compute_forces_static makes them (Simulation): kept apart
/// from the record, whose n is the history, until the next pair pass.
struct PairOut {
  Vec3 force = Vec3::Zero();      ///< contact force on a (N)
  double la = 0.0;                ///< lever arm of a (m)
  Vec3 n_cross_ft = Vec3::Zero(); ///< n x ft (the torques' direction, lever arms la, lb)
  double lb = 0.0;                ///< lever arm of b (m)
};

struct PairArrays {
  std::vector<std::int32_t> a, b; ///< the particles, a < b; the list is sorted by (a, b)
  std::vector<PairRec> rec;       ///< history, last normal force and overlap
  /// 1 where the pair's record may give a nonzero force or torque: it touched at its last
  /// evaluation, or it stopped touching with fn == 0 (the record is kept then). 0: its force
  /// and torques are +-0, so the SIMD gather may leave the pair out (adding +-0 to a sum that
  /// starts at +0 is exact). fn != 0 implies live == 1.
  std::vector<std::uint8_t> live;

  /// f(&PairArrays::field) for every per-pair array: the one list of the fields
  template <class F> static void each_member(F&& f) {
    f(&PairArrays::a);
    f(&PairArrays::b);
    f(&PairArrays::rec);
    f(&PairArrays::live);
  }

  std::size_t size() const { return a.size(); }

  /// The arrays of src.size() pairs whose entry k is this one's entry src[k], every field
  /// (a and b included), or zero where src[k] < 0 (a new pair: no history, no force). The one
  /// permute/compact routine: the Verlet rebuild carries the history of the pairs present in
  /// both lists, the removal of particles keeps the pairs of the survivors.
  PairArrays gathered(const std::vector<std::int64_t>& src) const {
    PairArrays out;
    const std::size_t n = src.size();
    each_member([&](auto m) {
      const auto& from = this->*m;
      auto& to = out.*m;
      using T = typename std::decay_t<decltype(to)>::value_type;
      const T zero{}; // PairRec{}: zeros
      to.assign(n, zero);
      for (std::size_t k = 0; k < n; ++k)
        if (src[k] >= 0)
          to[k] = from[static_cast<std::size_t>(src[k])];
    });
    return out;
  }

  /// bytes held (capacities)
  std::size_t bytes() const {
    std::size_t n = 0;
    each_member([&](auto m) {
      const auto& v = this->*m;
      n += v.capacity() * sizeof(v[0]);
    });
    return n;
  }
};

} // namespace erodem::dem
