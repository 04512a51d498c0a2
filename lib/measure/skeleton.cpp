#include "measure/skeleton.hpp"
#include "measure/contact_geometry.hpp"

namespace erodem::measure {

double mean_normal_force(const State& s) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const Contact& c : s.contacts)
    if (c.b >= 0) {
      sum += c.fn;
      ++n;
    }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

std::vector<std::uint8_t> strong_contacts(const State& s) {
  const double fm = mean_normal_force(s);
  std::vector<std::uint8_t> strong(s.contacts.size());
  for (std::size_t k = 0; k < s.contacts.size(); ++k)
    strong[k] = s.contacts[k].fn > fm;
  return strong;
}

SkeletonClass classify_skeleton(const State& s, const SkeletonOptions& opt) {
  check_contacts(s);
  const std::size_t n = s.size();
  SkeletonClass r;
  r.fn_mean = mean_normal_force(s);
  r.n_contacts.assign(n, 0);
  r.n_strong.assign(n, 0);
  for (const Contact& c : s.contacts) {
    if (c.b < 0 && !opt.count_wall_contacts)
      continue;
    const int strong = c.fn > r.fn_mean ? 1 : 0; // METHODS 4 (Radjai)
    r.n_contacts[c.a] += 1;
    r.n_strong[c.a] += strong;
    if (c.b >= 0) {
      r.n_contacts[c.b] += 1;
      r.n_strong[c.b] += strong;
    }
  }
  r.in_skeleton.resize(n);
  r.loose.resize(n);
  r.floating.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.in_skeleton[i] = r.n_strong[i] >= 2; // METHODS 4: at least 2 strong contacts
    r.loose[i] = !r.in_skeleton[i];
    r.floating[i] = r.n_contacts[i] == 0;
  }
  return r;
}

} // namespace erodem::measure
