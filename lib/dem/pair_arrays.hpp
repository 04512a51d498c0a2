#pragma once
// The per-pair data of the DEM (a structure of arrays, one entry per Verlet pair): the pair,
// the contact's history and its last force. A new per-pair field is one member here and one
// line in `each_member`; the Verlet rebuild and the removal of particles carry every field
// through `gathered`.
#include "core/state.hpp"
#include <cstdint>
#include <type_traits>
#include <vector>

namespace erodem::dem {

/// A pair's last force and lever arms in one cache line: the gather reads a pair's entry whole
/// (the force and the torques of both particles), the pair pass writes it whole.
struct alignas(64) PairOut {
  Vec3 force = Vec3::Zero();      ///< last contact force on a (N)
  double la = 0.0;                ///< last lever arm of a (m)
  Vec3 n_cross_ft = Vec3::Zero(); ///< last n x ft (the torques' direction, lever arms la, lb)
  double lb = 0.0;                ///< last lever arm of b (m)
};
static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(PairOut) == 8 * sizeof(double));

struct PairArrays {
  std::vector<std::int32_t> a, b; ///< the particles, a < b; the list is sorted by (a, b)
  std::vector<Vec3> ft;           ///< tangential force on a: the spring's history (METHODS 2.1)
  std::vector<Vec3> nprev;        ///< contact normal a -> b of the last step (rotates ft)
  std::vector<PairOut> out;       ///< last force, n x ft and lever arms
  std::vector<double> fn;         ///< last normal force (N): > 0 while touching
  /// 1 where the pair's `out` record may be nonzero: it touched at its last evaluation, or it
  /// stopped touching with fn == 0 (the record is kept then). 0: the record is all zeros, so the
  /// SIMD gather may leave the pair out (adding +-0 to a sum that starts at +0 is exact)
  std::vector<std::uint8_t> live;

  /// f(&PairArrays::field) for every per-pair array: the one list of the fields
  template <class F> static void each_member(F&& f) {
    f(&PairArrays::a);
    f(&PairArrays::b);
    f(&PairArrays::ft);
    f(&PairArrays::nprev);
    f(&PairArrays::out);
    f(&PairArrays::fn);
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
      T zero{}; // PairOut{}: zeros
      if constexpr (std::is_same_v<T, Vec3>)
        zero = Vec3::Zero();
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
