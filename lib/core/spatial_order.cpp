#include "core/spatial_order.hpp"
#include "core/error.hpp"
#include <algorithm>
#include <cstdint>
#include <tuple>

namespace erodem {

void spatial_order(State& s, bool renumber_ids) {
  const std::size_t n = s.size();
  if (n < 2)
    return;
  const Vec3 lo = s.box.lo, ext = s.box.size();
  auto spread = [](std::uint64_t v) { // 21 bits -> every third bit
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t c[3];
    for (int k = 0; k < 3; ++k) {
      const double t = ext[k] > 0 ? (s.pos[i][k] - lo[k]) / ext[k] : 0.0;
      // t in [0, 1] (a NaN to 0: no undefined conversion)
      c[k] = t > 0.0 ? static_cast<std::uint64_t>((t < 1.0 ? t : 1.0) * 2097151.0) : 0;
    }
    key[i] = spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2;
  }
  std::vector<std::size_t> perm(n);
  for (std::size_t i = 0; i < n; ++i)
    perm[i] = i;
  std::stable_sort(perm.begin(), perm.end(),
                   [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
  std::vector<std::int64_t> at(n); // new index of old particle i
  for (std::size_t j = 0; j < n; ++j)
    at[perm[j]] = static_cast<std::int64_t>(j);
  State o = s;
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = perm[j];
    o.id[j] = renumber_ids ? static_cast<std::int64_t>(j) : s.id[i];
    o.radius[j] = s.radius[i];
    o.pos[j] = s.pos[i];
    o.vel[j] = s.vel[i];
    o.angvel[j] = s.angvel[i];
    o.fraction[j] = s.fraction[i];
  }
  // contacts: (particle, 0 pair / 1 wall, partner or present rank) orders them as the DEM
  // lists them (Simulation::state)
  std::vector<std::tuple<std::int64_t, int, std::int64_t, std::size_t>> order;
  order.reserve(s.contacts.size());
  o.contacts.clear();
  for (std::size_t q = 0; q < s.contacts.size(); ++q) {
    Contact c = s.contacts[q];
    if (c.a < 0 || c.a >= std::int64_t(n) || c.b >= std::int64_t(n))
      throw InputError("spatial_order: a contact refers to a missing particle");
    c.a = at[std::size_t(c.a)];
    if (c.b >= 0) {
      c.b = at[std::size_t(c.b)];
      if (c.b < c.a) {
        std::swap(c.a, c.b);
        c.ft = -c.ft;
      }
    }
    order.emplace_back(c.a, c.b >= 0 ? 0 : 1, c.b >= 0 ? c.b : std::int64_t(q), q);
    o.contacts.push_back(c);
  }
  std::sort(order.begin(), order.end());
  std::vector<Contact> sorted;
  sorted.reserve(order.size());
  for (const auto& t : order)
    sorted.push_back(o.contacts[std::get<3>(t)]);
  o.contacts = std::move(sorted);
  s = std::move(o);
}

} // namespace erodem
