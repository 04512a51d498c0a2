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
// closest distance from o to the triangle (a, b, c)
double dist_to_triangle(const Vec3& o, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5 (closest point on triangle)
  const Vec3 ab = b - a, ac = c - a, ap = o - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0)
    return (o - a).norm();
  const Vec3 bp = o - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3)
    return (o - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0)
    return (o - (a + ab * (d1 / (d1 - d3)))).norm();
  const Vec3 cp = o - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6)
    return (o - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0)
    return (o - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (o - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double den = 1.0 / (va + vb + vc);
  return (o - (a + ab * (vb * den) + ac * (vc * den))).norm();
}

// (1/3) \int_{abc} min(h, h R^3/rho^3) dA on one sub-triangle
double cut_integral(const Vec3& o, double R, double h, const Vec3& a, const Vec3& b, const Vec3& c,
                    int depth) {
  const double ra = (a - o).norm(), rb = (b - o).norm(), rc = (c - o).norm();
  const double area = 0.5 * (b - a).cross(c - a).norm();
  if (std::max({ra, rb, rc}) <= R)
    return h * area / 3.0; // inside the sphere: cone volume
  if (dist_to_triangle(o, a, b, c) >= R)
    return solid_angle(o, a, b, c) * R * R * R / 3.0;
  if (depth == 0) {
    const double rho = ((a + b + c) / 3.0 - o).norm();
    return h * area / 3.0 * std::min(1.0, std::pow(R / rho, 3));
  }
  const Vec3 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
  return cut_integral(o, R, h, a, ab, ca, depth - 1) + cut_integral(o, R, h, ab, b, bc, depth - 1) +
         cut_integral(o, R, h, ca, bc, c, depth - 1) + cut_integral(o, R, h, ab, bc, ca, depth - 1);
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

double sphere_in_tet(const Vec3& o, double R, const Vec3& a, const Vec3& b, const Vec3& c,
                     int depth) {
  const Vec3 n = (b - a).cross(c - a).normalized();
  const double h = std::abs((o - a).dot(n));
  if (h >= R)
    return solid_angle(o, a, b, c) * R * R * R / 3.0; // Omega R^3 / 3
  return cut_integral(o, R, h, a, b, c, depth);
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
