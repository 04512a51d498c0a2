#include "measure/coordination.hpp"
#include "measure/contact_geometry.hpp"
#include <limits>
#include <vector>

namespace erodem::measure {

Coordination coordination(const State& s) {
  check_contacts(s);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Coordination r;
  r.N = static_cast<std::int64_t>(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    (s.fraction[i] == fine ? r.N_F : r.N_C) += 1;
  std::vector<std::int32_t> z(s.size(), 0);
  for (const Contact& c : s.contacts) {
    switch (category_of(s, c)) {
    case Category::cc:
      ++r.n_CC;
      break;
    case Category::cf:
      ++r.n_CF;
      break;
    case Category::ff:
      ++r.n_FF;
      break;
    case Category::wall:
      ++r.n_wall;
      continue;
    }
    ++z[c.a];
    ++z[c.b];
  }
  auto ratio = [nan](double num, std::int64_t den) { return den > 0 ? num / double(den) : nan; };
  // METHODS 4
  r.N_C_CC = ratio(2.0 * r.n_CC, r.N_C);
  r.N_C_CF_study = ratio(2.0 * r.n_CF, r.N_C);
  r.N_C_CF = ratio(double(r.n_CF), r.N_C);
  r.N_F_FC = ratio(double(r.n_CF), r.N_F);
  r.N_F_FF = ratio(2.0 * r.n_FF, r.N_F);
  const std::int64_t n_pp = r.n_CC + r.n_CF + r.n_FF;
  r.Z = ratio(2.0 * n_pp, r.N);
  std::int64_t sum = 0, count = 0;
  for (std::int32_t zi : z) {
    if (zi >= 2) {
      sum += zi;
      ++count;
    } else {
      ++r.n_rattlers;
    }
  }
  r.Z_mech = ratio(double(sum), count);
  return r;
}

} // namespace erodem::measure
