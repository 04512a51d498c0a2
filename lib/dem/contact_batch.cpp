#include "dem/contact_batch.hpp"

namespace erodem::dem {

const char* kernel_name(Kernel k) {
  switch (k) {
  case Kernel::automatic:
    return "automatic";
  case Kernel::scalar:
    return "scalar";
  case Kernel::avx2:
    return "avx2";
  case Kernel::avx512:
    return "avx512";
  }
  return "?";
}

Kernel resolve_kernel(Kernel requested) {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  static const bool has_avx512 = __builtin_cpu_supports("avx512f");
#else
  const bool has_avx2 = false, has_avx512 = false;
#endif
  switch (requested) {
  case Kernel::scalar:
    return Kernel::scalar;
  case Kernel::avx512:
    if (has_avx512)
      return Kernel::avx512;
    [[fallthrough]];
  case Kernel::automatic: // avx2: 8 lanes are not faster on the AMD EPYC (Zen 5) measured (README)
  case Kernel::avx2:
    return has_avx2 ? Kernel::avx2 : Kernel::scalar;
  }
  return Kernel::scalar;
}

double contact_batch(Kernel k, bool friction, const PairBatch& p, const std::int32_t* idx,
                     std::size_t m, double worst) {
  return k == Kernel::avx512 ? contact_batch_avx512(friction, p, idx, m, worst)
                             : contact_batch_avx2(friction, p, idx, m, worst);
}

} // namespace erodem::dem
