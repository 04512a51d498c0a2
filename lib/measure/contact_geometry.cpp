#include "measure/contact_geometry.hpp"
#include "core/error.hpp"
#include "core/walls.hpp"
#include <string>

namespace erodem::measure {

Vec3 wall_normal(int w) {
  Vec3 n = Vec3::Zero();
  n[w / 2] = (w % 2 == 0) ? -1.0 : 1.0;
  return n;
}

Category category_of(const State& s, const Contact& c) {
  if (c.b < 0)
    return Category::wall;
  const bool fa = s.fraction[c.a] == fine, fb = s.fraction[c.b] == fine;
  if (fa && fb)
    return Category::ff;
  if (fa || fb)
    return Category::cf;
  return Category::cc;
}

void check_contacts(const State& s) {
  const auto n = static_cast<std::int64_t>(s.size());
  for (std::size_t k = 0; k < s.contacts.size(); ++k) {
    const Contact& c = s.contacts[k];
    const std::string where = "contact " + std::to_string(k);
    if (c.a < 0 || c.a >= n)
      throw InputError(where + ": particle a out of range");
    if (c.b >= n || c.b < wall_code(n_walls - 1))
      throw InputError(where + ": partner b out of range");
    if (c.b == c.a)
      throw InputError(where + ": particle in contact with itself");
  }
}

ContactGeometry contact_geometry(const State& s) {
  check_contacts(s);
  const std::size_t nc = s.contacts.size();
  ContactGeometry g;
  g.normal.resize(nc);
  g.branch.resize(nc);
  g.point.resize(nc);
  g.force.resize(nc);
  g.category.resize(nc);
  for (std::size_t k = 0; k < nc; ++k) {
    const Contact& c = s.contacts[k];
    const Vec3& xa = s.pos[c.a];
    const double ra = s.radius[c.a];
    Vec3 n, l, x;
    if (c.b >= 0) {
      l = s.pos[c.b] - xa;
      const double d = l.norm();
      if (!(d > 0.0))
        throw InputError("contact " + std::to_string(k) + ": coincident particle centres");
      n = l / d;
      const double delta = ra + s.radius[c.b] - d;
      x = xa + (ra - 0.5 * delta) * n; // middle of the overlap
    } else {
      const int w = wall_of_code(c.b);
      const int axis = w / 2;
      n = wall_normal(w);
      x = xa;
      x[axis] = (w % 2 == 0) ? s.box.lo[axis] : s.box.hi[axis]; // on the inner face
      l = x - xa;
    }
    g.normal[k] = n;
    g.branch[k] = l;
    g.point[k] = x;
    g.force[k] = -c.fn * n + c.ft; // force on a (state.hpp)
    g.category[k] = category_of(s, c);
  }
  return g;
}

Vec3 wall_stress(const State& s) {
  check_contacts(s);
  Vec3 f = Vec3::Zero(); // total normal force on the two walls of each axis
  for (const Contact& c : s.contacts)
    if (c.b < 0)
      f[wall_of_code(c.b) / 2] += c.fn;
  return erodem::wall_stress(f, s.box.size());
}

} // namespace erodem::measure
