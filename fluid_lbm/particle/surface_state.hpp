// One particle's surface as the solid publishes it and the fluid reads it.
#pragma once

#include <cstdint>
#include <span>

namespace lbfea::fluid {

/// One particle's surface at the current time (solver frame, lattice units).
struct SurfaceState {
  std::span<const double> xyz;       ///< 3 per node
  std::span<const double> velocity;  ///< 3 per node
  std::span<const std::int32_t> triangles;
};

}  // namespace lbfea::fluid
