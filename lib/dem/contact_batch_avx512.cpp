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
// the lanes' loads and stores: rows of 2 and 4 doubles transposed in registers, the rest
// element by element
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
[[gnu::always_inline]] inline __m512d cat(__m256d lo, __m256d hi) {
  return _mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1);
}
[[gnu::always_inline]] inline __m512d perm2(__m512d a, __m512d b, long long i0, long long i1,
                                            long long i2, long long i3, long long i4, long long i5,
                                            long long i6, long long i7) {
  return _mm512_permutex2var_pd(a, _mm512_set_epi64(i7, i6, i5, i4, i3, i2, i1, i0), b);
}
/// the two doubles p[0..1] in the 128-bit lane K (1-3) of v
template <int K> [[gnu::always_inline]] inline __m512d ins2(__m512d v, const double* p) {
  static_assert(K >= 1 && K <= 3);
  return _mm512_castps_pd(
      _mm512_insertf32x4(_mm512_castpd_ps(v), _mm_castpd_ps(_mm_loadu_pd(p)), K));
}
/// the 128-bit lane K of v
template <int K> [[gnu::always_inline]] inline __m128d lane2(__m512d v) {
  return _mm_castps_pd(_mm512_extractf32x4_ps(_mm512_castpd_ps(v), K));
}
[[gnu::always_inline]] inline vd load1(const double* p, const Idx& j) {
  return at(p, j.i1);
}
/// each lane's Vec3 as two doubles and one: rows (x, y) of the even and of the odd lanes,
/// interleaved
[[gnu::always_inline]] inline V3 load3(const double* p, const Idx& j) {
  const std::ptrdiff_t* o = j.i3;
  __m512d ev = _mm512_castpd128_pd512(_mm_loadu_pd(p + o[0]));
  __m512d od = _mm512_castpd128_pd512(_mm_loadu_pd(p + o[1]));
  ev = ins2<3>(ins2<2>(ins2<1>(ev, p + o[2]), p + o[4]), p + o[6]);
  od = ins2<3>(ins2<2>(ins2<1>(od, p + o[3]), p + o[5]), p + o[7]);
  return {vd(_mm512_unpacklo_pd(ev, od)), vd(_mm512_unpackhi_pd(ev, od)), at(p + 2, o)};
}
/// p[o[l]] = v[l]
[[gnu::always_inline]] inline void put(double* p, const std::ptrdiff_t* o, vd v) {
  const __m512d u = __m512d(v);
  const __m128d l0 = _mm512_castpd512_pd128(u), l1 = lane2<1>(u), l2 = lane2<2>(u),
                l3 = lane2<3>(u);
  _mm_storel_pd(p + o[0], l0);
  _mm_storeh_pd(p + o[1], l0);
  _mm_storel_pd(p + o[2], l1);
  _mm_storeh_pd(p + o[3], l1);
  _mm_storel_pd(p + o[4], l2);
  _mm_storeh_pd(p + o[5], l2);
  _mm_storel_pd(p + o[6], l3);
  _mm_storeh_pd(p + o[7], l3);
}
[[gnu::always_inline]] inline void store1_full(double* p, const Idx& j, vd v) {
  put(p, j.i1, v);
}
[[gnu::always_inline]] inline void store3_full(double* p, const Idx& j, const V3& v) {
  // rows (x, y) of the even lanes, of the odd lanes; then z
  const __m512d ev = _mm512_unpacklo_pd(__m512d(v.x), __m512d(v.y));
  const __m512d od = _mm512_unpackhi_pd(__m512d(v.x), __m512d(v.y));
  const std::ptrdiff_t* o = j.i3;
  _mm_storeu_pd(p + o[0], _mm512_castpd512_pd128(ev));
  _mm_storeu_pd(p + o[1], _mm512_castpd512_pd128(od));
  _mm_storeu_pd(p + o[2], lane2<1>(ev));
  _mm_storeu_pd(p + o[3], lane2<1>(od));
  _mm_storeu_pd(p + o[4], lane2<2>(ev));
  _mm_storeu_pd(p + o[5], lane2<2>(od));
  _mm_storeu_pd(p + o[6], lane2<3>(ev));
  _mm_storeu_pd(p + o[7], lane2<3>(od));
  put(p + 2, o, v.z);
}
[[gnu::always_inline]] inline vd vsqrt(vd a) {
  return vd(_mm512_sqrt_pd(__m512d(a)));
}
/// (a[l], b[l], c[l], d[l]) to p + i1[l]: an 8 x 4 transpose, one 256-bit store per lane
[[gnu::always_inline]] inline void store4_rows(double* p, const Idx& j, vd a, vd b, vd c, vd d) {
  const __m512d t0 = _mm512_unpacklo_pd(__m512d(a), __m512d(b)); // a0 b0 | a2 b2 | a4 b4 | a6 b6
  const __m512d t1 = _mm512_unpackhi_pd(__m512d(a), __m512d(b)); // a1 b1 | a3 b3 | ...
  const __m512d t2 = _mm512_unpacklo_pd(__m512d(c), __m512d(d)); // c0 d0 | c2 d2 | ...
  const __m512d t3 = _mm512_unpackhi_pd(__m512d(c), __m512d(d)); // c1 d1 | c3 d3 | ...
  const __m512d r02 = perm2(t0, t2, 0, 1, 8, 9, 2, 3, 10, 11);
  const __m512d r46 = perm2(t0, t2, 4, 5, 12, 13, 6, 7, 14, 15);
  const __m512d r13 = perm2(t1, t3, 0, 1, 8, 9, 2, 3, 10, 11);
  const __m512d r57 = perm2(t1, t3, 4, 5, 12, 13, 6, 7, 14, 15);
  const std::ptrdiff_t* o = j.i1;
  _mm256_storeu_pd(p + o[0], _mm512_castpd512_pd256(r02));
  _mm256_storeu_pd(p + o[2], _mm512_extractf64x4_pd(r02, 1));
  _mm256_storeu_pd(p + o[1], _mm512_castpd512_pd256(r13));
  _mm256_storeu_pd(p + o[3], _mm512_extractf64x4_pd(r13, 1));
  _mm256_storeu_pd(p + o[4], _mm512_castpd512_pd256(r46));
  _mm256_storeu_pd(p + o[6], _mm512_extractf64x4_pd(r46, 1));
  _mm256_storeu_pd(p + o[5], _mm512_castpd512_pd256(r57));
  _mm256_storeu_pd(p + o[7], _mm512_extractf64x4_pd(r57, 1));
}
struct XR {
  V3 x;
  vd r;
};
/// the packed {x, y, z, r} of the particles i[0..7] (PairBatch::xr): eight aligned rows as
/// four pairs (l, l + 4), transposed
[[gnu::always_inline]] inline XR load_xr(const double* xr, const std::ptrdiff_t* i) {
  const __m512d A = cat(_mm256_load_pd(xr + 4 * i[0]), _mm256_load_pd(xr + 4 * i[4]));
  const __m512d B = cat(_mm256_load_pd(xr + 4 * i[1]), _mm256_load_pd(xr + 4 * i[5]));
  const __m512d C = cat(_mm256_load_pd(xr + 4 * i[2]), _mm256_load_pd(xr + 4 * i[6]));
  const __m512d D = cat(_mm256_load_pd(xr + 4 * i[3]), _mm256_load_pd(xr + 4 * i[7]));
  const __m512d t0 = _mm512_unpacklo_pd(A, B); // x0 x1 z0 z1 | x4 x5 z4 z5
  const __m512d t1 = _mm512_unpackhi_pd(A, B); // y0 y1 r0 r1 | y4 y5 r4 r5
  const __m512d t2 = _mm512_unpacklo_pd(C, D); // x2 x3 z2 z3 | x6 x7 z6 z7
  const __m512d t3 = _mm512_unpackhi_pd(C, D); // y2 y3 r2 r3 | y6 y7 r6 r7
  return {{vd(perm2(t0, t2, 0, 1, 8, 9, 4, 5, 12, 13)), vd(perm2(t1, t3, 0, 1, 8, 9, 4, 5, 12, 13)),
           vd(perm2(t0, t2, 2, 3, 10, 11, 6, 7, 14, 15))},
          vd(perm2(t1, t3, 2, 3, 10, 11, 6, 7, 14, 15))};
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
