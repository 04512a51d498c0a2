#include "porenet/flow.hpp"
#include "core/error.hpp"
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>

namespace erodem::porenet {

ConductanceLaw parse_conductance_law(const std::string& s) {
  if (s == "poiseuille")
    return ConductanceLaw::poiseuille;
  if (s == "series")
    return ConductanceLaw::series;
  throw UsageError("conductance law '" + s + "': expected poiseuille or series");
}

std::string to_string(ConductanceLaw l) {
  return l == ConductanceLaw::series ? "series" : "poiseuille";
}

FlowBoundary parse_flow_boundary(const std::string& s) {
  if (s == "band")
    return FlowBoundary::band;
  if (s == "hull")
    return FlowBoundary::hull;
  throw UsageError("flow boundary '" + s + "': expected band or hull");
}

std::string to_string(FlowBoundary b) {
  return b == FlowBoundary::band ? "band" : "hull";
}

double conduit_length(const PoreGraph& g, const Constriction& c) {
  const Pore& a = g.pores[std::size_t(c.pore_a)];
  if (c.pore_b >= 0) {
    const Pore& b = g.pores[std::size_t(c.pore_b)];
    return std::max((a.centre - b.centre).norm(), a.radius + b.radius);
  }
  return std::max((a.centre - c.centre).norm(), a.radius);
}

ConduitSegments conduit_segments(const PoreGraph& g, const Constriction& c) {
  const double total = conduit_length(g, c);
  ConduitSegments s;
  s.pore_a = g.pores[std::size_t(c.pore_a)].radius;
  s.pore_b = c.pore_b >= 0 ? g.pores[std::size_t(c.pore_b)].radius : 0.0;
  s.throat = std::max(total - s.pore_a - s.pore_b, 1e-3 * total);
  return s;
}

double conductance(const PoreGraph& g, const Constriction& c, ConductanceLaw law, double mu) {
  const double r = c.radius;
  if (!(r > 0.0))
    return 0.0;
  const double k8 = std::numbers::pi / (8.0 * mu); // a tube: g = pi r^4 / (8 mu l)
  if (law == ConductanceLaw::poiseuille) {
    const double len = conduit_length(g, c);
    return len > 0.0 ? k8 * r * r * r * r / len : 0.0;
  }
  const ConduitSegments s = conduit_segments(g, c);
  auto resist = [](double l, double rr) { return l > 0.0 ? l / (rr * rr * rr * rr) : 0.0; };
  const double ra = g.pores[std::size_t(c.pore_a)].radius;
  const double rb = c.pore_b >= 0 ? g.pores[std::size_t(c.pore_b)].radius : r;
  // a pore narrower than its constriction (merged pores, rounding) conducts as the throat
  const double sum =
      resist(s.pore_a, std::max(ra, r)) + resist(s.throat, r) + resist(s.pore_b, std::max(rb, r));
  return sum > 0.0 ? k8 / sum : 0.0;
}

FlowDomain flow_domain(const PoreGraph& g, const Vec3& box_lo, const Vec3& box_hi) {
  double sum[6] = {}, cnt[6] = {};
  for (const Constriction& c : g.constrictions)
    if (c.pore_b < 0) {
      const int w = wall_of_code(c.pore_b);
      if (w >= 0 && w < 6) {
        sum[w] += c.centre[w / 2];
        cnt[w] += 1;
      }
    }
  FlowDomain d;
  for (int k = 0; k < 3; ++k) {
    d.lo[k] = cnt[2 * k] > 0 ? sum[2 * k] / cnt[2 * k] : box_lo[k];
    d.hi[k] = cnt[2 * k + 1] > 0 ? sum[2 * k + 1] / cnt[2 * k + 1] : box_hi[k];
  }
  return d;
}

FlowResult solve_flow(const PoreGraph& g, const Vec3& box_lo, const Vec3& box_hi,
                      const FlowOptions& opt, const std::vector<std::uint8_t>& closed) {
  if (opt.axis < 0 || opt.axis > 2)
    throw UsageError("flow: the axis must be 0, 1 or 2");
  if (!(opt.viscosity > 0.0) || !(opt.p_inlet != opt.p_outlet))
    throw UsageError("flow: the viscosity must be > 0 and the two wall pressures differ");
  const bool banded = opt.boundary == FlowBoundary::band;
  if (banded && !(opt.band > 0.0 && std::isfinite(opt.band)))
    throw UsageError("flow: the end band must be a width > 0");
  const auto& pores = g.pores;
  const auto& cons = g.constrictions;
  const std::size_t np = pores.size(), nc = cons.size();
  const int w_in = 2 * opt.axis, w_out = 2 * opt.axis + 1;
  FlowResult res;
  res.conductance.assign(nc, 0.0);
  res.flux.assign(nc, 0.0);
  res.pressure.assign(np, std::numeric_limits<double>::quiet_NaN());
  // conductances; which pores reach a fixed-pressure wall (connected components)
  // the open pore-to-pore links as one compressed adjacency (offsets, neighbours)
  std::vector<std::size_t> adj_off(np + 1, 0), adj;
  std::vector<char> fixed_link(np, 0);
  // FlowBoundary::band: the pores of each end band have the pressure of the linear field
  // between the walls; they are the fixed nodes
  const double wlo = box_lo[opt.axis], whi = box_hi[opt.axis], wlen = whi - wlo;
  std::vector<double> p_fixed;
  if (banded) {
    if (!(wlen > 2.0 * opt.band))
      throw UsageError("flow: the two end bands (" + std::to_string(opt.band) +
                       " m each) leave no interior between the walls");
    res.band_side.assign(np, 0);
    p_fixed.assign(np, 0.0);
    for (std::size_t i = 0; i < np; ++i) {
      const double x = pores[i].centre[opt.axis];
      // in a band: centred within `band` of the wall, or on the wall's hull face (the first
      // layer of a lattice, whose centres lie one grain diameter from the wall)
      const bool lo_face = pores[i].walls & (1u << w_in), hi_face = pores[i].walls & (1u << w_out);
      res.band_side[i] = x < wlo + opt.band || lo_face ? -1 : x > whi - opt.band || hi_face ? 1 : 0;
      p_fixed[i] =
          opt.p_inlet + std::clamp((x - wlo) / wlen, 0.0, 1.0) * (opt.p_outlet - opt.p_inlet);
    }
  }
  auto fixed = [&](std::size_t i) { return banded && res.band_side[i] != 0; };
  if (!closed.empty() && closed.size() != nc)
    throw UsageError("flow: one closed flag per constriction");
  for (std::size_t k = 0; k < nc; ++k) {
    const Constriction& c = cons[k];
    if (!closed.empty() && closed[k])
      continue; // plugged: no conductance
    if (c.pore_b >= 0) {
      res.conductance[k] = conductance(g, c, opt.law, opt.viscosity);
      if (res.conductance[k] > 0.0) { // a closed constriction connects nothing
        ++adj_off[std::size_t(c.pore_a) + 1];
        ++adj_off[std::size_t(c.pore_b) + 1];
      }
    } else {
      const int w = wall_of_code(c.pore_b);
      if (banded || (w != w_in && w != w_out))
        continue; // no flow through the side walls (through any wall with end bands)
      res.conductance[k] = conductance(g, c, opt.law, opt.viscosity);
      if (res.conductance[k] > 0.0)
        fixed_link[std::size_t(c.pore_a)] = 1;
    }
  }
  for (std::size_t i = 0; i < np; ++i)
    adj_off[i + 1] += adj_off[i];
  adj.resize(adj_off[np]);
  {
    std::vector<std::size_t> fill(adj_off.begin(), adj_off.end() - 1);
    for (std::size_t k = 0; k < nc; ++k) {
      const Constriction& c = cons[k];
      if (c.pore_b >= 0 && res.conductance[k] > 0.0) {
        adj[fill[std::size_t(c.pore_a)]++] = std::size_t(c.pore_b);
        adj[fill[std::size_t(c.pore_b)]++] = std::size_t(c.pore_a);
      }
    }
  }
  auto neighbours = [&](std::size_t u) {
    return std::span<const std::size_t>(adj.data() + adj_off[u], adj_off[u + 1] - adj_off[u]);
  };
  if (banded) {
    for (std::size_t i = 0; i < np; ++i)
      fixed_link[i] = fixed(i);
    // an open path from the lower band to the upper one, else k = 0 (clogged through): the
    // bands' linear field would drive circulations and CG noise through what is left
    std::vector<char> seen(np, 0);
    std::vector<std::size_t> todo;
    bool through = false;
    for (std::size_t i = 0; i < np; ++i)
      if (res.band_side[i] == -1) {
        seen[i] = 1;
        todo.push_back(i);
      }
    while (!todo.empty() && !through) {
      const std::size_t u = todo.back();
      todo.pop_back();
      for (std::size_t v : neighbours(u))
        if (!seen[v]) {
          seen[v] = 1;
          through = through || res.band_side[v] == 1;
          todo.push_back(v);
        }
    }
    if (!through)
      throw InputError("flow: no open path joins the inlet band to the outlet band of axis " +
                       std::to_string(opt.axis + 1) + " (k = 0)");
  }
  std::vector<char> live(np, 0);
  std::vector<std::size_t> stack;
  for (std::size_t i = 0; i < np; ++i)
    if (fixed_link[i] && !live[i]) {
      live[i] = 1;
      stack.push_back(i);
      while (!stack.empty()) {
        const std::size_t u = stack.back();
        stack.pop_back();
        for (std::size_t v : neighbours(u))
          if (!live[v]) {
            live[v] = 1;
            stack.push_back(v);
          }
      }
    }
  std::vector<std::int64_t> row(np, -1);
  std::size_t n = 0;
  for (std::size_t i = 0; i < np; ++i)
    if (fixed(i))
      res.pressure[i] = p_fixed[i];
    else if (live[i])
      row[i] = std::int64_t(n++);
    else
      ++res.isolated_pores;
  if (n == 0)
    throw InputError(banded ? "flow: no pore lies between the two end bands of the axis, or none "
                              "of them connects to a band"
                            : "flow: no pore connects to the inlet or outlet wall of the axis");
  // sum_j g_ij (p_i - p_j) + sum_walls g_iw (p_i - p_w) = 0 for every live pore
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(4 * adj.size() / 2 + np);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(Eigen::Index(n));
  for (std::size_t k = 0; k < nc; ++k) {
    const Constriction& c = cons[k];
    const double gk = res.conductance[k];
    if (gk <= 0.0)
      continue;
    const std::int64_t ra = row[std::size_t(c.pore_a)];
    if (banded) { // c.pore_b >= 0 (wall constrictions have no conductance here)
      const std::int64_t rb = row[std::size_t(c.pore_b)];
      if (ra >= 0)
        t.emplace_back(ra, ra, gk);
      if (rb >= 0)
        t.emplace_back(rb, rb, gk);
      if (ra >= 0 && rb >= 0) {
        t.emplace_back(ra, rb, -gk);
        t.emplace_back(rb, ra, -gk);
      } else if (ra >= 0 && fixed(std::size_t(c.pore_b))) {
        rhs[ra] += gk * p_fixed[std::size_t(c.pore_b)];
      } else if (rb >= 0 && fixed(std::size_t(c.pore_a))) {
        rhs[rb] += gk * p_fixed[std::size_t(c.pore_a)];
      }
      continue;
    }
    if (ra < 0)
      continue;
    if (c.pore_b >= 0) {
      const std::int64_t rb = row[std::size_t(c.pore_b)];
      t.emplace_back(ra, ra, gk);
      t.emplace_back(rb, rb, gk);
      t.emplace_back(ra, rb, -gk);
      t.emplace_back(rb, ra, -gk);
    } else {
      const double pw = wall_of_code(c.pore_b) == w_in ? opt.p_inlet : opt.p_outlet;
      t.emplace_back(ra, ra, gk);
      rhs[ra] += gk * pw;
    }
  }
  const Eigen::Index dim = static_cast<Eigen::Index>(n);
  Eigen::SparseMatrix<double> A(dim, dim);
  A.setFromTriplets(t.begin(), t.end());
  // Jacobi (diagonal) preconditioner: on a 20k-sphere network (30k pores, 1 thread) Eigen's
  // IncompleteCholesky took 133 iterations and 0.21 s, Jacobi 229 and 0.11 s for the same k
  // (pipeline/bench/flow_large.py)
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper,
                           Eigen::DiagonalPreconditioner<double>>
      cg;
  cg.setTolerance(opt.tolerance);
  cg.setMaxIterations(std::max<Eigen::Index>(1000, 10 * Eigen::Index(n)));
  // Eigen's thread count is global: set for this solve, restored after it
  struct Threads {
    int saved = Eigen::nbThreads();
    explicit Threads(int n) { Eigen::setNbThreads(n); }
    ~Threads() { Eigen::setNbThreads(saved); }
  } threads_of_solve(opt.threads);
  cg.compute(A);
  if (cg.info() != Eigen::Success)
    throw NumericalError("flow: the preconditioner failed (a pore without conductance?)");
  // start from the linear pressure field between the walls (exact on a uniform lattice)
  if (banded) {
    res.domain.lo = box_lo;
    res.domain.hi = box_hi;
  } else {
    res.domain = flow_domain(g, box_lo, box_hi);
  }
  const Vec3 lo = res.domain.lo, hi = res.domain.hi;
  const double len = hi[opt.axis] - lo[opt.axis];
  if (!(len > 0.0))
    throw InputError("flow: the inlet and outlet faces of the network do not enclose a length");
  Eigen::VectorXd x0(dim);
  for (std::size_t i = 0; i < np; ++i)
    if (row[i] >= 0) {
      const double s = std::clamp((pores[i].centre[opt.axis] - lo[opt.axis]) / len, 0.0, 1.0);
      x0[row[i]] = opt.p_inlet + s * (opt.p_outlet - opt.p_inlet);
    }
  const Eigen::VectorXd x = cg.solveWithGuess(rhs, x0);
  if (cg.info() != Eigen::Success)
    throw NumericalError("flow: the conjugate-gradient solve did not converge (residual " +
                         std::to_string(cg.error()) + ")");
  res.iterations = int(cg.iterations());
  for (std::size_t i = 0; i < np; ++i)
    if (row[i] >= 0)
      res.pressure[i] = x[row[i]];
  // fluxes (from pore_a to pore_b or to the wall) and the balance of every pore
  std::vector<double> net(np, 0.0);
  for (std::size_t k = 0; k < nc; ++k) {
    const Constriction& c = cons[k];
    const double gk = res.conductance[k];
    if (banded) {
      if (gk <= 0.0 || std::isnan(res.pressure[std::size_t(c.pore_a)]) ||
          std::isnan(res.pressure[std::size_t(c.pore_b)]))
        continue;
      const std::size_t a = std::size_t(c.pore_a), b = std::size_t(c.pore_b);
      res.flux[k] = gk * (res.pressure[a] - res.pressure[b]);
      net[a] += res.flux[k];
      net[b] -= res.flux[k];
      // out of the lower band, into the upper band (the flow of the interior)
      const int sa = res.band_side[a], sb = res.band_side[b];
      if (sa == -1 && sb != -1)
        res.inflow += res.flux[k];
      if (sb == -1 && sa != -1)
        res.inflow -= res.flux[k];
      if (sb == 1 && sa != 1)
        res.outflow += res.flux[k];
      if (sa == 1 && sb != 1)
        res.outflow -= res.flux[k];
      continue;
    }
    if (gk <= 0.0 || row[std::size_t(c.pore_a)] < 0)
      continue;
    const double pa = res.pressure[std::size_t(c.pore_a)];
    if (c.pore_b >= 0) {
      res.flux[k] = gk * (pa - res.pressure[std::size_t(c.pore_b)]);
      net[std::size_t(c.pore_a)] += res.flux[k];
      net[std::size_t(c.pore_b)] -= res.flux[k];
    } else {
      const bool in = wall_of_code(c.pore_b) == w_in;
      res.flux[k] = gk * (pa - (in ? opt.p_inlet : opt.p_outlet));
      net[std::size_t(c.pore_a)] += res.flux[k];
      (in ? res.inflow : res.outflow) += in ? -res.flux[k] : res.flux[k];
    }
  }
  for (std::size_t i = 0; i < np; ++i)
    if (row[i] >= 0)
      res.max_imbalance = std::max(res.max_imbalance, std::abs(net[i]));
  // with end bands k = mu Q L_i / (A dp_i) over the interior, whose pressure drop is the linear
  // field's dp_i = dp L_i / L: the same as mu Q L / (A dp) between the walls
  const double q = res.inflow;
  if (!(std::abs(q) > 0.0))
    throw InputError("flow: no open path joins the inlet face to the outlet face of axis " +
                     std::to_string(opt.axis + 1) + " (k = 0)");
  res.max_imbalance /= std::abs(q);
  // Darcy: Q = k A (p_in - p_out) / (mu L)
  const int a1 = (opt.axis + 1) % 3, a2 = (opt.axis + 2) % 3;
  const double area = (hi[a1] - lo[a1]) * (hi[a2] - lo[a2]);
  res.permeability = opt.viscosity * q * len / (area * (opt.p_inlet - opt.p_outlet));
  return res;
}

} // namespace erodem::porenet
