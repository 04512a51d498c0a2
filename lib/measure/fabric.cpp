#include "measure/fabric.hpp"
#include <Eigen/Eigenvalues>
#include <limits>

namespace erodem::measure {

Vec3 principal_values(const Mat3& m) {
  Eigen::SelfAdjointEigenSolver<Mat3> es(m, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues(); // ascending
  return Vec3(ev[2], ev[1], ev[0]);
}

Fabric fabric(const ContactGeometry& g) {
  Fabric f;
  FabricPart* part[3] = {&f.cc, &f.cf, &f.ff};
  for (std::size_t k = 0; k < g.size(); ++k) {
    const int c = static_cast<int>(g.category[k]);
    if (c >= 3)
      continue; // wall contacts are not in the fabric
    const Vec3& n = g.normal[k];
    // METHODS 4: H_ij = sum_k l^k n_i^k n_j^k, l = branch length
    part[c]->H.noalias() += g.branch[k].norm() * (n * n.transpose());
    part[c]->n_contacts += 1;
  }
  f.total.H = f.cc.H + f.cf.H + f.ff.H;
  f.total.n_contacts = f.cc.n_contacts + f.cf.n_contacts + f.ff.n_contacts;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double tr = f.total.H.trace();
  for (FabricPart* p : {&f.cc, &f.cf, &f.ff, &f.total}) {
    p->principal = principal_values(p->H);
    const double d = p->principal[0] - p->principal[2];
    const double own = p->H.trace();
    p->anisotropy_own = own > 0.0 ? d / own : nan;
    p->anisotropy_contribution = tr > 0.0 ? d / tr : nan;
  }
  return f;
}

} // namespace erodem::measure
