#include "porenet/geometry.hpp"
#include <Eigen/Dense>
#include <cmath>

namespace erodem::porenet {

std::array<double, 4> barycentric(const std::array<Vec3, 4>& v, const Vec3& p) {
  Mat3 m;
  m.col(0) = v[1] - v[0];
  m.col(1) = v[2] - v[0];
  m.col(2) = v[3] - v[0];
  const Vec3 l = m.partialPivLu().solve(p - v[0]);
  return {1.0 - l.sum(), l[0], l[1], l[2]};
}

double solid_angle(const Vec3& o, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 A = a - o, B = b - o, C = c - o;
  const double la = A.norm(), lb = B.norm(), lc = C.norm();
  const double num = std::abs(A.dot(B.cross(C)));
  const double den = la * lb * lc + A.dot(B) * lc + A.dot(C) * lb + B.dot(C) * la;
  return 2.0 * std::atan2(num, den);
}

namespace {
// The part of the triangle (F, x, y) inside the disk |p| <= a of its plane (F the disk's
// centre, x and y in the plane's coordinates about F), seen from the sphere centre o at
// height h above F (a^2 + h^2 = R^2): adds its signed area to area_in and the signed solid
// angle of (F, x, y) outside the disk to omega_out. The segment xy splits at the circle into
// pieces inside (triangles from F) and outside (circular sectors of the disk from F).
struct DiskCut {
  double a, h, R;
  double area_in = 0, omega_out = 0;

  // signed solid angle at o of the plane triangle (F, x, y) (Van Oosterom & Strackee with
  // o - F = (0, 0, h), divided through by h)
  double omega_tri(const Eigen::Vector2d& x, const Eigen::Vector2d& y) const {
    const double bx = std::sqrt(x.squaredNorm() + h * h), by = std::sqrt(y.squaredNorm() + h * h);
    const double num = x.x() * y.y() - x.y() * y.x();
    return 2.0 * std::atan2(num, bx * by + h * (bx + by) + x.dot(y) + h * h);
  }
  void inside(const Eigen::Vector2d& x, const Eigen::Vector2d& y) {
    area_in += 0.5 * (x.x() * y.y() - x.y() * y.x());
  }
  void outside(const Eigen::Vector2d& x, const Eigen::Vector2d& y) {
    // the disk's sector of angle phi: area phi a^2 / 2, solid angle phi (1 - h / R) (a
    // cone of half-angle acos(h / R)); the rest of (F, x, y) is outside the sphere
    const double phi = std::atan2(x.x() * y.y() - x.y() * y.x(), x.dot(y));
    area_in += 0.5 * phi * a * a;
    omega_out += omega_tri(x, y) - phi * (1.0 - h / R);
  }
  void edge(const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
    const Eigen::Vector2d d = q - p;
    const double A = d.squaredNorm(), B = p.dot(d), C = p.squaredNorm() - a * a;
    if (!(A > 0))
      return;
    const double disc = B * B - A * C;
    if (disc <= 0) {
      outside(p, q);
      return;
    }
    const double s = std::sqrt(disc);
    const double t1 = (-B - s) / A, t2 = (-B + s) / A; // |p + t d| = a
    if (t2 <= 0 || t1 >= 1) {
      outside(p, q);
      return;
    }
    const double u1 = std::max(t1, 0.0), u2 = std::min(t2, 1.0);
    const Eigen::Vector2d x1 = u1 > 0 ? Eigen::Vector2d(p + u1 * d) : p;
    const Eigen::Vector2d x2 = u2 < 1 ? Eigen::Vector2d(p + u2 * d) : q;
    if (u1 > 0)
      outside(p, x1);
    inside(x1, x2);
    if (u2 < 1)
      outside(x2, q);
  }
};

// METHODS 6.4: the part of the sphere (o, R) in the tetrahedron (o, a, b, c) when the sphere
// crosses the plane of abc (h < R): along each direction of the cone from o over abc the
// sphere reaches min(R, distance to the plane), so with D the disk the sphere cuts from the
// plane, V = (h / 3) A(abc n D) + (R^3 / 3) Omega(abc \ D), in closed form
// (n: the unit normal (b - a) x (c - a), s: the signed height (o - a).n, as sphere_in_tet has them)
double cut_volume(const Vec3& o, double R, const Vec3& a, const Vec3& b, const Vec3& c,
                  const Vec3& n, double s) {
  const Vec3 F = o - s * n; // the foot of o on the plane
  const Vec3 e1 = (b - a).normalized(), e2 = n.cross(e1);
  auto in_plane = [&](const Vec3& v) { return Eigen::Vector2d((v - F).dot(e1), (v - F).dot(e2)); };
  const Eigen::Vector2d P[3] = {in_plane(a), in_plane(b), in_plane(c)}; // counter-clockwise
  DiskCut dc{std::sqrt(std::max(0.0, R * R - s * s)), std::abs(s), R};
  for (int i = 0; i < 3; ++i)
    dc.edge(P[i], P[(i + 1) % 3]);
  // (a, b, c) runs counter-clockwise about n, so both sums are >= 0 up to rounding
  return std::max(0.0, dc.h * dc.area_in / 3.0) + std::max(0.0, dc.omega_out) * R * R * R / 3.0;
}

// Chooses among the roots of a R^2 + 2 b R + c0 = 0 (centre x = u + R v).
template <int D, class InsideFn>
TangentBall pick_root(double a, double b, double c0, const Eigen::Matrix<double, D, 1>& u,
                      const Eigen::Matrix<double, D, 1>& v, double scale, InsideFn inside,
                      const Vec3& origin, const std::array<Vec3, D>& basis) {
  TangentBall out;
  double roots[2];
  int n = 0;
  if (std::abs(a) < 1e-12) {
    if (std::abs(b) > 0)
      roots[n++] = -c0 / (2.0 * b);
  } else {
    const double disc = b * b - a * c0;
    if (disc < 0) {
      if (disc > -1e-12 * scale * scale) {
        roots[n++] = -b / a;
      }
    } else {
      const double s = std::sqrt(disc);
      // numerically stable pair of roots
      const double q = -(b + std::copysign(s, b));
      roots[n++] = q / a;
      if (q != 0)
        roots[n++] = c0 / q;
    }
  }
  bool have = false;
  for (int k = 0; k < n; ++k) {
    const double R = roots[k];
    if (!(R > 0) || !std::isfinite(R))
      continue;
    const Eigen::Matrix<double, D, 1> y = u + R * v;
    Vec3 x = origin;
    for (int d = 0; d < D; ++d)
      x += y[d] * basis[d];
    const bool in = inside(x);
    const bool better = !have || (in && !out.inside) || (in == out.inside && R < out.ball.r);
    if (better) {
      out.ball = Ball{x, R};
      out.inside = in;
      out.found = true;
      have = true;
    }
  }
  return out;
}
} // namespace

TangentBall tangent_ball_4(const std::array<Vec3, 4>& c, const std::array<double, 4>& r) {
  // METHODS 6.2: |x - c_i|^2 = (R + r_i)^2; relative to c_0 (y = x - c_0):
  // 2 (c_i - c_0).y + 2 (r_i - r_0) R = |c_i - c_0|^2 - r_i^2 + r_0^2, i = 1..3.
  Mat3 A;
  Vec3 bb, dd;
  double scale = 0;
  for (int i = 1; i < 4; ++i) {
    const Vec3 e = c[i] - c[0];
    A.row(i - 1) = 2.0 * e.transpose();
    bb[i - 1] = e.squaredNorm() - r[i] * r[i] + r[0] * r[0];
    dd[i - 1] = -2.0 * (r[i] - r[0]);
    scale = std::max(scale, e.norm());
  }
  TangentBall none;
  const Eigen::FullPivLU<Mat3> lu(A);
  if (!lu.isInvertible())
    return none;
  const Vec3 u = lu.solve(bb), v = lu.solve(dd);
  // |y|^2 = (R + r_0)^2  ->  (v.v - 1) R^2 + 2 (u.v - r_0) R + (u.u - r_0^2) = 0
  const double qa = v.squaredNorm() - 1.0, qb = u.dot(v) - r[0], qc = u.squaredNorm() - r[0] * r[0];
  auto inside = [&](const Vec3& x) {
    const auto l = barycentric(c, x);
    return l[0] >= -1e-9 && l[1] >= -1e-9 && l[2] >= -1e-9 && l[3] >= -1e-9;
  };
  const std::array<Vec3, 3> basis{Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  return pick_root<3>(qa, qb, qc, u, v, scale, inside, c[0], basis);
}

TangentBall tangent_disk_3(const std::array<Vec3, 3>& c, const std::array<double, 3>& r) {
  // METHODS 6.4: the planar Apollonius problem in the plane of the three centres,
  // coordinates (s, t) along an orthonormal basis (e1, e2) of the plane from c_0.
  const Vec3 e1 = (c[1] - c[0]).normalized();
  Vec3 n = (c[1] - c[0]).cross(c[2] - c[0]);
  TangentBall none;
  if (n.norm() <= 0)
    return none;
  n.normalize();
  const Vec3 e2 = n.cross(e1);
  Eigen::Matrix2d A;
  Eigen::Vector2d bb, dd;
  double scale = 0;
  for (int i = 1; i < 3; ++i) {
    const Vec3 e = c[i] - c[0];
    A(i - 1, 0) = 2.0 * e.dot(e1);
    A(i - 1, 1) = 2.0 * e.dot(e2);
    bb[i - 1] = e.squaredNorm() - r[i] * r[i] + r[0] * r[0];
    dd[i - 1] = -2.0 * (r[i] - r[0]);
    scale = std::max(scale, e.norm());
  }
  const Eigen::FullPivLU<Eigen::Matrix2d> lu(A);
  if (!lu.isInvertible())
    return none;
  const Eigen::Vector2d u = lu.solve(bb), v = lu.solve(dd);
  const double qa = v.squaredNorm() - 1.0, qb = u.dot(v) - r[0], qc = u.squaredNorm() - r[0] * r[0];
  // barycentric test in the plane
  auto inside = [&](const Vec3& x) {
    const double area2 = (c[1] - c[0]).cross(c[2] - c[0]).dot(n);
    const double l0 = (c[1] - x).cross(c[2] - x).dot(n) / area2;
    const double l1 = (c[2] - x).cross(c[0] - x).dot(n) / area2;
    const double l2 = 1.0 - l0 - l1;
    return l0 >= -1e-9 && l1 >= -1e-9 && l2 >= -1e-9;
  };
  const std::array<Vec3, 2> basis{e1, e2};
  return pick_root<2>(qa, qb, qc, u, v, scale, inside, c[0], basis);
}

double sphere_in_tet(const Vec3& o, double R, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a).normalized();
  const double s = (o - a).dot(n), h = std::abs(s);
  if (h >= R)
    return solid_angle(o, a, b, c) * R * R * R / 3.0; // Omega R^3 / 3
  if (std::max({(a - o).norm(), (b - o).norm(), (c - o).norm()}) <= R)
    return h * 0.5 * (b - a).cross(c - a).norm() / 3.0; // the whole tetrahedron
  return cut_volume(o, R, a, b, c, n, s);
}

double face_void_area(const std::array<Vec3, 3>& c, const std::array<double, 3>& r) {
  const double area = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).norm();
  double sectors = 0;
  for (int i = 0; i < 3; ++i) {
    const Vec3 a = c[(i + 1) % 3] - c[i], b = c[(i + 2) % 3] - c[i];
    const double theta = std::atan2(a.cross(b).norm(), a.dot(b));
    sectors += 0.5 * theta * r[i] * r[i];
  }
  return std::max(0.0, area - sectors);
}

} // namespace erodem::porenet
