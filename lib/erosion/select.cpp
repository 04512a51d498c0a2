#include "erosion/select.hpp"
#include "core/error.hpp"
#include "core/removal.hpp"
#include "core/sphere.hpp"
#include "measure/skeleton.hpp"
#include "measure/stress.hpp"
#include <algorithm>
#include <numeric>

namespace erodem::erosion {

const char* criterion_name(Criterion c) {
  switch (c) {
  case Criterion::random:
    return "random";
  case Criterion::forcechain:
    return "forcechain";
  case Criterion::moment:
    return "moment";
  }
  return "?";
}

double particle_mass(const State& s, std::size_t i) {
  const double r = s.radius[i];
  return sphere_mass(r, s.material.density);
}

double fine_mass(const State& s) {
  double m = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.fraction[i] == fine)
      m += particle_mass(s, i);
  return m;
}

void remove_particles(State& s, const std::vector<std::size_t>& indices) {
  const Renumbering r = renumbering_after_removal(s.size(), indices);
  r.compact(s.id);
  r.compact(s.radius);
  r.compact(s.pos);
  r.compact(s.vel);
  r.compact(s.angvel);
  r.compact(s.fraction);
  std::vector<Contact> kept;
  kept.reserve(s.contacts.size());
  for (Contact c : s.contacts) {
    if (r.removed(std::size_t(c.a)) || (c.b >= 0 && r.removed(std::size_t(c.b))))
      continue;
    c.a = r.new_index[std::size_t(c.a)];
    if (c.b >= 0)
      c.b = r.new_index[std::size_t(c.b)];
    kept.push_back(c);
  }
  s.contacts.swap(kept);
}

Selection take_until(const State& s, const std::vector<std::size_t>& ordered, double target) {
  Selection sel;
  for (std::size_t i : ordered) {
    if (sel.mass >= target)
      break;
    sel.indices.push_back(i);
    sel.mass += particle_mass(s, i);
  }
  return sel;
}

namespace {
std::vector<std::size_t> fines_of(const State& s) {
  // by ascending id: a seeded draw over them then depends on the particles, not on their
  // storage order (compact writes Morton order; in a state of before, ids ascend with it)
  std::vector<std::size_t> f;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.fraction[i] == fine)
      f.push_back(i);
  std::stable_sort(f.begin(), f.end(), [&](auto a, auto b) { return s.id[a] < s.id[b]; });
  return f;
}
} // namespace

Selection select_random(const State& s, double target, Rng& rng) {
  auto f = fines_of(s);
  rng.shuffle(f);
  return take_until(s, f, target);
}

Selection select_forcechain(const State& s, double target, Rng& rng) {
  const measure::SkeletonClass k = measure::classify_skeleton(s);
  std::vector<std::size_t> loose, skel;
  for (std::size_t i : fines_of(s))
    (k.in_skeleton[i] ? skel : loose).push_back(i);
  // random order first, then a stable sort by the key: ties stay in the random order
  rng.shuffle(loose);
  rng.shuffle(skel);
  std::stable_sort(loose.begin(), loose.end(),
                   [&](auto a, auto b) { return k.n_contacts[a] < k.n_contacts[b]; });
  std::stable_sort(skel.begin(), skel.end(),
                   [&](auto a, auto b) { return k.n_strong[a] < k.n_strong[b]; });
  std::vector<std::size_t> order = loose;
  order.insert(order.end(), skel.begin(), skel.end());
  Selection sel = take_until(s, order, target);
  for (std::size_t i : sel.indices) {
    if (k.in_skeleton[i])
      sel.mass_from_skeleton += particle_mass(s, i);
    if (k.n_contacts[i] == 0)
      ++sel.n_floating;
  }
  return sel;
}

Selection select_moment(const State& s, double target) {
  const measure::InternalMoments im = measure::internal_moments(s);
  auto f = fines_of(s);
  std::stable_sort(f.begin(), f.end(), [&](auto a, auto b) {
    return im.m[a] != im.m[b] ? im.m[a] < im.m[b] : s.id[a] < s.id[b];
  });
  return take_until(s, f, target);
}

Selection select(Criterion c, const State& s, double target, Rng& rng) {
  switch (c) {
  case Criterion::random:
    return select_random(s, target, rng);
  case Criterion::forcechain:
    return select_forcechain(s, target, rng);
  case Criterion::moment:
    return select_moment(s, target);
  }
  throw Error(Exit::internal, "unknown criterion");
}

} // namespace erodem::erosion
