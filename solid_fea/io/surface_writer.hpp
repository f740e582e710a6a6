// Particle surfaces to HDF5 with an XDMF time series (ParaView: open surfaces.xmf).
// One file surfaces_<step>.h5 per output step, written under a temporary name and renamed
// (coupling::io::H5File), holding all particles' nodes concatenated (lab frame, lattice units):
//   /positions (N x 3), /velocities (N x 3), /forces (N x 3), /particle (N, int32: owner id),
//   /triangles (T x 3, int32, indices into the concatenated nodes); attributes time and step.
// surfaces.xmf (Topology Triangle, Geometry XYZ, node attributes) is rewritten atomically after
// each step.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "coupling_protocol/io/h5.hpp"
#include "solid_fea/particle/particle_system.hpp"

namespace lbfea::solid {

class SurfaceWriter {
 public:
  explicit SurfaceWriter(std::filesystem::path folder);
  /// `forces`: the lab-frame loads of this step (one per particle, or empty).
  std::filesystem::path write(const ParticleSystem& sys, long step,
                              const std::vector<NodalForces>& forces);

 private:
  std::filesystem::path folder_;
  coupling::io::XdmfSeries series_;
};

}  // namespace lbfea::solid
