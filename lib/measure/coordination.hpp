#pragma once
// Coordination numbers per contact category (METHODS 4).
#include "core/state.hpp"
#include <cstdint>

namespace erodem::measure {

/// Contact counts and coordination numbers (METHODS 4). Only particle-particle
/// contacts enter the coordination numbers; wall contacts are counted apart.
/// NaN where the divisor is 0 (no coarse / no fine / no particle).
struct Coordination {
  std::int64_t N = 0, N_C = 0, N_F = 0;      ///< particles: all, coarse, fine
  std::int64_t n_CC = 0, n_CF = 0, n_FF = 0; ///< particle-particle contacts
  std::int64_t n_wall = 0;                   ///< particle-wall contacts
  double N_C_CC = 0.0;                       ///< 2 n_CC / N_C
  double N_C_CF_study = 0.0;                 ///< the study's formula 2 n_CF / N_C
  double N_C_CF = 0.0; ///< n_CF / N_C: C-F contacts per coarse particle (each counted once)
  double N_F_FC = 0.0; ///< n_CF / N_F: C-F contacts per fine particle
  double N_F_FF = 0.0; ///< 2 n_FF / N_F
  double Z = 0.0;      ///< plain mean coordination 2 (n_CC + n_CF + n_FF) / N
  /// "mechanical" coordination: mean particle-contact count over the particles
  /// with >= 2 particle contacts (rattlers with 0 or 1 ignored; Thornton's
  /// (2C - N_1)/(N - N_0 - N_1)).
  double Z_mech = 0.0;
  std::int64_t n_rattlers = 0; ///< particles with < 2 particle contacts
};

Coordination coordination(const State& s);

} // namespace erodem::measure
