#pragma once
// Portable seeded RNG (METHODS 1.1): GSL's mt19937 with our own transforms, so
// the same seed gives the same numbers on every platform and standard library. Every shuffle
// and every weighted (discrete) draw goes through `shuffle` and `discrete` here.
#include <cstdint>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <memory>
#include <span>
#include <type_traits>
#include <vector>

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

  /// Shuffles v in place: GSL's gsl_ran_shuffle, the Fisher-Yates shuffle from the back (for
  /// i = n-1 .. 1: swap v[i] with v[index(i + 1)]), one draw per position.
  template <class T> void shuffle(std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>, "gsl_ran_shuffle swaps bytes");
    if (v.size() > 1) // gsl_ran_shuffle's loop counts down from n - 1: not for n = 0
      gsl_ran_shuffle(r_.get(), v.data(), v.size(), sizeof(T));
  }

  /// Index k in [0, w.size()) drawn with probability w[k] / sum(w) (weights >= 0, at least
  /// one): u = uniform() * sum(w) (summed in index order), then the first k at which u minus
  /// w[0..k] falls below 0; the last index when round-off leaves none. One uniform() per
  /// draw. (Not gsl_ran_discrete: its alias table draws other numbers from the same seed.)
  std::size_t discrete(std::span<const double> w) {
    double total = 0;
    for (double x : w)
      total += x;
    double u = uniform() * total;
    for (std::size_t k = 0; k < w.size(); ++k) {
      u -= w[k];
      if (u < 0)
        return k;
    }
    return w.size() - 1;
  }

private:
  std::unique_ptr<gsl_rng, void (*)(gsl_rng*)> r_;
};

} // namespace erodem
