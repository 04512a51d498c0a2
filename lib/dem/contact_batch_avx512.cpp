// contact_batch.hpp in 8 AVX-512 lanes; this file is compiled with -mavx512f (CMakeLists.txt)
// and runs only where the CPU has AVX-512F (resolve_kernel)
#include "dem/contact_batch.hpp"

#ifdef __AVX512F__
// GCC 12 warns in its own avx512fintrin.h (_mm512_undefined_pd's self-initialisation)
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>

namespace {
constexpr int W = 8;
typedef double vd __attribute__((vector_size(64)));
typedef long long vm __attribute__((vector_size(64)));
struct V3 {
  vd x, y, z;
};
// the lanes' loads: element by element
struct Idx {
  std::ptrdiff_t i1[8], i3[8]; // i, 3 i
};
[[gnu::always_inline]] inline Idx make_idx(const std::int32_t* i) {
  Idx j;
  for (int l = 0; l < 8; ++l) {
    j.i1[l] = i[l];
    j.i3[l] = 3 * std::ptrdiff_t(i[l]);
  }
  return j;
}
[[gnu::always_inline]] inline vd at(const double* p, const std::ptrdiff_t* o) {
  return vd{p[o[0]], p[o[1]], p[o[2]], p[o[3]], p[o[4]], p[o[5]], p[o[6]], p[o[7]]};
}
[[gnu::always_inline]] inline vd load1(const double* p, const Idx& j) {
  return at(p, j.i1);
}
[[gnu::always_inline]] inline V3 load3(const double* p, const Idx& j) {
  return {at(p, j.i3), at(p + 1, j.i3), at(p + 2, j.i3)};
}
[[gnu::always_inline]] inline void put(double* p, const std::ptrdiff_t* o, vd v) {
  for (int l = 0; l < 8; ++l)
    p[o[l]] = v[l];
}
[[gnu::always_inline]] inline void store1_full(double* p, const Idx& j, vd v) {
  put(p, j.i1, v);
}
[[gnu::always_inline]] inline void store3_full(double* p, const Idx& j, const V3& v) {
  put(p, j.i3, v.x);
  put(p + 1, j.i3, v.y);
  put(p + 2, j.i3, v.z);
}
[[gnu::always_inline]] inline vd vsqrt(vd a) {
  return vd(_mm512_sqrt_pd(__m512d(a)));
}
[[gnu::always_inline]] inline void store4_rows(double* p, const Idx& j, vd a, vd b, vd c, vd d) {
  put(p, j.i1, a);
  put(p + 1, j.i1, b);
  put(p + 2, j.i1, c);
  put(p + 3, j.i1, d);
}
struct XR {
  V3 x;
  vd r;
};
/// the packed {x, y, z, r} of the particles i[0..7] (PairBatch::xr)
[[gnu::always_inline]] inline XR load_xr(const double* xr, const std::ptrdiff_t* i) {
  std::ptrdiff_t o[8];
  for (int l = 0; l < 8; ++l)
    o[l] = 4 * i[l];
  return {{at(xr, o), at(xr + 1, o), at(xr + 2, o)}, at(xr + 3, o)};
}
} // namespace

#include "dem/contact_batch_lanes.hpp"

namespace erodem::dem {
double contact_batch_avx512(bool friction, const PairBatch& p, const std::int32_t* idx,
                            std::size_t m, double worst) {
  return friction ? lanes<true>(p, idx, m, worst) : lanes<false>(p, idx, m, worst);
}
} // namespace erodem::dem
#else // not an x86-64 build: never called (resolve_kernel gives scalar)
namespace erodem::dem {
double contact_batch_avx512(bool, const PairBatch&, const std::int32_t*, std::size_t,
                            double worst) {
  return worst;
}
} // namespace erodem::dem
#endif
