// The body of contact_batch_<isa>.cpp (contact_batch.hpp): included once by each of them,
// after it defines, in an anonymous namespace, W (lanes), vd (W doubles, GCC vector
// extension), vm (W int64), V3 {vd x, y, z}, Idx (the lanes' indices: make_idx(i[W])), load1(p,
// Idx) (p[i[l]] in lane l), load3(p, Idx) (the Vec3 p[3 i[l] .. 3 i[l] + 2] of each lane, as x, y,
// z), their inverses store1_full and store3_full (every lane), store4_rows(p, Idx, a, b, c, d)
// ((a, b, c, d)[l] to p[i1[l] .. i1[l] + 3], every lane), load_xr(xr, i1) (the packed x and
// radius of the lanes' particles: XR {V3 x, vd r}), and vsqrt(vd). Idx has i1[W] = i and
// i3[W] = 3 i. No include guard and no inline
// code with external linkage: everything here has internal linkage, so the -mavx2 / -mavx512f
// code can never replace a portable copy of the same function at link time.
// Every line mirrors one of contact_law<Friction> (contact_law.hpp) in its order of IEEE
// operations, Eigen's included: a.dot(b) = (a0 b0 + a1 b1) + a2 b2, a.squaredNorm() the same
// with b = a, a.cross(b) = (a1 b2 - a2 b1, a2 b0 - a0 b2, a0 b1 - a1 b0), s * v per coefficient.

namespace {

[[gnu::always_inline]] inline V3 operator+(const V3& a, const V3& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
[[gnu::always_inline]] inline V3 operator-(const V3& a, const V3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
[[gnu::always_inline]] inline V3 operator*(const vd& s, const V3& a) {
  return {s * a.x, s * a.y, s * a.z};
}
[[gnu::always_inline]] inline vd dot(const V3& a, const V3& b) {
  return (a.x * b.x + a.y * b.y) + a.z * b.z;
}
[[gnu::always_inline]] inline V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
/// m ? a : b per lane (m: all bits set or none, as a comparison gives)
[[gnu::always_inline]] inline vd select(vm m, vd a, vd b) {
  return (vd)(((vm)a & m) | ((vm)b & ~m));
}
[[gnu::always_inline]] inline V3 select(vm m, const V3& a, const V3& b) {
  return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
}
[[gnu::always_inline]] inline vd splat(double s) {
  vd r = {};
  return r + s;
}
// the outputs of the lanes 0..nl-1 to the pairs of jc (a full block through the ISA's
// store3_full and store1_full)
[[gnu::always_inline]] inline void store3(double* p, const Idx& j, int nl, const V3& v) {
  if (nl == W) {
    store3_full(p, j, v);
    return;
  }
  for (int l = 0; l < nl; ++l) {
    double* q = p + j.i3[l];
    q[0] = v.x[l];
    q[1] = v.y[l];
    q[2] = v.z[l];
  }
}
[[gnu::always_inline]] inline void store1(double* p, const Idx& j, int nl, const vd& v) {
  if (nl == W) {
    store1_full(p, j, v);
    return;
  }
  for (int l = 0; l < nl; ++l)
    p[j.i1[l]] = v[l];
}

/// the pairs idx[0..nl) (Full: nl = W), the lanes past nl repeating the last pair, not stored
template <bool Friction, bool Full>
[[gnu::always_inline]] inline void block(const erodem::dem::PairBatch& p, const std::int32_t* idx,
                                         int nl_tail, vd hdt, vd dt, vd tp, vd& wv) {
  const int nl = Full ? W : nl_tail;
  std::int32_t c[W], ia[W], ib[W];
  for (int l = 0; l < W; ++l) {
    c[l] = Full ? idx[l] : idx[l < nl ? l : nl - 1];
    ia[l] = p.a[c[l]];
    ib[l] = p.b[c[l]];
  }
  const Idx ja = make_idx(ia), jb = make_idx(ib), jc = make_idx(c);
  Idx jo; // the pairs' PairRec records, 8 doubles each: ft at 0, n at 3, fn at 6, delta at 7
  for (int l = 0; l < W; ++l)
    jo.i1[l] = jo.i3[l] = 8 * std::ptrdiff_t(c[l]);
  const XR pa = load_xr(p.xr, ja.i1), pb = load_xr(p.xr, jb.i1);
  const V3 xa = pa.x, xb = pb.x;
  const vd ra = pa.r, rb = pb.r;
  // the pair pass's test held: every lane touches
  const V3 d = xb - xa;
  const vd dist2 = dot(d, d);
  const vd rs = ra + rb;
  const vd dist = vsqrt(dist2);
  const V3 n = {d.x / dist, d.y / dist, d.z / dist};
  const vd delta = rs - dist;
  const vd fn = load1(p.kn_pair, jc) * delta; // series_stiffness(kna, knb) * delta
  if constexpr (Friction) {
    const V3 va = load3(p.v, ja), vb = load3(p.v, jb);
    const V3 wa = load3(p.w, ja), wb = load3(p.w, jb);
    const V3 ft = load3(p.rec, jo), n_prev = load3(p.rec + 3, jo);
    const vd la = ra - 0.5 * delta;
    const vd lb = rb - 0.5 * delta;
    V3 f = ft;
    const V3 axis = cross(n_prev, n);
    f = f - cross(f, axis);
    const vd twist = hdt * dot(n, wa + wb);
    f = f - cross(f, twist * n);
    const vd f2_before = dot(ft, ft);
    f = f - dot(n, f) * n;
    const vd f2_after = dot(f, f);
    f = select((vm)(f2_after > 0.0), vsqrt(f2_before / f2_after) * f, f);
    const V3 vrel = (vb + cross(wb, -lb * n)) - (va + cross(wa, la * n));
    const V3 vt = vrel - dot(n, vrel) * n;
    f = f + (load1(p.kt_pair, jc) * dt) * vt; // series_stiffness(kta, ktb) * dt
    const vd fmax = fn * tp;
    const vd ft2 = dot(f, f);
    f = select((vm)(ft2 > fmax * fmax), (fmax / vsqrt(ft2)) * f, f);
    // the record whole (ft, n, fn, delta); the force and the torques are made from it by the
    // gather (f - fn n, la (n x f), lb (n x f): PairRec)
    if (nl == W) {
      store4_rows(p.rec, jo, f.x, f.y, f.z, n.x);
      store4_rows(p.rec + 4, jo, n.y, n.z, fn, delta);
    } else {
      store3(p.rec, jo, nl, f);
      store3(p.rec + 3, jo, nl, n);
      store1(p.rec + 6, jo, nl, fn);
      store1(p.rec + 7, jo, nl, delta);
    }
  } else { // ft is left as it is (the history of a later frictional stage); the force -fn n
    if (nl == W) {
      store1_full(p.rec + 3, jo, n.x);
      store4_rows(p.rec + 4, jo, n.y, n.z, fn, delta);
    } else {
      store3(p.rec + 3, jo, nl, n);
      store1(p.rec + 6, jo, nl, fn);
      store1(p.rec + 7, jo, nl, delta);
    }
  }
  const vd rel = delta / select((vm)(rb < ra), rb, ra); // delta / std::min(ra, rb)
  wv = select((vm)(wv < rel), rel, wv);                 // std::max(worst, rel)
}

template <bool Friction>
double lanes(const erodem::dem::PairBatch& p, const std::int32_t* idx, std::size_t m,
             double worst) {
  const vd hdt = splat(0.5 * p.dt), dt = splat(p.dt), tp = splat(p.tan_phi);
  vd wv = splat(worst);
  std::size_t k0 = 0;
  for (; k0 + W <= m; k0 += W) {
    if constexpr (Friction) {
      // the particles' velocities and spins of the lanes two sets on, mostly not in the
      // cache (the distance test read their positions only)
      constexpr std::size_t ahead = 2 * W;
      if (k0 + ahead + W <= m)
        for (int l = 0; l < W; ++l) {
          const std::int32_t c = idx[k0 + ahead + std::size_t(l)];
          const std::ptrdiff_t a = 3 * std::ptrdiff_t(p.a[c]), b = 3 * std::ptrdiff_t(p.b[c]);
          __builtin_prefetch(p.v + a);
          __builtin_prefetch(p.w + a);
          __builtin_prefetch(p.v + b);
          __builtin_prefetch(p.w + b);
          __builtin_prefetch(p.rec + 8 * std::ptrdiff_t(c), 1); // read, then written whole
        }
    }
    block<Friction, true>(p, idx + k0, W, hdt, dt, tp, wv);
  }
  if (k0 < m)
    block<Friction, false>(p, idx + k0, int(m - k0), hdt, dt, tp, wv);
  for (int l = 0; l < W; ++l)
    worst = worst < wv[l] ? wv[l] : worst;
  return worst;
}

} // namespace
