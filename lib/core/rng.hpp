#pragma once
// Portable seeded RNG (METHODS 1.1): GSL's mt19937 with our own transforms, so
// the same seed gives the same numbers on every platform and standard library.
#include <cstdint>
#include <gsl/gsl_rng.h>
#include <memory>

namespace erodem {

class Rng {
public:
  explicit Rng(std::uint64_t seed) : r_(gsl_rng_alloc(gsl_rng_mt19937), &gsl_rng_free) {
    gsl_rng_set(r_.get(), static_cast<unsigned long>(seed));
  }
  /// uniform in [0, 1)
  double uniform() { return gsl_rng_uniform(r_.get()); }
  /// uniform in [a, b)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// uniform integer in [0, n)
  std::uint64_t index(std::uint64_t n) { return gsl_rng_uniform_int(r_.get(), n); }
  gsl_rng* get() { return r_.get(); }

private:
  std::unique_ptr<gsl_rng, void (*)(gsl_rng*)> r_;
};

} // namespace erodem
