#include "dem/simulation.hpp"
#include "core/error.hpp"
#include "core/material_check.hpp"
#include "core/removal.hpp"
#include "core/sphere.hpp"
#include "core/walls.hpp"
#include "dem/contact_batch.hpp"
#include "dem/contact_law.hpp"
#include "dem/inertia.hpp"
#include "dem/neighbour.hpp"
#include "dem/time_step.hpp"
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <omp.h>
#include <sstream>

namespace erodem::dem {

namespace {
constexpr std::size_t kGatherBlock = 256; // particles per unit of the SIMD gather
constexpr std::int64_t kPairBlock = 256;  // Verlet pairs per unit of the SIMD pair pass
/// split[0..nt]: nt ranges of the blocks [0, nb), about equal in their sums of base +
/// count[k] (count reset to zeros when it is not nb long: equal ranges)
void balanced_split(std::vector<std::int32_t>& count, std::int64_t nb, std::int64_t base,
                    std::vector<std::int64_t>& split) {
  if (count.size() != std::size_t(nb))
    count.assign(std::size_t(nb), 0);
  const std::int64_t nt = std::int64_t(split.size()) - 1;
  std::int64_t total = 0;
  for (const std::int32_t c : count)
    total += base + c;
  std::int64_t acc = 0, t = 1;
  split[0] = 0;
  for (std::int64_t k = 0; k < nb && t < nt; ++k) {
    acc += base + count[std::size_t(k)];
    while (t < nt && acc * nt >= total * t)
      split[std::size_t(t++)] = k + 1;
  }
  for (; t <= nt; ++t)
    split[std::size_t(t)] = nb;
}
// the first coordinate of an array of Vec3 (or of pair records) for the SIMD kernels, null
// for an empty array (v.data()->... on an empty vector dereferences a null pointer)
template <class V> auto flat(V& v) -> decltype(v.data()->data()) {
  return v.empty() ? nullptr : v.data()->data();
}
template <class V> auto flat_rec(V& v) -> decltype(v.data()->ft.data()) {
  return v.empty() ? nullptr : v.data()->ft.data();
}
/// a pair that just separated loses its force and its history (METHODS 2.1): the force -fn n
/// (+ ft) is +-0 from here
template <bool Friction> void separate_pair(PairRec& q) {
  q.fn = 0.0;
  if constexpr (Friction) {
    q.ft.setZero();
    q.delta = 0.0;
  }
}
inline double sgn(double x) {
  return static_cast<double>((x > 0.0) - (x < 0.0));
}
/// METHODS 1.3: the normal stiffness of a particle-wall contact, K_n = k_n/2 (frictionless
/// walls), from the particle's k_n (N/m)
inline double wall_stiffness(double kn) {
  return 0.5 * kn;
}
/// Overlap of a sphere (centre x, radius r) with wall w of box b (m): > 0 in contact, minus
/// the gap otherwise
inline double wall_overlap(const Vec3& x, double r, const Box& b, int w) {
  const int k = w / 2;
  return r - (w % 2 == 0 ? x[k] - b.lo[k] : b.hi[k] - x[k]);
}
} // namespace

const char* dt_rule_name(DtRule r) {
  switch (r) {
  case DtRule::pwave:
    return "pwave: alpha*min sqrt(m/k_n) (no contacts)";
  case DtRule::contacts:
    return "contacts: alpha*min sqrt(m/K) per dof (METHODS 2.2)";
  case DtRule::fixed:
    return "fixed";
  }
  return "?";
}

Simulation::Simulation(const State& s, const Options& opt)
    : opt_(opt), kernel_(resolve_kernel(opt.kernel)) {
  const std::size_t n = s.radius.size();
  // small scenes run on one thread: fork/join costs more than the work there
  nt_ = n < static_cast<std::size_t>(std::max(0, opt_.serial_below))
            ? 1
            : (opt_.threads > 0 ? opt_.threads : omp_get_max_threads());
  fused_ = opt_.layout == Layout::fused || (opt_.layout == Layout::automatic && nt_ == 1);
  if (s.id.size() != n || s.pos.size() != n || s.vel.size() != n || s.angvel.size() != n ||
      s.fraction.size() != n)
    throw InputError("dem: per-particle arrays of the state differ in length");
  if (n > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 2))
    throw InputError("dem: too many particles");
  for (std::size_t i = 0; i < n; ++i)
    if (!(s.radius[i] > 0.0) || !std::isfinite(s.radius[i]) || !s.pos[i].allFinite() ||
        !s.vel[i].allFinite() || !s.angvel[i].allFinite())
      throw InputError("dem: particle index " + std::to_string(i) +
                       ": radius must be > 0 and position/velocity finite");
  if (!(opt_.density_scaling >= 1.0 && opt_.density_scaling < 1e6))
    throw UsageError("dem: density scaling factor must be in [1, 1e6)");
  id_ = s.id;
  fraction_ = s.fraction;
  r_ = s.radius;
  x_ = s.pos;
  v_ = s.vel;
  w_ = s.angvel;
  f_.assign(n, Vec3::Zero());
  t_.assign(n, Vec3::Zero());
  mat_ = s.material;
  if (const std::string bad = material_problem(mat_); !bad.empty())
    throw InputError("dem: material: " + bad);
  friction_deg_ = mat_.friction_deg;
  tan_phi_ = std::tan(friction_deg_ * std::numbers::pi / 180.0);
  zeta_ = mat_.damping;
  box_ = s.box;
  for (int k = 0; k < 3; ++k)
    if (!(box_.hi[k] > box_.lo[k]))
      throw InputError("dem: box has non-positive size");
  if (box_.reference_size.minCoeff() <= 0.0)
    box_.reference_size = box_.size();
  time_ = s.time;
  step_ = s.step;
  original_solid_mass_ = s.original_solid_mass;
  update_particle_properties();
  sync_xr();
  rebuild();
  // restore the contact history
  for (const Contact& c : s.contacts) {
    if (c.b < 0)
      continue; // wall contacts carry no history (frictionless walls)
    if (c.a < 0 || c.a >= static_cast<std::int64_t>(n) || c.b >= static_cast<std::int64_t>(n) ||
        c.a == c.b)
      throw InputError("dem: contact refers to a missing particle");
    if (!c.ft.allFinite() || !std::isfinite(c.fn))
      throw InputError("dem: contact force not finite");
    const auto a = static_cast<std::int32_t>(std::min(c.a, c.b));
    const auto b = static_cast<std::int32_t>(std::max(c.a, c.b));
    const auto first = pairs_.b.begin() + own_start_[a],
               last = pairs_.b.begin() + own_start_[a + 1];
    auto it = std::lower_bound(first, last, b);
    if (it == last || *it != b)
      continue; // not touching: no history to keep
    const auto k = it - pairs_.b.begin();
    if (tan_phi_ > 0.0)
      pairs_.rec[k].ft = (c.a == a) ? c.ft : Vec3(-c.ft);
    pairs_.rec[k].n = (x_[b] - x_[a]).normalized();
  }
  compute_forces_static();
  if (opt_.fixed_dt > 0.0) {
    dt_ = opt_.fixed_dt;
    dt_rule_ = DtRule::fixed;
  } else {
    update_dt();
    // resume mid-interval: the file's dt, computed by the same rule a few steps earlier
    // (within 1 % of update_dt's); a larger one is not this scene's (another density
    // scaling, a damaged file: 1.0 s blew up on the first step) and is not used
    if (s.dt > 0.0 && step_ % opt_.dt_interval != 0 && s.dt <= 1.25 * dt_)
      dt_ = s.dt;
  }
}

void Simulation::update_particle_properties(bool rescale_radius) {
  const std::size_t n = r_.size();
  m_.resize(n);
  inv_m_.resize(n);
  inv_i_.resize(n);
  kn_.resize(n);
  kt_.resize(n);
  r_min_ = std::numeric_limits<double>::infinity();
  for (double r : r_)
    r_min_ = std::min(r_min_, r);
  if (n == 0)
    r_min_ = 0.0;
  // density scaling (METHODS 2.2, Options::density_scaling): sqrt(m/k_n) grows like the
  // radius, so particles below r_s = F r_min get the inertia of density rho (r_s/r)^2 and
  // the critical time step of a particle of radius r_s. r_s is set from the radii given
  // (construction, set_radii), not moved when particles are removed (erosion).
  if (rescale_radius)
    ds_radius_ = opt_.density_scaling * r_min_;
  const double rs = ds_radius_;
  double msum = 0.0, dsum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = r_[i];
    const double m = sphere_mass(r, mat_.density);
    msum += m;
    dsum += 2.0 * r;
    m_[i] = r < rs ? m * (rs / r) * (rs / r) : m; // simulated (scaled) mass
    inv_m_[i] = 1.0 / m_[i];
    inv_i_[i] = 1.0 / (0.4 * m_[i] * r * r);      // METHODS 2.2: I = (2/5) m R^2
    kn_[i] = normal_stiffness(mat_.kn_over_d, r); // METHODS 1.3: k_n = (k_n/D) D
    kt_[i] = mat_.kt_over_kn * kn_[i];
  }
  m_mean_ = n > 0 ? msum / double(n) : 0.0; // true masses (inertia number)
  double ssum = 0.0;
  for (double m : m_)
    ssum += m;
  m_mean_sim_ = n > 0 ? ssum / double(n) : 0.0;
  d_mean_ = n > 0 ? dsum / double(n) : 0.0;
}

// ---------------------------------------------------------------------------
// Verlet list
void Simulation::rebuild(bool carry_walls) {
  sync_x();
  const std::size_t n = r_.size();
  // the skin follows the motion (Options::skin_min; a cost knob: no bit depends on it)
  if (skin_frac_ < 0.0 || opt_.skin_min >= opt_.skin) {
    skin_frac_ = opt_.skin;
  } else {
    const std::int64_t interval = step_ - step_built_;
    if (interval < 50)
      skin_frac_ = std::min(opt_.skin, 1.25 * skin_frac_);
    else if (interval > 200)
      skin_frac_ = std::max(opt_.skin_min, 0.8 * skin_frac_);
  }
  step_built_ = step_;
  skin_ = skin_frac_ * r_min_;
  PairList pl = find_pairs(x_, r_, skin_, nt_);
  const std::size_t np = pl.a.size();
  // carry the history and the last force of pairs present in both lists (both sorted
  // by (a, b)); a carried fn > 0 marks a pair that was touching
  std::vector<std::int64_t> src(np, -1);
  const std::vector<std::int32_t>&oa = pairs_.a, &ob = pairs_.b;
  std::size_t o = 0;
  for (std::size_t k = 0; k < np && o < oa.size(); ++k) {
    const std::int64_t key = (std::int64_t(pl.a[k]) << 32) | pl.b[k];
    while (o < oa.size() && ((std::int64_t(oa[o]) << 32) | ob[o]) < key)
      ++o;
    if (o < oa.size() && oa[o] == pl.a[k] && ob[o] == pl.b[k])
      src[k] = static_cast<std::int64_t>(o);
  }
  PairArrays next = pairs_.gathered(src);
  if (static_forces_) { // the forces of compute_forces_static follow their pairs
    std::vector<PairOut> so(np);
    for (std::size_t k = 0; k < np; ++k)
      if (src[k] >= 0)
        so[k] = static_out_[std::size_t(src[k])];
    static_out_ = std::move(so);
  }
  next.a = std::move(pl.a);
  next.b = std::move(pl.b);
  pairs_ = std::move(next);
  own_start_.assign(n + 1, 0);
  in_start_.assign(n + 1, 0);
  for (std::size_t k = 0; k < np; ++k) {
    ++own_start_[pairs_.a[k] + 1];
    ++in_start_[pairs_.b[k] + 1];
  }
  for (std::size_t i = 1; i <= n; ++i) {
    own_start_[i] += own_start_[i - 1];
    in_start_[i] += in_start_[i - 1];
  }
  in_list_.resize(np);
  {
    std::vector<std::int32_t> fill(in_start_.begin(), in_start_.end() - 1);
    for (std::size_t k = 0; k < np; ++k)
      in_list_[fill[pairs_.b[k]]++] = static_cast<std::int32_t>(k);
  }
  if (kernel_ != Kernel::scalar) {
    build_gather_lists();
    update_pair_stiffness();
  }
  // wall candidates. The last pass's wall forces follow their contacts, as the pairs' do: a
  // touching wall contact is a candidate whatever the skin, so what reads them before the next
  // pass (critical_dt after set_radii, the state) does not depend on the skin
  std::vector<std::int32_t> owp;
  std::vector<std::int8_t> oww;
  std::vector<double> owfn;
  if (carry_walls) {
    owp.swap(wp_);
    oww.swap(ww_);
    owfn.swap(wfn_);
  }
  wp_.clear();
  ww_.clear();
  wstart_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (int w = 0; w < n_walls; ++w) {
      const double gap = -wall_overlap(x_[i], r_[i], box_, w);
      if (gap < skin_) {
        wp_.push_back(static_cast<std::int32_t>(i));
        ww_.push_back(static_cast<std::int8_t>(w));
      }
    }
    wstart_[i + 1] = static_cast<std::int32_t>(wp_.size());
  }
  wfn_.assign(wp_.size(), 0.0);
  for (std::size_t e = 0, o = 0; e < wp_.size() && o < owp.size(); ++e) { // both sorted
    while (o < owp.size() && (owp[o] < wp_[e] || (owp[o] == wp_[e] && oww[o] < ww_[e])))
      ++o;
    if (o < owp.size() && owp[o] == wp_[e] && oww[o] == ww_[e])
      wfn_[e] = owfn[o];
  }
  x_build_ = x_;
  r_build_ = r_;
  dr_max_ = 0.0;
  box_build_ = box_;
  disp_bound_ = 0.0;
  {
    // the positions' rounding per step: |fl(x + dx) - (x + dx)| <= sqrt(3) ulp(|x|_max) / 2 in
    // norm; 8 2^-52 |x|_max also covers |x| growing to twice its build value
    double xm = 0.0;
    for (const Vec3& x : x_)
      xm = std::max(xm, x.cwiseAbs().maxCoeff());
    disp_margin_ = 8.0 * std::ldexp(xm, -52);
  }
  ++rebuilds_;
}

void Simulation::update_pair_stiffness() {
  // METHODS 2.1: K = k_a k_b / (k_a + k_b), as contact_law computes it
  const std::size_t np = pairs_.size();
  kn_pair_.resize(np);
  kt_pair_.resize(np);
  for (std::size_t c = 0; c < np; ++c) {
    const auto a = std::size_t(pairs_.a[c]), b = std::size_t(pairs_.b[c]);
    kn_pair_[c] = series_stiffness(kn_[a], kn_[b]);
    kt_pair_[c] = series_stiffness(kt_[a], kt_[b]);
  }
}

void Simulation::build_gather_lists() {
  // a particle's sum loops over its own pairs and then its in-pairs, the live ones only
  // (GatherBatch). Within each block of kGatherBlock particles (the gather's unit of work)
  // the particles are visited by ascending live count (the fused pass's deferred ones last),
  // ties by index: consecutive particles
  // loop the same number of times, so the loop's exit is predicted, and the pairs read stay
  // those of nearby particles. The order of the particles changes no sum (each is one
  // particle's, in the scalar order).
  const std::size_t n = r_.size();
  std::vector<std::int32_t> count(n, 0);
  for (std::size_t c = 0; c < pairs_.size(); ++c)
    if (pairs_.live[c] != 0) {
      ++count[std::size_t(pairs_.a[c])];
      ++count[std::size_t(pairs_.b[c])];
    }
  // the fused pass's threads: ranges of blocks of about equal cost (a Verlet pair's distance
  // test and two per live entry: its law and its sum), and each range's deferred particles
  // (a pair with a in an earlier range: that thread writes its record and reads the particle)
  const std::size_t nblk = (n + kGatherBlock - 1) / kGatherBlock;
  {
    std::vector<std::int32_t> cost(nblk, 0);
    for (std::size_t i = 0; i < n; ++i)
      cost[i / kGatherBlock] += 2 * count[i] + (own_start_[i + 1] - own_start_[i]);
    split_fused_.resize(std::size_t(nt_) + 1);
    balanced_split(cost, std::int64_t(nblk), 8 * std::int64_t(kGatherBlock), split_fused_);
    gdeferred_.assign(n, 0);
    for (int t = 1; fused_ && t < nt_; ++t) {
      const std::size_t p0 = std::size_t(split_fused_[std::size_t(t)]) * kGatherBlock;
      const std::size_t p1 =
          std::min(n, std::size_t(split_fused_[std::size_t(t) + 1]) * kGatherBlock);
      for (std::size_t i = p0; i < p1; ++i) // in_list_ by ascending pair: the smallest a first
        gdeferred_[i] =
            in_start_[i] < in_start_[i + 1] &&
            std::size_t(pairs_.a[std::size_t(in_list_[std::size_t(in_start_[i])])]) < p0;
    }
  }
  gorder_.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    gorder_[i] = static_cast<std::int32_t>(i);
  gnd_.assign(nblk, 0);
  for (std::size_t b0 = 0; b0 < n; b0 += kGatherBlock) {
    std::stable_sort(gorder_.begin() + std::ptrdiff_t(b0),
                     gorder_.begin() + std::ptrdiff_t(std::min(n, b0 + kGatherBlock)),
                     [&](std::int32_t i, std::int32_t j) {
                       return gdeferred_[i] != gdeferred_[j] ? gdeferred_[i] < gdeferred_[j]
                                                             : count[i] < count[j];
                     });
    for (std::size_t i = b0; i < std::min(n, b0 + kGatherBlock); ++i)
      gnd_[b0 / kGatherBlock] += gdeferred_[i] == 0;
  }
  gstart_.resize(n + 1);
  glive_.resize(n);
  gpos_.resize(n);
  gentry_.assign(2 * pairs_.size() + kGatherAhead, 0); // the padding: pair 0 (a prefetch)
  std::size_t e = 0;
  gstart_[0] = 0;
  for (std::size_t p = 0; p < n; ++p) {
    const std::size_t i = std::size_t(gorder_[p]);
    gpos_[i] = static_cast<std::int32_t>(p);
    for (int live = 1; live >= 0; --live) { // the live slots, then the others
      for (std::int32_t c = own_start_[i]; c < own_start_[i + 1]; ++c)
        if (pairs_.live[c] == live)
          gentry_[e++] = static_cast<std::uint32_t>(c);
      for (std::int32_t q = in_start_[i]; q < in_start_[i + 1]; ++q)
        if (pairs_.live[in_list_[q]] == live)
          gentry_[e++] = static_cast<std::uint32_t>(in_list_[q]) | 0x80000000u;
      if (live == 1)
        glive_[p] = static_cast<std::int32_t>(e) - gstart_[p];
    }
    gstart_[p + 1] = static_cast<std::int32_t>(e);
  }
  gblock_live_.assign((n + kGatherBlock - 1) / kGatherBlock, 0);
  for (std::size_t p = 0; p < n; ++p)
    gblock_live_[p / kGatherBlock] += glive_[p];
}

void Simulation::apply_live_changes() {
  // the pairs whose live flag the pair pass changed: each one's entry moves into or out of
  // the live slots of both its particles. The live slots stay in the scalar order (own pairs
  // by ascending pair, then in-pairs by ascending pair: ascending entry values), so the result
  // does not depend on the order of the changes; the other slots' order matters to nothing.
  for (const auto& list : live_changes_)
    for (const std::int32_t c : list)
      for (int side = 0; side < 2; ++side)
        apply_live_change(c, side);
}

void Simulation::apply_live_change(std::int32_t c, int side) {
  // the slots of one particle of pair c (side 0: a, 1: b), which only they change
  const bool live = pairs_.live[c] != 0;
  const std::uint32_t v = static_cast<std::uint32_t>(c) | (side == 0 ? 0u : 0x80000000u);
  const std::size_t p = std::size_t(gpos_[std::size_t(side == 0 ? pairs_.a[c] : pairs_.b[c])]);
  const auto s = gentry_.begin() + gstart_[p];
  const auto l = s + glive_[p], end = gentry_.begin() + gstart_[p + 1];
  if (live) {
    const auto j = std::find(l, end, v);
    if (j == end)
      return; // already live (cannot happen: a flag changes once per pass)
    std::rotate(std::lower_bound(s, l, v), j, j + 1);
    ++glive_[p];
    ++gblock_live_[p / kGatherBlock];
  } else {
    const auto k = std::find(s, l, v);
    if (k == l)
      return;
    std::rotate(k, k + 1, l);
    --glive_[p];
    --gblock_live_[p / kGatherBlock];
  }
}

double Simulation::max_displacement2() const {
  const std::int64_t n = static_cast<std::int64_t>(r_.size());
  double dmax2 = 0.0;
#pragma omp parallel for schedule(static) num_threads(nt_) reduction(max : dmax2)
  for (std::int64_t i = 0; i < n; ++i)
    dmax2 = std::max(dmax2, (x_[i] - x_build_[i]).squaredNorm());
  return dmax2;
}

bool Simulation::rebuild_due(double displacement) const {
  const double d = displacement + dr_max_;
  double inward = 0.0;
  for (int k = 0; k < 3; ++k) {
    inward = std::max(inward, box_.lo[k] - box_build_.lo[k]);
    inward = std::max(inward, box_build_.hi[k] - box_.hi[k]);
  }
  return 2.0 * d > skin_ || d + inward > skin_ || !(d == d);
}

void Simulation::maybe_rebuild(double dmax2) {
  const double d = std::sqrt(dmax2);
  if (rebuild_due(d))
    rebuild(); // sets disp_bound_ = 0
  else
    disp_bound_ = d * (1.0 + kBoundSlack) + disp_margin_;
}

void Simulation::maybe_rebuild_bounded(double step_move2) {
  // The Verlet test without reading x_build_ every step (README "Performance"): the largest
  // displacement since the build is at most the sum of each step's largest move, plus each
  // step's rounding of the positions (disp_margin_: below 2^-52 |x| per step), so while that
  // bound does not call for a rebuild the exact largest displacement does not either; when it
  // does, the exact one decides, as it did every step before, and the bound starts again
  // from it. The same rebuilds at the same steps: the same bits.
  disp_bound_ += std::sqrt(step_move2) * (1.0 + kBoundSlack) + disp_margin_;
  if (rebuild_due(disp_bound_)) {
    sync_x();
    maybe_rebuild(max_displacement2());
  }
}

// ---------------------------------------------------------------------------
// forces
template <bool Friction, class OnChange>
std::size_t Simulation::pair_chunk(const PairBatch& pb, std::int64_t c0, std::int64_t c1,
                                   double& worst, OnChange&& changed) {
  // the SIMD pair pass on the pairs [c0, c1) (at most kPairBlock): the distance test, the pairs
  // that just separated cleared, each changed live flag to `changed`, the law in the lanes
  std::int32_t idx[kPairBlock + 4], sep[kPairBlock], chg[kPairBlock];
  std::size_t nsep = 0, nchg = 0;
  const std::size_t m = touching_avx2(pb, c0, c1, idx, sep, nsep, chg, nchg);
  for (std::size_t q = 0; q < nsep; ++q)
    separate_pair<Friction>(pairs_.rec[std::size_t(sep[q])]);
  for (std::size_t q = 0; q < nchg; ++q)
    changed(chg[q]);
  worst = contact_batch(kernel_, Friction, pb, idx, m, worst);
  return m;
}

double Simulation::wall_contact(std::size_t e) {
  // METHODS 1.3: wall contact e's normal force (frictionless walls) at the present positions;
  // its overlap / the particle's radius returned (minus the gap where it does not touch)
  const std::int32_t i = wp_[e];
  // the SIMD kernels' positions are in xr_ (x_ may be behind: x_stale_)
  const Vec3 x =
      kernel_ == Kernel::scalar
          ? x_[i]
          : Vec3(xr_[4 * std::size_t(i)], xr_[4 * std::size_t(i) + 1], xr_[4 * std::size_t(i) + 2]);
  const double delta = wall_overlap(x, r_[i], box_, ww_[e]);
  wfn_[e] = delta > 0.0 ? wall_stiffness(kn_[i]) * delta : 0.0;
  return delta / r_[i];
}

template <bool Friction> void Simulation::compute_forces(NextStep* next) {
  const std::int64_t np = static_cast<std::int64_t>(pairs_.size());
  const double dt = dt_, tp = tan_phi_;
  double worst = 0.0; // largest relative overlap of this step
  // most Verlet pairs are not touching; a pair that just separated loses its force and its
  // history (METHODS 2.1, separate_pair). The forces are this pass's from here
  // (compute_forces_static's are dropped), made with r_
  if (static_forces_) {
    static_forces_ = false;
    static_out_ = std::vector<PairOut>();
  }
  r_pass_held_ = false;
  const Kernel kernel = kernel_;
  PairBatch pb;
  if (kernel != Kernel::scalar) {
    pb.a = pairs_.a.data();
    pb.b = pairs_.b.data();
    pb.v = flat(v_);
    pb.w = flat(w_);
    pb.r = r_.data();
    pb.xr = xr_.data();
    pb.kn_pair = kn_pair_.data();
    pb.kt_pair = kt_pair_.data();
    pb.rec = flat_rec(pairs_.rec);
    pb.live = pairs_.live.data();
    pb.dt = dt;
    pb.tan_phi = tp;
    live_changes_.resize(std::size_t(nt_));
    for (auto& l : live_changes_)
      l.clear();
    if (next != nullptr && fused_) {
      fused_pass<Friction>(pb, next);
      return;
    }
    split_pairs_.resize(std::size_t(nt_) + 1);
    balanced_split(block_touch_, (np + kPairBlock - 1) / kPairBlock, 62, split_pairs_);
  }
#pragma omp parallel num_threads(nt_)
  {
    double wt = 0.0; // this thread's largest ratio (worst is 0 here; read in the critical only)
    if (kernel == Kernel::scalar) {
      // the reference: contact_law pair by pair
#pragma omp for schedule(static) nowait
      for (std::int64_t c = 0; c < np; ++c) {
        const std::int32_t a = pairs_.a[c], b = pairs_.b[c];
        const double rs = r_[a] + r_[b];
        PairRec& q = pairs_.rec[std::size_t(c)];
        if ((x_[b] - x_[a]).squaredNorm() >= rs * rs) { // NaN: on to the law (NaN forces)
          if (q.fn != 0.0)
            separate_pair<Friction>(q);
          continue;
        }
        const PairForce pf =
            contact_law<Friction>(x_[a], x_[b], v_[a], v_[b], w_[a], w_[b], r_[a], r_[b], kn_[a],
                                  kn_[b], kt_[a], kt_[b], dt, tp, q.ft, q.n);
        // the record (PairRec): with friction the law has written ft and n
        if constexpr (!Friction)
          q.n = pf.n;
        q.fn = pf.fn;
        q.delta = pf.delta;
        wt = std::max(wt, pf.delta / std::min(r_[a], r_[b]));
      }
    } else {
      // blocks of pairs: the distance test collects the touching ones, whose contact law
      // runs in SIMD lanes, bitwise the scalar one's (contact_batch.hpp)
      constexpr std::int64_t block = kPairBlock;
      // each thread its range of blocks, of about equal cost by the last pass's touching
      // counts (balanced_split); a block's results do not depend on the thread that does it.
      // The thread's changes of live flags are in the order of its blocks: the threads'
      // lists in turn are in pair order (apply_live_changes does not depend on it anyway).
      const std::size_t t = std::size_t(omp_get_thread_num());
      const std::size_t nth = std::size_t(omp_get_num_threads());
      std::vector<std::int32_t>& changes = live_changes_[t];
      const std::int64_t k0 = nth == std::size_t(nt_) ? split_pairs_[t] : 0;
      const std::int64_t k1 = nth == std::size_t(nt_) ? split_pairs_[t + 1]
                              : t == 0                ? split_pairs_.back()
                                                      : 0; // fewer threads than asked: one does all
      for (std::int64_t k = k0; k < k1; ++k)
        block_touch_[std::size_t(k)] = static_cast<std::int32_t>(
            pair_chunk<Friction>(pb, k * block, std::min(np, (k + 1) * block), wt,
                                 [&](std::int32_t c) { changes.push_back(c); }));
    }
    // the wall contacts read only positions and radii, and write only their own forces: on
    // without waiting for the other threads' pairs (no barrier in between)
    const std::int64_t nw = static_cast<std::int64_t>(wp_.size());
#pragma omp for schedule(static) nowait
    for (std::int64_t e = 0; e < nw; ++e)
      wt = std::max(wt, wall_contact(std::size_t(e)));
#pragma omp critical(erodem_dem_worst)
    worst = std::max(worst, wt); // a max: the same in any order (NaN ratios are ignored)
  }
  if (kernel != Kernel::scalar)
    apply_live_changes();
  peak_overlap_ = std::max(peak_overlap_, worst);
  const bool unhealthy = opt_.health_checks && worst > opt_.max_overlap;
  // the next step's leapfrog in the gather, unless this step fails its check (which reports
  // the positions of this step)
  gather(Friction, unhealthy ? nullptr : next);
  if (unhealthy) {
    sync_x(); // this step's positions (no leapfrog was done)
    check_health_forces();
  }
}

void Simulation::compute_forces_static() {
  // the forces at the present positions from the stored history, without advancing it: the
  // record's n stays the history (the normal of the last step), so these forces are kept
  // apart (static_out_) until the next pair pass
  const std::int64_t np = static_cast<std::int64_t>(pairs_.size());
  static_out_.resize(std::size_t(np));
  static_forces_ = true;
#pragma omp parallel for schedule(static) num_threads(nt_)
  for (std::int64_t c = 0; c < np; ++c) {
    const std::int32_t a = pairs_.a[c], b = pairs_.b[c];
    PairRec& q = pairs_.rec[std::size_t(c)];
    const PairForce pf = contact_force_static(x_[a], x_[b], r_[a], r_[b], kn_[a], kn_[b], q.ft);
    q.fn = pf.fn;
    static_out_[std::size_t(c)] = PairOut{pf.force, pf.la, pf.n_cross_ft, pf.lb};
    // live: the forces are not all zeros (PairArrays::live)
    pairs_.live[c] = !(pf.force == Vec3::Zero() && pf.la == 0.0 && pf.n_cross_ft == Vec3::Zero() &&
                       pf.lb == 0.0);
    if (pf.fn == 0.0)
      q.ft.setZero();
  }
  if (kernel_ != Kernel::scalar)
    build_gather_lists(); // the live flags are new
  const std::int64_t nw = static_cast<std::int64_t>(wp_.size());
  for (std::int64_t e = 0; e < nw; ++e)
    wall_contact(std::size_t(e));
  gather(tan_phi_ > 0.0);
}

void Simulation::gather(bool friction, NextStep* next) {
  if (friction)
    gather_particles<true>(next);
  else
    gather_particles<false>(next);
  sum_wall_forces();
}

void Simulation::sum_wall_forces() {
  wall_force_.fill(0.0);
  wall_stiff_.fill(0.0);
  for (std::size_t e = 0; e < wp_.size(); ++e) {
    if (wfn_[e] > 0.0) {
      wall_force_[ww_[e]] += wfn_[e];
      wall_stiff_[ww_[e]] += wall_stiffness(kn_[wp_[e]]);
    }
  }
}

void Simulation::sync_x() {
  if (!x_stale_)
    return;
  const std::size_t n = r_.size();
  const double* xr = xr_.data();
  for (std::size_t i = 0; i < n; ++i)
    x_[i] = Vec3(xr[4 * i], xr[4 * i + 1], xr[4 * i + 2]);
  x_stale_ = false;
}

void Simulation::sync_xr() {
  if (kernel_ == Kernel::scalar)
    return; // the scalar loops read x_ and r_
  const std::size_t n = r_.size();
  xr_.assign(4 * n, 0.0);
  double* xr = xr_.data();
  for (std::size_t i = 0; i < n; ++i) {
    xr[4 * i] = x_[i].x();
    xr[4 * i + 1] = x_[i].y();
    xr[4 * i + 2] = x_[i].z();
    xr[4 * i + 3] = r_[i];
  }
}

ParticleBatch Simulation::particle_batch(double dt, double zeta, double lim) {
  ParticleBatch pb;
  pb.xr = xr_.data();
  pb.f = flat(f_);
  pb.t = flat(t_);
  pb.inv_m = inv_m_.data();
  pb.inv_i = inv_i_.data();
  pb.r = r_.data();
  pb.v = flat(v_);
  pb.w = flat(w_);
  pb.dt = dt;
  pb.zeta = zeta;
  pb.lim = lim;
  return pb;
}

GatherBatch Simulation::gather_batch() {
  GatherBatch g;
  g.order = gorder_.data();
  g.start = gstart_.data();
  g.nlive = glive_.data();
  g.entry = gentry_.data();
  g.wstart = wstart_.data();
  g.ww = ww_.data();
  g.wfn = wfn_.data();
  g.rec = flat_rec(pairs_.rec);
  g.r = r_.data();
  g.f = flat(f_);
  g.t = flat(t_);
  return g;
}

template <bool Friction> void Simulation::fused_pass(const PairBatch& pb, NextStep* next) {
  // The pair pass, the gather and the next leapfrog in one pass over the blocks of particles
  // (README "Performance"): a block's pairs (those with a in the block: own_start_), its wall
  // contacts, then its sums and leapfrog, while its records and particles are in the cache.
  // Pairs have a < b, so when the pass reaches a block every pair of its particles is done
  // (a pair (a, i) with a < i was done with a's block) and no pair still to do reads them.
  // With several threads each has a range of blocks; a particle with a pair from an earlier
  // range (deferred, build_gather_lists) waits, as do its slots' live changes, for the end of
  // all ranges. Every pair's law, every particle's sum and leapfrog is the one of the separate
  // passes (compute_forces, gather_particles, run) on the same inputs: the same bits.
  const std::int64_t n = static_cast<std::int64_t>(r_.size());
  constexpr std::int64_t block = kGatherBlock;
  const std::int64_t nb = (n + block - 1) / block;
  const GatherBatch g = gather_batch();
  const ParticleBatch pt = particle_batch(next->dt, next->zeta, next->lim);
  const bool damping = next->damping, check = opt_.health_checks;
  const double max_overlap = opt_.max_overlap;
  gdone_.assign(std::size_t(nb), 0);
  x_stale_ = true; // the leapfrog below moves the particles in xr_
  live_queue_.resize(std::size_t(nt_));
  for (auto& q : live_queue_)
    q.clear();
  std::atomic<bool> stop{false}; // an overlap past the limit: no more leapfrogs in the pass
  double worst = 0.0, dmax2 = 0.0;
  bool bad = false;
#pragma omp parallel num_threads(nt_) reduction(max : worst, dmax2) reduction(|| : bad)
  {
    const std::size_t t = std::size_t(omp_get_thread_num());
    const std::size_t nth = std::size_t(omp_get_num_threads());
    // fewer threads than asked: one does all ranges, in order (the deferred still wait)
    const std::int64_t k0 = nth == std::size_t(nt_) ? split_fused_[t] : 0;
    const std::int64_t k1 = nth == std::size_t(nt_) ? split_fused_[t + 1] : t == 0 ? nb : 0;
    std::vector<std::uint32_t>& queue = live_queue_[t];
    double wt = 0.0;
    bool stopped = false;
    for (std::int64_t k = k0; k < k1; ++k) {
      const std::int64_t i0 = k * block, i1 = std::min(n, i0 + block);
      const std::int64_t ce = own_start_[std::size_t(i1)];
      for (std::int64_t c0 = own_start_[std::size_t(i0)]; c0 < ce; c0 += kPairBlock)
        pair_chunk<Friction>(pb, c0, std::min(ce, c0 + kPairBlock), wt, [&](std::int32_t c) {
          for (int side = 0; side < 2; ++side) {
            if (gdeferred_[std::size_t(side == 0 ? pairs_.a[c] : pairs_.b[c])] != 0)
              queue.push_back(static_cast<std::uint32_t>(c) | (side == 0 ? 0u : 0x80000000u));
            else
              apply_live_change(c, side);
          }
        });
      for (std::int32_t e = wstart_[std::size_t(i0)]; e < wstart_[std::size_t(i1)]; ++e)
        wt = std::max(wt, wall_contact(std::size_t(e)));
      if (check && !stopped && (wt > max_overlap || stop.load(std::memory_order_relaxed))) {
        stopped = true; // this thread integrates no more blocks: the check needs the positions
        stop.store(true, std::memory_order_relaxed);
      }
      if (stopped)
        continue;
      const std::int32_t nd = gnd_[std::size_t(k)];
      gather_avx2(Friction, g, i0, i0 + nd);
      if (nd == i1 - i0)
        integrate_avx2(Friction, damping, pt, i0, i1, dmax2, bad);
      else
        integrate_list_avx2(Friction, damping, pt, gorder_.data() + i0, nd, dmax2, bad);
      gdone_[std::size_t(k)] = 1;
    }
    worst = std::max(worst, wt);
  }
  for (const auto& q : live_queue_) // in any order (apply_live_changes)
    for (const std::uint32_t v : q)
      apply_live_change(static_cast<std::int32_t>(v & 0x7fffffffu), int(v >> 31));
  peak_overlap_ = std::max(peak_overlap_, worst);
  if (check && worst > max_overlap) {
    // the worst overlap of this step's positions: the integrated particles' pairs and wall
    // contacts have none past the limit (their blocks were checked first), so leaving them out
    // leaves the same worst (check_health_forces throws for it)
    std::vector<std::uint8_t> moved(std::size_t(n), 0);
    for (std::int64_t i = 0; i < n; ++i)
      moved[std::size_t(i)] =
          gdone_[std::size_t(i / block)] != 0 && gdeferred_[std::size_t(i)] == 0;
    sync_x(); // the moved particles' next positions are left out
    check_health_forces(&moved);
    x_stale_ = true; // the rest's leapfrog below moves particles in xr_ again
  }
  // the rest: the deferred particles and the blocks a stop left, every pair done; the blocks
  // with some shared out evenly (the deferred are all in the later threads' ranges)
  rest_.clear();
  for (std::int64_t k = 0; k < nb; ++k)
    if (gdone_[std::size_t(k)] == 0 ||
        gnd_[std::size_t(k)] < std::min(n, (k + 1) * block) - k * block)
      rest_.push_back(static_cast<std::int32_t>(k));
  const std::int64_t nrest = static_cast<std::int64_t>(rest_.size());
#pragma omp parallel for schedule(static) num_threads(nt_) reduction(max                           \
                                                                     : dmax2) reduction(||         \
                                                                                        : bad)
  for (std::int64_t q = 0; q < nrest; ++q) {
    const std::int64_t k = rest_[std::size_t(q)];
    const std::int64_t i0 = k * block, i1 = std::min(n, i0 + block);
    const std::int64_t p0 = gdone_[std::size_t(k)] != 0 ? i0 + gnd_[std::size_t(k)] : i0;
    if (p0 == i1)
      continue;
    gather_avx2(Friction, g, p0, i1);
    if (p0 == i0)
      integrate_avx2(Friction, damping, pt, i0, i1, dmax2, bad);
    else
      integrate_list_avx2(Friction, damping, pt, gorder_.data() + p0, i1 - p0, dmax2, bad);
  }
  sum_wall_forces();
  next->dmax2 = dmax2;
  next->bad = bad;
  next->done = true;
}

template <bool Friction> void Simulation::gather_particles(NextStep* next) {
  const std::int64_t n = static_cast<std::int64_t>(r_.size());
  if (kernel_ != Kernel::scalar && !static_forces_) { // the same sums, a Vec3 per SIMD register
    const GatherBatch g = gather_batch();
    constexpr std::int64_t block = kGatherBlock;
    const std::int64_t nb = (n + block - 1) / block;
    // each thread its range of blocks, of about equal cost by their live entries (a block's
    // sums do not depend on the thread that makes them): per particle about as much as 5
    // entries (its loop, its wall contacts, its leapfrog)
    split_gather_.resize(std::size_t(nt_) + 1);
    balanced_split(gblock_live_, nb, 5 * block, split_gather_);
    const std::int64_t nr = nt_;
    if (next == nullptr) {
#pragma omp parallel for schedule(static, 1) num_threads(nt_)
      for (std::int64_t r = 0; r < nr; ++r)
        for (std::int64_t k = split_gather_[r]; k < split_gather_[r + 1]; ++k)
          gather_avx2(Friction, g, k * block, std::min(n, (k + 1) * block));
      return;
    }
    // fused with the next step's leapfrog (run): a block's particles (order permutes each
    // block's own) are integrated as soon as their sums are made, while f, t are in the cache;
    // each particle's integration reads only its own f, t, so the bits are those of the
    // separate loops
    const ParticleBatch pb = particle_batch(next->dt, next->zeta, next->lim);
    const bool damping = next->damping;
    double dmax2 = 0.0;
    bool bad = false;
    x_stale_ = true; // the leapfrog below moves the particles in xr_
#pragma omp parallel for schedule(static, 1) num_threads(nt_) reduction(||                         \
                                                                        : bad) reduction(max       \
                                                                                         : dmax2)
    for (std::int64_t r = 0; r < nr; ++r)
      for (std::int64_t k = split_gather_[r]; k < split_gather_[r + 1]; ++k) {
        const std::int64_t i0 = k * block, i1 = std::min(n, (k + 1) * block);
        gather_avx2(Friction, g, i0, i1);
        integrate_avx2(Friction, damping, pb, i0, i1, dmax2, bad);
      }
    next->dmax2 = dmax2;
    next->bad = bad;
    next->done = true;
    return;
  }
  // the scalar sums (also those of the forces of compute_forces_static)
#pragma omp parallel for schedule(static) num_threads(nt_)
  for (std::int64_t i = 0; i < n; ++i) {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    for (std::int32_t c = own_start_[i]; c < own_start_[i + 1]; ++c) {
      f += last_force<Friction>(c);
      if constexpr (Friction)
        t += lever(c, false) * last_n_cross_ft(c);
    }
    for (std::int32_t q = in_start_[i]; q < in_start_[i + 1]; ++q) {
      const std::int32_t c = in_list_[q];
      f -= last_force<Friction>(c);
      if constexpr (Friction)
        t += lever(c, true) * last_n_cross_ft(c);
    }
    for (std::int32_t e = wstart_[i]; e < wstart_[i + 1]; ++e) {
      const int w = ww_[e];
      f[w / 2] += (w % 2 == 0) ? wfn_[e] : -wfn_[e];
    }
    f_[i] = f;
    t_[i] = t;
  }
}

// ---------------------------------------------------------------------------
// walls (METHODS 2.3)
void Simulation::update_walls() {
  const Vec3 size = box_.size();
  const double cap_step = opt_.servo_max_step * r_min_;
  double imposed_rate = 0.0; // fastest strain-controlled axis (1/s)
  for (int k = 0; k < 3; ++k)
    if (box_.control[k] == AxisControl::strain)
      imposed_rate = std::max(imposed_rate, std::abs(box_.strain_rate[k]));
  for (int k = 0; k < 3; ++k) {
    switch (box_.control[k]) {
    case AxisControl::fixed:
      break;
    case AxisControl::strain: {
      // eps_dot = -dL/dt / L_0: each wall moves half of the length change
      const double dl = box_.strain_rate[k] * box_.reference_size[k] * dt_;
      box_.lo[k] += 0.5 * dl;
      box_.hi[k] -= 0.5 * dl;
      break;
    }
    case AxisControl::stress: {
      const double area = size[(k + 1) % 3] * size[(k + 2) % 3];
      // quasi-static speed cap (Options::servo_max_inertia): each wall moves at most
      // L_k eps_dot_max dt / 2, eps_dot_max the rate of inertia number I_max at the
      // target, or twice the fastest imposed strain rate (a servo must follow a shear).
      const double sig = std::abs(box_.stress_target[k]);
      double cap_qs = cap_step;
      if (opt_.servo_max_inertia > 0.0 && sig > 0.0 && m_mean_sim_ > 0.0)
        cap_qs = std::min(cap_qs, 0.5 * size[k] * dt_ *
                                      std::max(strain_rate_for_inertia(opt_.servo_max_inertia,
                                                                       m_mean_sim_, d_mean_, sig),
                                               2.0 * imposed_rate));
      const bool shear = imposed_rate > 0.0;
      for (int side = 0; side < 2; ++side) {
        const int w = 2 * k + side;
        const double target_force = box_.stress_target[k] * area;
        const double err = wall_force_[w] - target_force; // > 0: too much force, move out
        double& vi = box_.servo_velocity[w];
        double out = -cap_qs; // a wall without contact advances (and forgets its speed)
        if (wall_stiff_[w] <= 0.0) {
          vi = 0.0;
        } else if (!shear) {
          // all-servo stage (compaction, erosion, holding eta): the stiffness-scaled
          // proportional servo of YADE's TriaxialStressController, gain * error / K_wall,
          // at most cap_qs per step; it comes to rest, so it has no speed to learn
          vi = 0.0;
          out = std::clamp(opt_.servo_gain * err / wall_stiff_[w], -cap_qs, cap_qs);
        } else {
          // lateral walls of a shear (drained test: hold sigma_2, sigma_3). A dilating
          // shear band asks for lateral rates of 2-8x the axial one (dense fc 0.3, 40
          // coarse, 2 /s: sigma_3 rose to 156 kPa under cap_qs alone). A PI servo: the
          // integral term vi learns the wall's steady speed (it removes the proportional
          // lag speed dt K_wall / gain, 2-4 % of sigma_3 there) and the cap admits the
          // learned speed. vi integrates even while the move is capped (freezing it there
          // kept the error at 2 %), bounded by cap_step. Symmetric in both directions:
          // a relief faster than the loading lets a small sample drift sideways.
          const double cap = std::min(cap_step, std::max(cap_qs, std::abs(vi) * dt_));
          const double u = opt_.servo_gain * err / wall_stiff_[w];
          out = std::clamp(u + vi * dt_, -cap, cap);
          vi = std::clamp(vi + opt_.servo_integral * u / dt_, -cap_step / dt_, cap_step / dt_);
        }
        if (side == 0)
          box_.lo[k] -= out;
        else
          box_.hi[k] += out;
      }
      break;
    }
    }
    if (!(box_.hi[k] > box_.lo[k]))
      throw NumericalError("dem: step " + std::to_string(step_) + ": the box collapsed on axis " +
                           std::to_string(k));
  }
}

// ---------------------------------------------------------------------------
// time stepping (METHODS 2.2)
template <bool Friction, bool Damping> void Simulation::run(std::int64_t nsteps) {
  const std::int64_t n = static_cast<std::int64_t>(r_.size());
  NextStep next; // this step's leapfrog when the last step's SIMD gather did it
  for (std::int64_t s = 0; s < nsteps; ++s) {
    if (opt_.fixed_dt <= 0.0 && step_ % opt_.dt_interval == 0)
      update_dt(); // never due after a fused leapfrog (below)
    const double dt = dt_, z = zeta_, lim = opt_.max_step_move;
    bool bad = false;
    double dmax2 = 0.0; // largest squared move of this step
    if (next.done) {
      dmax2 = next.dmax2;
      bad = next.bad;
    } else if (kernel_ != Kernel::scalar) { // the same leapfrog, 4 particles per SIMD lane set
      const ParticleBatch pb = particle_batch(dt, z, lim);
      constexpr std::int64_t block = 256;
      const std::int64_t nb = (n + block - 1) / block;
      x_stale_ = true; // the leapfrog below moves the particles in xr_
#pragma omp parallel for schedule(static) num_threads(nt_) reduction(||                            \
                                                                     : bad) reduction(max          \
                                                                                      : dmax2)
      for (std::int64_t k = 0; k < nb; ++k)
        integrate_avx2(Friction, Damping, pb, k * block, std::min(n, (k + 1) * block), dmax2, bad);
    } else {
#pragma omp parallel for schedule(static) num_threads(nt_) reduction(||                            \
                                                                     : bad) reduction(max          \
                                                                                      : dmax2)
      for (std::int64_t i = 0; i < n; ++i) {
        Vec3 a = f_[i] * inv_m_[i];
        Vec3 v = v_[i];
        if constexpr (Damping) {
          // Cundall local damping, YADE form (METHODS 2.2, Appendix A):
          // a_k *= 1 - zeta sign(a_k (v_k + dt a_k / 2))
          for (int k = 0; k < 3; ++k)
            a[k] *= 1.0 - z * sgn(a[k] * (v[k] + 0.5 * dt * a[k]));
        }
        v += dt * a;
        const Vec3 dx = dt * v;
        const Vec3 x = x_[i] + dx;
        x_[i] = x;
        v_[i] = v;
        const double m2 = dx.squaredNorm();
        dmax2 = std::max(dmax2, m2);
        const double l = lim * r_[i];
        bad = bad || !(m2 <= l * l);
        if constexpr (Friction) {
          Vec3 al = t_[i] * inv_i_[i];
          Vec3 w = w_[i];
          if constexpr (Damping) {
            for (int k = 0; k < 3; ++k)
              al[k] *= 1.0 - z * sgn(al[k] * (w[k] + 0.5 * dt * al[k]));
          }
          w_[i] = w + dt * al;
        }
      }
    }
    if (bad && opt_.health_checks) {
      sync_x();
      for (std::int64_t i = 0; i < n; ++i) {
        if (!x_[i].allFinite() || !v_[i].allFinite())
          fail_particle(i, "NaN/Inf in position or velocity");
        const double mv = (dt * v_[i]).norm();
        if (!(mv <= lim * r_[i]))
          fail_particle(i, "kinetic energy blow-up: moved " + std::to_string(mv / r_[i]) +
                               " radii in one step");
      }
    }
    update_walls();
    time_ += dt;
    ++step_;
    maybe_rebuild_bounded(dmax2);
    // the SIMD gather does the next step's leapfrog, if there is one in this call and its time
    // step is this one's (no update_dt due: its exceptions come after this step's gather)
    next = NextStep{};
    if (kernel_ != Kernel::scalar && s + 1 < nsteps &&
        !(opt_.fixed_dt <= 0.0 && step_ % opt_.dt_interval == 0)) {
      next.damping = Damping;
      next.dt = dt_;
      next.zeta = zeta_;
      next.lim = opt_.max_step_move;
      compute_forces<Friction>(&next);
    } else {
      compute_forces<Friction>();
    }
  }
  sync_x(); // x_ is the particles' positions between calls
}

void Simulation::step(std::int64_t n) {
  const bool fr = tan_phi_ > 0.0, dp = zeta_ > 0.0;
  try {
    if (fr && dp)
      run<true, true>(n);
    else if (fr)
      run<true, false>(n);
    else if (dp)
      run<false, true>(n);
    else
      run<false, false>(n);
  } catch (...) {
    sync_x(); // x_ is the positions reached, also after an error in the middle of a step
    throw;
  }
}

double Simulation::critical_dt() const {
  const std::int64_t n = static_cast<std::int64_t>(r_.size());
  const bool fr = tan_phi_ > 0.0;
  double best = std::numeric_limits<double>::infinity();
#pragma omp parallel for schedule(static) num_threads(nt_) reduction(min : best)
  for (std::int64_t i = 0; i < n; ++i) {
    Vec3 ktr = Vec3::Zero(), krot = Vec3::Zero();
    bool any = false;
    auto add_pair = [&](std::int32_t c, bool side_b) {
      if (pairs_.rec[std::size_t(c)].fn <= 0.0)
        return;
      const double arm = fr ? lever(c, side_b) : 0.0;
      any = true;
      const std::int32_t a = pairs_.a[c], b = pairs_.b[c];
      const Vec3 nn = (x_[b] - x_[a]).normalized().cwiseAbs2();
      const double kn = series_stiffness(kn_[a], kn_[b]);
      // translational dof k: K_n n_k^2 (+ K_t (1 - n_k^2) with friction)
      ktr += kn * nn;
      if (fr) {
        const double kt = series_stiffness(kt_[a], kt_[b]);
        ktr += kt * (Vec3::Ones() - nn);
        krot += kt * arm * arm * (Vec3::Ones() - nn); // rotational: K_t l^2 (1 - n_k^2)
      }
    };
    for (std::int32_t c = own_start_[i]; c < own_start_[i + 1]; ++c)
      add_pair(c, false);
    for (std::int32_t q = in_start_[i]; q < in_start_[i + 1]; ++q)
      add_pair(in_list_[q], true);
    for (std::int32_t e = wstart_[i]; e < wstart_[i + 1]; ++e)
      if (wfn_[e] > 0.0) {
        any = true;
        ktr[ww_[e] / 2] += wall_stiffness(kn_[i]);
      }
    double d = std::numeric_limits<double>::infinity();
    if (!any) {
      d = p_wave_time(m_[i], kn_[i]); // P-wave estimate for a particle without contact
    } else {
      for (int k = 0; k < 3; ++k) {
        if (ktr[k] > 0.0)
          d = std::min(d, std::sqrt(m_[i] / ktr[k]));
        if (fr && krot[k] > 0.0)
          d = std::min(d, std::sqrt(1.0 / (inv_i_[i] * krot[k])));
      }
    }
    best = std::min(best, d);
  }
  return best;
}

void Simulation::update_dt() {
  sync_x(); // critical_dt reads x_
  bool any = false;
  for (const PairRec& q : pairs_.rec)
    if (q.fn > 0.0) {
      any = true;
      break;
    }
  if (!any)
    for (double fn : wfn_)
      if (fn > 0.0) {
        any = true;
        break;
      }
  const double dc = critical_dt();
  dt_ = std::isfinite(dc) ? mat_.dt_safety * dc : 0.0;
  dt_rule_ = any ? DtRule::contacts : DtRule::pwave;
  if (!(dt_ > 1e-12))
    throw NumericalError("dem: time step " + std::to_string(dt_) +
                         " s is below 1e-12 s (radii/stiffness out of range)");
}

// ---------------------------------------------------------------------------
// health
void Simulation::fail_particle(std::size_t i, const std::string& what) const {
  std::ostringstream o;
  o.precision(6);
  o << "dem: step " << step_ << ": particle id " << id_[i] << " (index " << i << ", at "
    << x_[i].transpose() << ", radius " << r_[i] << "): " << what;
  throw NumericalError(o.str());
}

Simulation::Overlap Simulation::worst_overlap(const std::vector<std::uint8_t>* moved) const {
  Overlap w;
  for (std::size_t c = 0; c < pairs_.size(); ++c) {
    const std::int32_t a = pairs_.a[c], b = pairs_.b[c];
    if (moved && ((*moved)[std::size_t(a)] || (*moved)[std::size_t(b)]))
      continue;
    const double rel = (r_[a] + r_[b] - (x_[b] - x_[a]).norm()) / std::min(r_[a], r_[b]);
    if (rel > w.rel) {
      w.rel = rel;
      w.particle = r_[a] <= r_[b] ? a : b; // the smaller one
      w.other = r_[a] <= r_[b] ? b : a;
      w.wall = -1;
    }
  }
  for (std::size_t e = 0; e < wp_.size(); ++e) {
    const std::int32_t i = wp_[e];
    if (moved && (*moved)[std::size_t(i)])
      continue;
    const int wl = ww_[e];
    const double delta = wall_overlap(x_[i], r_[i], box_, wl);
    if (delta / r_[i] > w.rel) {
      w.rel = delta / r_[i];
      w.particle = i;
      w.wall = wl;
    }
  }
  return w;
}

double Simulation::max_relative_overlap() const {
  return worst_overlap().rel;
}

void Simulation::check_health_forces(const std::vector<std::uint8_t>* moved) const {
  const Overlap w = worst_overlap(moved);
  if (w.rel <= opt_.max_overlap)
    return;
  if (w.wall >= 0)
    fail_particle(w.particle, "overlap " + std::to_string(w.rel) + " of its radius with wall " +
                                  std::to_string(w.wall));
  fail_particle(w.particle, "overlap " + std::to_string(w.rel) +
                                " of the smaller radius with particle id " +
                                std::to_string(id_[w.other]));
}

// ---------------------------------------------------------------------------
// controls and indicators
void Simulation::set_friction(double deg) {
  if (!(deg >= 0.0 && deg < 90.0))
    throw UsageError("dem: friction angle must be in [0, 90) deg");
  friction_deg_ = deg;
  tan_phi_ = std::tan(deg * std::numbers::pi / 180.0);
  for (PairRec& q : pairs_.rec) {
    const double fmax = q.fn * tan_phi_;
    const double f2 = q.ft.squaredNorm();
    if (!(fmax > 0.0))
      q.ft.setZero(); // friction 0 (or no normal force) clears the history: +0, not -0
    else if (f2 > fmax * fmax)
      q.ft *= fmax / std::sqrt(f2);
  }
  compute_forces_static();
}

void Simulation::set_damping(double zeta) {
  if (!(zeta >= 0.0 && zeta < 1.0))
    throw UsageError("dem: damping must be in [0, 1)");
  zeta_ = zeta;
}

void Simulation::set_strain_rate(int axis, double rate) {
  box_.control.at(axis) = AxisControl::strain;
  box_.strain_rate[axis] = rate;
  box_.servo_velocity[2 * axis] = box_.servo_velocity[2 * axis + 1] = 0.0;
}
void Simulation::set_stress_target(int axis, double sigma) {
  if (box_.control.at(axis) != AxisControl::stress) // a new servo starts without memory
    box_.servo_velocity[2 * axis] = box_.servo_velocity[2 * axis + 1] = 0.0;
  box_.control.at(axis) = AxisControl::stress;
  box_.stress_target[axis] = sigma;
}
void Simulation::fix_axis(int axis) {
  box_.control.at(axis) = AxisControl::fixed;
  box_.servo_velocity[2 * axis] = box_.servo_velocity[2 * axis + 1] = 0.0;
}

Vec3 Simulation::wall_stress() const {
  Vec3 f; // total normal force on the two walls of each axis
  for (int k = 0; k < 3; ++k)
    f[k] = wall_force_[2 * k] + wall_force_[2 * k + 1];
  return erodem::wall_stress(f, box_.size());
}

Vec3 Simulation::strain() const {
  return (box_.reference_size - box_.size()).cwiseQuotient(box_.reference_size);
}

double Simulation::unbalanced_ratio(int min_contacts) const {
  // METHODS 2.4: mean |resultant| over the particles with >= min_contacts touching contacts
  // (walls included) / mean contact force magnitude (particle and wall contacts)
  std::vector<std::int32_t> nc(f_.size(), 0);
  double sum_c = 0.0, sum_res = 0.0;
  std::size_t n_c = 0, n_p = 0;
  for (std::size_t c = 0; c < pairs_.size(); ++c)
    if (pairs_.rec[c].fn > 0.0) {
      sum_c +=
          (tan_phi_ > 0.0 ? last_force<true>(std::int32_t(c)) : last_force<false>(std::int32_t(c)))
              .norm();
      ++n_c;
      ++nc[pairs_.a[c]];
      ++nc[pairs_.b[c]];
    }
  for (std::size_t e = 0; e < wfn_.size(); ++e)
    if (wfn_[e] > 0.0) {
      sum_c += wfn_[e];
      ++n_c;
      ++nc[wp_[e]];
    }
  for (std::size_t i = 0; i < f_.size(); ++i)
    if (nc[i] >= min_contacts) {
      sum_res += f_[i].norm();
      ++n_p;
    }
  if (n_c == 0 || sum_c == 0.0 || n_p == 0)
    return 0.0;
  return (sum_res / double(n_p)) / (sum_c / double(n_c));
}

double Simulation::unbalanced_force_ratio() const {
  // over the mechanically active particles (>= 2 contacts): floating fines (no contact)
  // diluted the literal mean by the floating fraction (86-92 % of the particles of dense
  // fc 0.2-0.3 samples), and a rattler's single contact force is all resultant (10-20 % of
  // the sum); both change with fc and size (README "Equilibrium")
  return unbalanced_ratio(2);
}

double Simulation::unbalanced_force_ratio_all() const {
  return unbalanced_ratio(0);
}

double Simulation::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < r_.size(); ++i)
    e += 0.5 * m_[i] * v_[i].squaredNorm() + 0.5 / inv_i_[i] * w_[i].squaredNorm();
  return e;
}

double Simulation::kinetic_energy_synchronized() const {
  double e = 0.0;
  const bool fr = tan_phi_ > 0.0;
  for (std::size_t i = 0; i < r_.size(); ++i) {
    const Vec3 v = v_[i] + 0.5 * dt_ * inv_m_[i] * f_[i];
    const Vec3 w = fr ? Vec3(w_[i] + 0.5 * dt_ * inv_i_[i] * t_[i]) : w_[i];
    e += 0.5 * m_[i] * v.squaredNorm() + 0.5 / inv_i_[i] * w.squaredNorm();
  }
  return e;
}

double Simulation::elastic_energy() const {
  double e = 0.0;
  for (std::size_t c = 0; c < pairs_.size(); ++c) {
    const PairRec& q = pairs_.rec[c];
    if (q.fn <= 0.0)
      continue;
    const std::int32_t a = pairs_.a[c], b = pairs_.b[c];
    e += q.fn * q.fn / (2.0 * series_stiffness(kn_[a], kn_[b]));
    const double kt = series_stiffness(kt_[a], kt_[b]);
    if (kt > 0.0)
      e += q.ft.squaredNorm() / (2.0 * kt);
  }
  for (std::size_t e2 = 0; e2 < wp_.size(); ++e2)
    if (wfn_[e2] > 0.0)
      e += wfn_[e2] * wfn_[e2] / (2.0 * wall_stiffness(kn_[wp_[e2]]));
  return e;
}

std::size_t Simulation::contact_count() const {
  return static_cast<std::size_t>(std::count_if(pairs_.rec.begin(), pairs_.rec.end(),
                                                [](const PairRec& q) { return q.fn > 0.0; }));
}
std::size_t Simulation::wall_contact_count() const {
  return static_cast<std::size_t>(
      std::count_if(wfn_.begin(), wfn_.end(), [](double f) { return f > 0.0; }));
}

std::size_t Simulation::memory_bytes() const {
  std::size_t b = 0;
  auto add = [&](const auto& v) { b += v.capacity() * sizeof(v[0]); };
  add(id_), add(fraction_), add(r_), add(m_), add(inv_m_), add(inv_i_), add(kn_), add(kt_);
  add(x_), add(v_), add(w_), add(f_), add(t_);
  b += pairs_.bytes();
  add(own_start_), add(in_start_), add(in_list_), add(gorder_), add(gstart_), add(gentry_);
  add(glive_), add(gpos_), add(xr_);
  add(kn_pair_), add(kt_pair_), add(static_out_), add(r_pass_);
  add(wp_), add(ww_), add(wfn_), add(wstart_), add(x_build_), add(r_build_);
  return b;
}

State Simulation::state() const {
  State s;
  s.id = id_;
  s.radius = r_;
  s.pos = x_;
  s.vel = v_;
  s.angvel = w_;
  s.fraction = fraction_;
  s.box = box_;
  s.material = mat_;
  s.material.friction_deg = friction_deg_;
  s.material.damping = zeta_;
  for (std::size_t i = 0; i < r_.size(); ++i) {
    for (std::int32_t c = own_start_[i]; c < own_start_[i + 1]; ++c)
      if (pairs_.rec[c].fn > 0.0)
        s.contacts.push_back(Contact{pairs_.a[c], pairs_.b[c], pairs_.rec[c].fn, pairs_.rec[c].ft});
    for (std::int32_t e = wstart_[i]; e < wstart_[i + 1]; ++e)
      if (wfn_[e] > 0.0)
        s.contacts.push_back(Contact{std::int64_t(i), wall_code(ww_[e]), wfn_[e], Vec3::Zero()});
  }
  s.time = time_;
  s.step = step_;
  s.dt = dt_;
  s.original_solid_mass = original_solid_mass_;
  return s;
}

// ---------------------------------------------------------------------------
// particle set changes
void Simulation::remove_particles(std::vector<std::size_t> idx) {
  const Renumbering map = renumbering_after_removal(r_.size(), idx, "dem: remove_particles");
  // compute_forces_static below makes every force and lever arm anew; the old pairs' static
  // forces would not follow the removal
  r_pass_held_ = false;
  static_forces_ = false;
  static_out_ = std::vector<PairOut>();
  map.compact(id_);
  map.compact(fraction_);
  map.compact(r_);
  map.compact(x_);
  map.compact(v_);
  map.compact(w_);
  map.compact(f_);
  map.compact(t_);
  map.compact(x_build_);
  map.compact(r_build_);
  // keep the history of surviving pairs (the renumbering keeps the (a, b) order)
  std::vector<std::int64_t> keep;
  for (std::size_t c = 0; c < pairs_.size(); ++c)
    if (!map.removed(std::size_t(pairs_.a[c])) && !map.removed(std::size_t(pairs_.b[c])))
      keep.push_back(static_cast<std::int64_t>(c));
  pairs_ = pairs_.gathered(keep);
  for (std::size_t c = 0; c < pairs_.size(); ++c) {
    pairs_.a[c] = static_cast<std::int32_t>(map.new_index[std::size_t(pairs_.a[c])]);
    pairs_.b[c] = static_cast<std::int32_t>(map.new_index[std::size_t(pairs_.b[c])]);
  }
  update_particle_properties(false);
  sync_xr();
  rebuild(false);
  compute_forces_static();
  if (opt_.fixed_dt <= 0.0)
    update_dt();
}

void Simulation::set_radii(const std::vector<double>& r) {
  if (r.size() != r_.size())
    throw UsageError("dem: set_radii: wrong number of radii");
  for (double v : r)
    if (!(v > 0.0) || !std::isfinite(v))
      throw UsageError("dem: set_radii: radius must be > 0");
  if (!r_pass_held_) { // the records' lever arms stay those of the last pass's radii
    r_pass_ = r_;
    r_pass_held_ = true;
  }
  r_ = r;
  update_particle_properties();
  sync_xr();
  if (kernel_ != Kernel::scalar)
    update_pair_stiffness(); // k_n, k_t follow the radii
  dr_max_ = 0.0;
  for (std::size_t i = 0; i < r_.size(); ++i)
    dr_max_ = std::max(dr_max_, r_[i] - r_build_[i]);
  maybe_rebuild(max_displacement2());
}

} // namespace erodem::dem
