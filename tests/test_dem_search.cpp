// The phi_c search (Illinois regula falsi) on analytic monotone functions.
#include "dem/density_search.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace erodem::dem;

TEST_CASE("phi_c search converges on a monotone e(phi) and detects unreachable targets", "[dem]") {
  auto e_of = [](double phi) { return 0.5 + 0.2 * std::pow(phi / 35.0, 1.5); };
  SearchSetup s;
  s.target = 0.6;
  s.tol = 1e-4;
  std::vector<SearchPoint> pts;
  SearchStep st;
  for (int i = 0; i < 20; ++i) {
    st = search_next(s, pts);
    if (st.done)
      break;
    pts.push_back({st.next_phi, e_of(st.next_phi)});
  }
  REQUIRE(st.done);
  CHECK(st.converged);
  CHECK(std::abs(pts[st.best].value - 0.6) <= 1e-4);
  CHECK(pts.size() <= 8u); // Illinois: superlinear
  CHECK(pts[0].phi == 0.0);
  CHECK(pts[1].phi == 35.0);
  s.target = 0.8;
  std::vector<SearchPoint> ends{{0.0, e_of(0.0)}, {35.0, e_of(35.0)}};
  st = search_next(s, ends);
  CHECK(st.done);
  CHECK(st.unreachable);
  CHECK(void_ratio_for_relative_density(0.25, 0.8, 0.6) == Approx(0.75));
}
