// D3Q19 velocity set and storage layout.
#include <gtest/gtest.h>

#include "fluid_lbm/lattice/d3q19.hpp"
#include "fluid_lbm/lattice/grid.hpp"

using namespace lbfea::fluid;

// Guards the weights and velocities: the moments a second-order equilibrium needs (sum w = 1,
// sum w c = 0, sum w c_a c_b = c_s^2 delta_ab, fourth moment isotropy). Exact in binary up to
// round-off of 1/3, 1/18, 1/36: tolerance 1e-15.
TEST(D3Q19, MomentsOfTheWeightsAreIsotropic) {
  using namespace d3q19;
  double m0 = 0, m1[3] = {0, 0, 0}, m2[3][3] = {};
  double m4xxyy = 0, m4xxxx = 0;
  for (int i = 0; i < Q; ++i) {
    const double w = weight(i);
    m0 += w;
    for (int a = 0; a < 3; ++a) {
      m1[a] += w * c[i][a];
      for (int b = 0; b < 3; ++b) m2[a][b] += w * c[i][a] * c[i][b];
    }
    m4xxyy += w * c[i][0] * c[i][0] * c[i][1] * c[i][1];
    m4xxxx += w * c[i][0] * c[i][0] * c[i][0] * c[i][0];
  }
  EXPECT_NEAR(m0, 1.0, 1e-15);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(m1[a], 0.0, 1e-15);
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(m2[a][b], a == b ? cs2 : 0.0, 1e-15);
  }
  EXPECT_NEAR(m4xxyy, cs2 * cs2, 1e-15);      // c_s^4 (delta_ab delta_cd + ...) for a=b!=c=d
  EXPECT_NEAR(m4xxxx, 3 * cs2 * cs2, 1e-15);  // and 3 c_s^4 for a=b=c=d
}

// Guards the pairing the kernels rely on: opposite(i) has velocity -c_i, and i + 9 for i <= 9.
TEST(D3Q19, OppositeIsTheReversedVelocity) {
  using namespace d3q19;
  for (int i = 0; i < Q; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_EQ(c[opposite(i)][a], -c[i][a]) << "direction " << i;
  for (int i = 1; i <= kPairs; ++i) EXPECT_EQ(opposite(i), i + kPairs);
}

// Guards the layout: each population array starts one cache line further into a 4 KiB page
// than the previous one (no 4K aliasing between the 19 streams).
TEST(Populations, StridesAreOffsetByOneCacheLinePerArray) {
  Populations<double> p(Grid(64, 64, 64));
  EXPECT_EQ((p.stride() * 8) % 4096, 64);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p.data()) % 4096, 0u);
  EXPECT_GE(p.stride(), Grid(64, 64, 64).storage_nodes());
}
