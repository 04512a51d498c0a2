#pragma once
// Fabric tensors per contact category and anisotropy indices (METHODS 4).
#include "core/state.hpp"
#include "measure/contact_geometry.hpp"
#include <array>

namespace erodem::measure {

/// Fabric of one set of contacts: H_ij = sum_k l^k n_i^k n_j^k (METHODS 4).
struct FabricPart {
  Mat3 H = Mat3::Zero();         ///< fabric tensor (m)
  Vec3 principal = Vec3::Zero(); ///< principal values H_1 >= H_2 >= H_3 (m)
  std::int64_t n_contacts = 0;
  /// its own anisotropy (H_1^X - H_3^X) / tr(H^X) (NaN when tr = 0)
  double anisotropy_own = 0.0;
  /// contribution to the total anisotropy (H_1^X - H_3^X) / tr(H) (NaN when tr(H) = 0)
  double anisotropy_contribution = 0.0;
};

/// The split H = H^CC + H^CF + H^FF over the particle-particle contacts; wall
/// contacts are not part of the contact network's fabric. For `total`,
/// anisotropy_own = anisotropy_contribution = H_d = (H_1 - H_3)/tr(H).
struct Fabric {
  FabricPart cc, cf, ff, total;
  double H_d() const { return total.anisotropy_own; }
};

/// Principal values of a symmetric 3x3 matrix, descending (Eigen SelfAdjointEigenSolver).
Vec3 principal_values(const Mat3& m);

Fabric fabric(const ContactGeometry& g);
inline Fabric fabric(const State& s) {
  return fabric(contact_geometry(s));
}

} // namespace erodem::measure
