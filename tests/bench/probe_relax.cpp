// Diagnostic of a compaction that does not meet its equilibrium criterion (README "DEM
// decisions", Equilibrium): a state or checkpoint of `compact` run on under the servo (as in
// its servo phase) or with the six walls fixed, with a time step factor and a damping of
// choice, printing the unbalanced force ratio (Simulation::unbalanced_force_ratio), p and e
// every --every steps. Halving dt separates the integration's error from the dynamics; the
// damping shows whether the ratio measures a creep or a vibration. Not part of make test.
//   build/bench/probe_relax STATE [--walls servo|fixed] [--dt-factor 0.5] [--damping 0.7]
//                           [--steps 20000] [--every 2000] [--threads 1]
#include "dem/simulation.hpp"
#include "io/state_io.hpp"
#include "measure/stress.hpp"
#include "measure/void_ratio.hpp"
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <string>

using namespace erodem;

int main(int argc, char** argv) {
  CLI::App app{"run a compacted state or compact checkpoint on, printing the unbalanced force "
               "ratio, p and e"};
  std::string path, walls = "servo";
  double dt_factor = 1.0, damping = -1.0;
  long steps = 20000, every = 2000;
  int threads = 1;
  app.add_option("state", path, "state or checkpoint file (HDF5)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--walls", walls,
                 "servo: the state's wall controls (compact's servo phase); "
                 "fixed: all six walls held where they are")
      ->check(CLI::IsMember({"servo", "fixed"}))
      ->capture_default_str();
  app.add_option("--dt-factor", dt_factor,
                 "a fixed time step, this fraction of the rule's at the start (METHODS 2.2; 1: "
                 "the rule, updated as the run goes). The state's --servo-inertia and "
                 "--density-scaling are not applied: the defaults")
      ->check(CLI::Range(1e-3, 1.0))
      ->capture_default_str();
  app.add_option("--damping", damping, "Cundall local damping (default: the state's)")
      ->check(CLI::Range(0.0, 0.99));
  app.add_option("--steps", steps, "steps to run")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--every", every, "steps between lines")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--threads", threads, "threads (the bits do not depend on it)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  State s = io::read_state_file(path).state;
  if (damping >= 0.0)
    s.material.damping = damping;
  if (walls == "fixed") {
    s.box.control.fill(AxisControl::fixed);
    s.box.servo_velocity.fill(0.0);
  }
  dem::Options o;
  o.threads = threads;
  if (dt_factor != 1.0)
    o.fixed_dt = dem::Simulation(s, o).dt() * dt_factor;
  dem::Simulation sim(s, o);
  std::printf("%s: %zu particles, walls %s, dt %.4g s, damping %.2f\n", path.c_str(), s.size(),
              walls.c_str(), sim.dt(), s.material.damping);
  for (long k = 0;;) {
    std::printf("step %ld  time %.6f s  unbalanced %.4g  p %.3f kPa  e %.6f\n", k, sim.time(),
                sim.unbalanced_force_ratio(), measure::mean_stress(sim.wall_stress()) / 1e3,
                measure::void_ratios(sim.state()).e);
    std::fflush(stdout);
    if (k >= steps)
      break;
    const long d = std::min(every, steps - k);
    sim.step(d);
    k += d;
  }
}
