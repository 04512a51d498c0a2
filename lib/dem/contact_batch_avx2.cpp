// contact_batch.hpp in 4 AVX2 lanes; this file is compiled with -mavx2 (CMakeLists.txt) and
// runs only where the CPU has AVX2 (resolve_kernel)
#include "dem/contact_batch.hpp"

#ifdef __AVX2__
#include <algorithm>
#include <immintrin.h>

namespace {
constexpr int W = 4;
typedef double vd __attribute__((vector_size(32)));
typedef long long vm __attribute__((vector_size(32)));
// the lanes' loads: each lane's Vec3 as two doubles and one, transposed
struct Idx {
  std::ptrdiff_t i1[4], i3[4]; // i, 3 i
};
[[gnu::always_inline]] inline Idx make_idx(const std::int32_t* i) {
  Idx j;
  for (int l = 0; l < 4; ++l) {
    j.i1[l] = i[l];
    j.i3[l] = 3 * std::ptrdiff_t(i[l]);
  }
  return j;
}
[[gnu::always_inline]] inline vd load1(const double* p, const Idx& j) {
  return vd{p[j.i1[0]], p[j.i1[1]], p[j.i1[2]], p[j.i1[3]]};
}
/// p[o[l]] = v[l]
[[gnu::always_inline]] inline void put(double* p, const std::ptrdiff_t* o, vd v) {
  const __m128d lo = _mm256_castpd256_pd128(__m256d(v)), hi = _mm256_extractf128_pd(__m256d(v), 1);
  _mm_storel_pd(p + o[0], lo);
  _mm_storeh_pd(p + o[1], lo);
  _mm_storel_pd(p + o[2], hi);
  _mm_storeh_pd(p + o[3], hi);
}
[[gnu::always_inline]] inline void store1_full(double* p, const Idx& j, vd v) {
  put(p, j.i1, v);
}
[[gnu::always_inline]] inline vd vsqrt(vd a) {
  return vd(_mm256_sqrt_pd(__m256d(a)));
}
/// (a[l], b[l], c[l], d[l]) to p + i1[l]: a 4 x 4 transpose, one store per lane
[[gnu::always_inline]] inline void store4_rows(double* p, const Idx& j, vd a, vd b, vd c, vd d) {
  const __m256d t0 = _mm256_unpacklo_pd(__m256d(a), __m256d(b)); // a0 b0 a2 b2
  const __m256d t1 = _mm256_unpackhi_pd(__m256d(a), __m256d(b)); // a1 b1 a3 b3
  const __m256d t2 = _mm256_unpacklo_pd(__m256d(c), __m256d(d)); // c0 d0 c2 d2
  const __m256d t3 = _mm256_unpackhi_pd(__m256d(c), __m256d(d)); // c1 d1 c3 d3
  _mm256_storeu_pd(p + j.i1[0], _mm256_permute2f128_pd(t0, t2, 0x20));
  _mm256_storeu_pd(p + j.i1[1], _mm256_permute2f128_pd(t1, t3, 0x20));
  _mm256_storeu_pd(p + j.i1[2], _mm256_permute2f128_pd(t0, t2, 0x31));
  _mm256_storeu_pd(p + j.i1[3], _mm256_permute2f128_pd(t1, t3, 0x31));
}
} // namespace

namespace {
struct V3 {
  vd x, y, z;
};
[[gnu::always_inline]] inline V3 load3(const double* p, const Idx& j) {
  // rows (x, y) of lanes 0 and 2, of lanes 1 and 3
  const __m256d r02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p + j.i3[0])),
                                           _mm_loadu_pd(p + j.i3[2]), 1);
  const __m256d r13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p + j.i3[1])),
                                           _mm_loadu_pd(p + j.i3[3]), 1);
  return {vd(_mm256_unpacklo_pd(r02, r13)), vd(_mm256_unpackhi_pd(r02, r13)),
          vd{p[j.i3[0] + 2], p[j.i3[1] + 2], p[j.i3[2] + 2], p[j.i3[3] + 2]}};
}
[[gnu::always_inline]] inline void store3_full(double* p, const Idx& j, const V3& v) {
  // (x, y) of lanes 0 and 2, of lanes 1 and 3; then z
  const __m256d r02 = _mm256_unpacklo_pd(__m256d(v.x), __m256d(v.y));
  const __m256d r13 = _mm256_unpackhi_pd(__m256d(v.x), __m256d(v.y));
  _mm_storeu_pd(p + j.i3[0], _mm256_castpd256_pd128(r02));
  _mm_storeu_pd(p + j.i3[1], _mm256_castpd256_pd128(r13));
  _mm_storeu_pd(p + j.i3[2], _mm256_extractf128_pd(r02, 1));
  _mm_storeu_pd(p + j.i3[3], _mm256_extractf128_pd(r13, 1));
  put(p + 2, j.i3, v.z);
}
/// the packed {x, y, z, r} of the particles i[0..3] (PairBatch::xr): four rows, transposed
struct XR {
  V3 x;
  vd r;
};
[[gnu::always_inline]] inline XR load_xr(const double* xr, const std::ptrdiff_t* i) {
  const __m256d r0 = _mm256_load_pd(xr + 4 * i[0]), r1 = _mm256_load_pd(xr + 4 * i[1]);
  const __m256d r2 = _mm256_load_pd(xr + 4 * i[2]), r3 = _mm256_load_pd(xr + 4 * i[3]);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1); // x0 x1 z0 z1
  const __m256d t1 = _mm256_unpackhi_pd(r0, r1); // y0 y1 r0 r1
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3); // x2 x3 z2 z3
  const __m256d t3 = _mm256_unpackhi_pd(r2, r3); // y2 y3 r2 r3
  return {{vd(_mm256_permute2f128_pd(t0, t2, 0x20)), vd(_mm256_permute2f128_pd(t1, t3, 0x20)),
           vd(_mm256_permute2f128_pd(t0, t2, 0x31))},
          vd(_mm256_permute2f128_pd(t1, t3, 0x31))};
}
} // namespace

#include "dem/contact_batch_lanes.hpp"

namespace {

// ---- the distance test of the pair pass, 4 consecutive pairs at a time ----
/// for each 4-bit mask, the lanes whose bit is set, packed to the front (as int32 lanes)
struct PackTable {
  std::int32_t lane[16][4];
  constexpr PackTable() : lane{} {
    for (int m = 0; m < 16; ++m) {
      int k = 0;
      for (int l = 0; l < 4; ++l)
        if (m >> l & 1)
          lane[m][k++] = l;
      for (; k < 4; ++k)
        lane[m][k] = 0;
    }
  }
};
constexpr PackTable pack_table;

std::size_t touching(const erodem::dem::PairBatch& pin, std::int64_t c0, std::int64_t c1,
                     std::int32_t* idx, std::int32_t* sep, std::size_t& nsep_out, std::int32_t* chg,
                     std::size_t& nchg_out) {
  // local copies: the byte stores to p.live could alias the struct and the counters, which
  // would then be reloaded in every iteration
  const erodem::dem::PairBatch p = pin;
  std::size_t m = 0, nsep = 0, nchg = 0;
  std::int64_t c = c0;
  auto one = [&](std::int64_t q) { // the scalar test (the tail)
    const std::ptrdiff_t a = p.a[q], b = p.b[q];
    const double d0 = p.xr[4 * b] - p.xr[4 * a], d1 = p.xr[4 * b + 1] - p.xr[4 * a + 1],
                 d2 = p.xr[4 * b + 2] - p.xr[4 * a + 2];
    const double rs = p.r[a] + p.r[b];
    const bool touch = !((d0 * d0 + d1 * d1) + d2 * d2 >= rs * rs); // NaN: touching
    idx[m] = std::int32_t(q);
    m += touch;
    const bool fnz = p.rec[8 * q + 6] != 0.0;
    sep[nsep] = std::int32_t(q);
    nsep += !touch & fnz;
    const std::uint8_t live = std::uint8_t(touch | (p.live[q] & !fnz));
    if (live != p.live[q]) {
      p.live[q] = live;
      chg[nchg++] = std::int32_t(q);
    }
  };
  for (; c + 4 <= c1; c += 4) {
    const Idx ja = make_idx(p.a + c), jb = make_idx(p.b + c);
    const XR pa = load_xr(p.xr, ja.i1), pb = load_xr(p.xr, jb.i1);
    const V3 d = pb.x - pa.x;
    const vd rs = pa.r + pb.r;
    const vm touch = ~(vm)(dot(d, d) >= rs * rs); // as the scalar pass: NaN touches
    const int mask = _mm256_movemask_pd(__m256d(touch));
    const __m128i lanes4 =
        _mm_add_epi32(_mm_set1_epi32(std::int32_t(c)), _mm_setr_epi32(0, 1, 2, 3));
    const __m128i packed = _mm_castps_si128(_mm_permutevar_ps(
        _mm_castsi128_ps(lanes4),
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(pack_table.lane[mask]))));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(idx + m), packed);
    m += std::size_t(__builtin_popcount(unsigned(mask)));
    // the live flags (bytes 0 or 1): touching, or kept while fn == 0 (rare changes)
    // bytes 0..3 (0 or 1, bits 0, 8, 16, 24) to bits 28..31: one product, no carries
    std::uint32_t lv;
    __builtin_memcpy(&lv, p.live + c, 4);
    const int old = int((lv * 0x10204080u) >> 28);
    // not touching and fn != 0: just separated (rare). fn != 0 only where the pair is live, so
    // fn is read only for the live pairs that do not touch (the records stay out of the cache)
    const int cand = ~mask & old;
    int fnz = 0;
    if (cand != 0) [[unlikely]]
      for (int l = 0; l < 4; ++l)
        if ((cand >> l & 1) && p.rec[8 * (c + l) + 6] != 0.0) {
          fnz |= 1 << l;
          sep[nsep++] = std::int32_t(c + l);
        }
    const int live = mask | (old & ~fnz);
    if (live != old) [[unlikely]]
      for (int l = 0; l < 4; ++l)
        if ((live ^ old) >> l & 1) {
          p.live[c + l] = std::uint8_t(live >> l & 1);
          chg[nchg++] = std::int32_t(c + l);
        }
  }
  for (; c < c1; ++c)
    one(c);
  nsep_out = nsep;
  nchg_out = nchg;
  return m;
}

// ---- integration (Simulation::run), 4 consecutive particles per step of the loop ----
[[gnu::always_inline]] inline Idx consecutive(std::int64_t i) {
  Idx j;
  for (int l = 0; l < 4; ++l) {
    j.i1[l] = std::ptrdiff_t(i) + l;
    j.i3[l] = 3 * (std::ptrdiff_t(i) + l);
  }
  return j;
}
/// 1 - z sgn(s): sgn as Simulation's sgn, (s > 0) - (s < 0) as a double
[[gnu::always_inline]] inline vd damp_factor(vd z, vd s) {
  const vd one = splat(1.0), zero = splat(0.0);
  const vd sg = select((vm)(s > 0.0), one, zero) - select((vm)(s < 0.0), one, zero);
  return one - z * sg;
}
template <bool Damping>
[[gnu::always_inline]] inline V3 damped(const V3& a, const V3& v, vd z, vd hdt) {
  if constexpr (!Damping)
    return a;
  // a_k *= 1 - zeta sgn(a_k (v_k + dt a_k / 2)), written 0.5 * dt * a[k] = (0.5 dt) a_k
  return {a.x * damp_factor(z, a.x * (v.x + hdt * a.x)),
          a.y * damp_factor(z, a.y * (v.y + hdt * a.y)),
          a.z * damp_factor(z, a.z * (v.z + hdt * a.z))};
}
/// the scalar loop's body for one particle (the tail of a block)
template <bool Friction, bool Damping>
inline void integrate_one(const erodem::dem::ParticleBatch& p, std::int64_t i, double& dmax2,
                          bool& bad) {
  const double dt = p.dt, z = p.zeta;
  auto sgn = [](double x) { return static_cast<double>((x > 0.0) - (x < 0.0)); };
  const std::ptrdiff_t o = 3 * std::ptrdiff_t(i);
  double a[3], v[3], dx[3], x[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = p.f[o + k] * p.inv_m[i];
    v[k] = p.v[o + k];
  }
  if constexpr (Damping)
    for (int k = 0; k < 3; ++k)
      a[k] *= 1.0 - z * sgn(a[k] * (v[k] + 0.5 * dt * a[k]));
  for (int k = 0; k < 3; ++k) {
    v[k] += dt * a[k];
    dx[k] = dt * v[k];
    x[k] = p.xr[4 * i + k] + dx[k];
    p.xr[4 * i + k] = x[k];
    p.v[o + k] = v[k];
  }
  const double m2 = (dx[0] * dx[0] + dx[1] * dx[1]) + dx[2] * dx[2];
  dmax2 = dmax2 < m2 ? m2 : dmax2;
  const double l = p.lim * p.r[i];
  bad = bad || !(m2 <= l * l);
  if constexpr (Friction) {
    double al[3], w[3];
    for (int k = 0; k < 3; ++k) {
      al[k] = p.t[o + k] * p.inv_i[i];
      w[k] = p.w[o + k];
    }
    if constexpr (Damping)
      for (int k = 0; k < 3; ++k)
        al[k] *= 1.0 - z * sgn(al[k] * (w[k] + 0.5 * dt * al[k]));
    for (int k = 0; k < 3; ++k)
      p.w[o + k] = w[k] + dt * al[k];
  }
}
/// the particles i0..i1 (List: the particles list[i0..i1))
template <bool Friction, bool Damping, bool List>
void integrate(const erodem::dem::ParticleBatch& p, const std::int32_t* list, std::int64_t i0,
               std::int64_t i1, double& dmax2, bool& bad) {
  const vd dt = splat(p.dt), z = splat(p.zeta), hdt = splat(0.5 * p.dt), lim = splat(p.lim);
  vd dm = splat(dmax2);
  vm bd = (vm)splat(0.0);
  std::int64_t i = i0;
  for (; i + 4 <= i1; i += 4) {
    const Idx j = List ? make_idx(list + i) : consecutive(i);
    const vd inv_m = load1(p.inv_m, j);
    V3 v = load3(p.v, j);
    const V3 a = damped<Damping>(inv_m * load3(p.f, j), v, z, hdt); // f * inv_m
    v = v + dt * a;
    const V3 dx = dt * v;
    Idx j4; // the packed records (x with the radius): x is read and written there only
    for (int l = 0; l < 4; ++l)
      j4.i1[l] = std::ptrdiff_t(List ? std::int64_t(list[i + l]) : i + l);
    const XR xr = load_xr(p.xr, j4.i1);
    const V3 x = xr.x + dx;
    const vd rr = xr.r;
    for (int l = 0; l < 4; ++l)
      j4.i1[l] *= 4;
    store4_rows(p.xr, j4, x.x, x.y, x.z, rr);
    store3_full(p.v, j, v);
    const vd m2 = dot(dx, dx);
    dm = select((vm)(dm < m2), m2, dm); // std::max(dmax2, m2)
    const vd l = lim * rr;
    bd = bd | ~(vm)(m2 <= l * l);
    if constexpr (Friction) {
      const V3 w = load3(p.w, j);
      const V3 al = damped<Damping>(load1(p.inv_i, j) * load3(p.t, j), w, z, hdt);
      store3_full(p.w, j, w + dt * al);
    }
  }
  for (int l = 0; l < 4; ++l) {
    dmax2 = dmax2 < dm[l] ? dm[l] : dmax2;
    bad = bad || bd[l] != 0;
  }
  for (; i < i1; ++i)
    integrate_one<Friction, Damping>(p, List ? std::int64_t(list[i]) : i, dmax2, bad);
}

// ---- gather (Simulation::gather_particles): a Vec3 in the lanes 0-2 of a register ----
/// (y, z, x) of a Vec3 in lanes 0-2 (lane 3 stays)
[[gnu::always_inline]] inline __m256d yzx(__m256d v) {
  return _mm256_permute4x64_pd(v, 0xc9); // lanes (1, 2, 0, 3)
}
template <bool Friction>
void gather(const erodem::dem::GatherBatch& g, std::int64_t p0, std::int64_t p1) {
  const __m256d half = _mm256_set1_pd(0.5);
  const std::int32_t elast = p1 > p0 ? g.start[p1] - 1 : 0; // the range's last entry
  for (std::int64_t p = p0; p < p1; ++p) {
    const std::ptrdiff_t i = g.order[p];
    __m256d f = _mm256_setzero_pd(), t = _mm256_setzero_pd();
    const __m256d ri = _mm256_broadcast_sd(g.r + i);
    // one loop over both parts: f - force as f + (-force). From the record (PairRec: ft at 0,
    // n at 3, fn at 6, delta at 7), as contact_law makes them: force = ft - fn n (without
    // friction -fn n), n x ft = (n_y ft_z - n_z ft_y, n_z ft_x - n_x ft_z, n_x ft_y - n_y ft_x),
    // the lever arm of particle i r_i - 0.5 delta (la of a, lb of b)
    const std::int32_t e1 = g.start[p] + g.nlive[p];
    for (std::int32_t e = g.start[p]; e < e1; ++e) {
      // the records are read in the entries' order, mostly not in the cache: ask for the one
      // kGatherAhead entries on, within the range's entries (another thread's fused pass may be
      // moving the slots past them)
      const std::int32_t ea = std::min(e + erodem::dem::kGatherAhead, elast);
      _mm_prefetch(
          reinterpret_cast<const char*>(g.rec + 8 * std::ptrdiff_t(g.entry[ea] & 0x7fffffffu)),
          _MM_HINT_T0);
      const std::uint32_t q = g.entry[e];
      const double* o = g.rec + 8 * std::ptrdiff_t(q & 0x7fffffffu);
      const __m256d sign = _mm256_castsi256_pd(_mm256_set1_epi64x(std::int64_t(q >> 31) << 63));
      // lanes 0-2 of (ft, n_x) and (n, fn), within the record's cache line; lane 3 is summed
      // too and never stored
      const __m256d n = _mm256_loadu_pd(o + 3), fn = _mm256_broadcast_sd(o + 6);
      if constexpr (Friction) {
        const __m256d ft = _mm256_loadu_pd(o);
        const __m256d force = _mm256_sub_pd(ft, _mm256_mul_pd(fn, n));
        f = _mm256_add_pd(f, _mm256_xor_pd(sign, force));
        // n x ft = yzx(n * yzx(ft) - yzx(n) * ft): lane 0 of the difference is n_x ft_y - n_y
        // ft_x, the z coefficient, and so on, the products and subtractions of the law's
        const __m256d ncf =
            yzx(_mm256_sub_pd(_mm256_mul_pd(n, yzx(ft)), _mm256_mul_pd(yzx(n), ft)));
        const __m256d arm = _mm256_sub_pd(ri, _mm256_mul_pd(half, _mm256_broadcast_sd(o + 7)));
        t = _mm256_add_pd(t, _mm256_mul_pd(arm, ncf));
      } else {
        const __m256d force = _mm256_mul_pd(_mm256_xor_pd(fn, _mm256_set1_pd(-0.0)), n);
        f = _mm256_add_pd(f, _mm256_xor_pd(sign, force));
      }
    }
    alignas(32) double fs[4];
    _mm256_store_pd(fs, f);
    for (std::int32_t e = g.wstart[i]; e < g.wstart[i + 1]; ++e) {
      const int w = g.ww[e];
      fs[w / 2] += (w % 2 == 0) ? g.wfn[e] : -g.wfn[e];
    }
    double* fo = g.f + 3 * i;
    fo[0] = fs[0];
    fo[1] = fs[1];
    fo[2] = fs[2];
    double* to = g.t + 3 * i;
    _mm_storeu_pd(to, _mm256_castpd256_pd128(t));
    _mm_store_sd(to + 2, _mm256_extractf128_pd(t, 1));
  }
}

} // namespace

namespace erodem::dem {
double contact_batch_avx2(bool friction, const PairBatch& p, const std::int32_t* idx, std::size_t m,
                          double worst) {
  return friction ? lanes<true>(p, idx, m, worst) : lanes<false>(p, idx, m, worst);
}
std::size_t touching_avx2(const PairBatch& p, std::int64_t c0, std::int64_t c1, std::int32_t* idx,
                          std::int32_t* sep, std::size_t& nsep, std::int32_t* chg,
                          std::size_t& nchg) {
  return touching(p, c0, c1, idx, sep, nsep, chg, nchg);
}
void integrate_avx2(bool friction, bool damping, const ParticleBatch& p, std::int64_t i0,
                    std::int64_t i1, double& dmax2, bool& bad) {
  if (friction && damping)
    integrate<true, true, false>(p, nullptr, i0, i1, dmax2, bad);
  else if (friction)
    integrate<true, false, false>(p, nullptr, i0, i1, dmax2, bad);
  else if (damping)
    integrate<false, true, false>(p, nullptr, i0, i1, dmax2, bad);
  else
    integrate<false, false, false>(p, nullptr, i0, i1, dmax2, bad);
}
void integrate_list_avx2(bool friction, bool damping, const ParticleBatch& p,
                         const std::int32_t* list, std::int64_t m, double& dmax2, bool& bad) {
  if (friction && damping)
    integrate<true, true, true>(p, list, 0, m, dmax2, bad);
  else if (friction)
    integrate<true, false, true>(p, list, 0, m, dmax2, bad);
  else if (damping)
    integrate<false, true, true>(p, list, 0, m, dmax2, bad);
  else
    integrate<false, false, true>(p, list, 0, m, dmax2, bad);
}
void gather_avx2(bool friction, const GatherBatch& g, std::int64_t p0, std::int64_t p1) {
  if (friction)
    gather<true>(g, p0, p1);
  else
    gather<false>(g, p0, p1);
}
} // namespace erodem::dem
#else // not an x86-64 build: never called (resolve_kernel gives scalar)
namespace erodem::dem {
double contact_batch_avx2(bool, const PairBatch&, const std::int32_t*, std::size_t, double worst) {
  return worst;
}
std::size_t touching_avx2(const PairBatch&, std::int64_t, std::int64_t, std::int32_t*,
                          std::int32_t*, std::size_t& nsep, std::int32_t*, std::size_t& nchg) {
  nsep = nchg = 0;
  return 0;
}
void integrate_avx2(bool, bool, const ParticleBatch&, std::int64_t, std::int64_t, double&, bool&) {}
void integrate_list_avx2(bool, bool, const ParticleBatch&, const std::int32_t*, std::int64_t,
                         double&, bool&) {}
void gather_avx2(bool, const GatherBatch&, std::int64_t, std::int64_t) {}
} // namespace erodem::dem
#endif
