#include "solid_fea/coupled/shear_wrap.hpp"

namespace lbfea::solid {

ShearWrap::ShearWrap(const coupling::protocol::FlowScales& flow)
    : active_(flow.lees_edwards),
      velocity_(flow.shear_rate * double(flow.ny)),
      offset_velocity_(flow.lees_edwards_offset_velocity()),
      nx_(flow.nx),
      ny_(flow.ny) {}

long ShearWrap::apply(ParticleSystem& system, long t) {
  if (!active_) return 0;
  const double delta = coupling::protocol::lees_edwards_offset(offset_velocity_, t, nx_);
  long moved = 0;
  for (long p = 0; p < system.size(); ++p) {
    const double y = system.pose(p).centre.y();
    if (y >= 0.0 && y < double(ny_)) continue;
    const double side = y >= double(ny_) ? -1.0 : 1.0;  // out through y_high: down and slower
    system.translate(p, Vec3(side * delta, side * double(ny_), 0.0),
                     Vec3(side * velocity_, 0.0, 0.0));
    ++moved;
  }
  crossings_ += moved;
  return moved;
}

}  // namespace lbfea::solid
