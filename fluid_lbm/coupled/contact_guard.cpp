#include "fluid_lbm/coupled/contact_guard.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "coupling_protocol/errors/errors.hpp"

namespace lbfea::fluid {

std::pair<std::size_t, double> nearest_particle(const std::vector<SurfaceState>& s,
                                                const std::array<int, 3>& node,
                                                const coupling::protocol::Region& region) {
  std::size_t best = 0;
  double d2 = std::numeric_limits<double>::max();
  for (std::size_t p = 0; p < s.size(); ++p) {
    double c[3] = {0, 0, 0};
    const std::size_t n = s[p].xyz.size() / 3;
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) c[a] += s[p].xyz[3 * i + a] / double(n);
    double d = 0;
    for (int a = 0; a < 3; ++a) {
      double x = c[a] - (node[a] + 0.5);
      const double L = double(region.box[std::size_t(a)]);
      if ((region.periodic[std::size_t(a)] || region.sheared[std::size_t(a)]) && L > 0)
        x -= L * std::round(x / L);
      d += x * x;
    }
    if (d < d2) {
      d2 = d;
      best = p;
    }
  }
  return {best, std::sqrt(d2)};
}

std::string with_nearest_particle(const std::string& where, const std::vector<SurfaceState>& s,
                                  const coupling::protocol::Region& region) {
  if (where.rfind("node (", 0) != 0 || s.empty()) return where;
  std::array<int, 3> node{0, 0, 0};
  std::sscanf(where.c_str(), "node (%d,%d,%d)", &node[0], &node[1], &node[2]);
  const auto [p, dist] = nearest_particle(s, node, region);
  return where + ", nearest particle " + std::to_string(p) + " (centroid " + std::to_string(dist) +
         " away)";
}

coupling::protocol::Region whole_box(const FluidParams& fp) {
  return coupling::protocol::Region::whole(
      {fp.grid.nx, fp.grid.ny, fp.grid.nz},
      {fp.faces.periodic(0), fp.faces.periodic(1), fp.faces.periodic(2)},
      {false, fp.faces.lees_edwards(), false});
}

namespace {

const char* kFaceNames[3][2] = {{"x_low", "x_high"}, {"y_low", "y_high"}, {"z_low", "z_high"}};

/// The smallest and largest coordinate a of a surface.
std::pair<double, double> extent(const SurfaceState& s, int a) {
  double lo = std::numeric_limits<double>::max(), hi = -lo;
  for (std::size_t i = 0; i < s.xyz.size() / 3; ++i) {
    lo = std::min(lo, s.xyz[3 * i + std::size_t(a)]);
    hi = std::max(hi, s.xyz[3 * i + std::size_t(a)]);
  }
  return {lo, hi};
}

/// Lees-Edwards faces: a surface may cross them (its image is seen from the other side,
/// particle/shear_images.hpp), but it must be narrower than the box between them less a link on
/// each side, or its copies would meet.
void check_fits_between_shear_faces(const coupling::protocol::Region& region,
                                    const std::vector<SurfaceState>& s, long step) {
  for (std::size_t p = 0; p < s.size(); ++p)
    for (int a = 0; a < 3; ++a) {
      if (!region.sheared[std::size_t(a)]) continue;
      const auto [lo, hi] = extent(s[p], a);
      const double room = double(region.box[std::size_t(a)]) - 2.0;
      if (hi - lo > room)
        throw coupling::NumericalInstability(
            "Lees-Edwards face", step, "particle " + std::to_string(p),
            "its surface spans " + std::to_string(hi - lo) +
                " lattice units along the shear "
                "axis, more than the " +
                std::to_string(room) +
                " the box leaves between its Lees-Edwards faces (ny less a spacing on each side): "
                "the particle would meet its own image; enlarge ny");
    }
}

}  // namespace

void check_wall_clearance(const coupling::protocol::Region& region,
                          const std::vector<SurfaceState>& s, long step, double clearance) {
  check_fits_between_shear_faces(region, s, step);
  const auto& names = kFaceNames;
  for (std::size_t p = 0; p < s.size(); ++p)
    for (int a = 0; a < 3; ++a) {
      if (!region.touches_wall(a, 0) && !region.touches_wall(a, 1)) continue;
      const auto [lo, hi] = extent(s[p], a);
      const double n = double(region.box[std::size_t(a)]);
      const double gap_low = region.touches_wall(a, 0) ? lo : std::numeric_limits<double>::max();
      const double gap_high =
          region.touches_wall(a, 1) ? n - hi : std::numeric_limits<double>::max();
      const double gap = std::min(gap_low, gap_high);
      if (gap < clearance)
        throw coupling::NumericalInstability(
            "wall contact", step, "particle " + std::to_string(p),
            "its surface is " + std::to_string(gap) + " lattice units from the " +
                names[a][gap_low < gap_high ? 0 : 1] + " face" +
                (clearance > 0.0
                     ? "; without the near-contact model ([contact] enabled = true, paper 2.5) a "
                       "particle must stay more than one spacing from a wall (move it, widen the "
                       "box, or enable [contact])"
                     : ": the surface is through the wall although the near-contact model is on; "
                       "lower the scene's speed or raise contact.velocity_scale"));
    }
}

}  // namespace lbfea::fluid
