#include "fluid_lbm/particle/shear_images.hpp"

#include <algorithm>

#include "fluid_lbm/boundary/lees_edwards.hpp"

namespace lbfea::fluid {

SurfaceState ShearImages::seen(const SurfaceState& s, long t) {
  copies_ = 1;
  const std::size_t nodes = s.xyz.size() / 3;
  if (!active_ || nodes == 0) return s;
  double lo = s.xyz[1], hi = s.xyz[1];
  for (std::size_t n = 1; n < nodes; ++n) {
    lo = std::min(lo, s.xyz[3 * n + 1]);
    hi = std::max(hi, s.xyz[3 * n + 1]);
  }
  const bool below = hi > double(ny_) - kReach;  // seen from the bottom layers, shifted down
  const bool above = lo < kReach;                // seen from the top layers, shifted up
  if (!below && !above) return s;
  const double delta = lees_edwards_offset(offset_velocity_, t, nx_);
  struct Shift {
    double dx, dy, du;
  };
  std::vector<Shift> shifts;
  if (below) shifts.push_back({-delta, -double(ny_), -velocity_});
  if (above) shifts.push_back({delta, double(ny_), velocity_});
  copies_ = 1 + int(shifts.size());
  xyz_.assign(s.xyz.begin(), s.xyz.end());
  v_.assign(s.velocity.begin(), s.velocity.end());
  triangles_.assign(s.triangles.begin(), s.triangles.end());
  for (std::size_t c = 0; c < shifts.size(); ++c) {
    const Shift& sh = shifts[c];
    for (std::size_t n = 0; n < nodes; ++n) {
      xyz_.push_back(s.xyz[3 * n] + sh.dx);
      xyz_.push_back(s.xyz[3 * n + 1] + sh.dy);
      xyz_.push_back(s.xyz[3 * n + 2]);
      v_.push_back(s.velocity[3 * n] + sh.du);
      v_.push_back(s.velocity[3 * n + 1]);
      v_.push_back(s.velocity[3 * n + 2]);
    }
    const std::int32_t base = std::int32_t((c + 1) * nodes);
    for (std::int32_t k : s.triangles) triangles_.push_back(k + base);
  }
  return {xyz_, v_, triangles_};
}

}  // namespace lbfea::fluid
