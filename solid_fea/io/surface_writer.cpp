#include "solid_fea/io/surface_writer.hpp"

#include <cstdio>

namespace lbfea::solid {

SurfaceWriter::SurfaceWriter(std::filesystem::path folder)
    : folder_(std::move(folder)), series_(folder_ / "surfaces.xmf", "particle surfaces") {}

std::filesystem::path SurfaceWriter::write(const ParticleSystem& sys, long step,
                                           const std::vector<NodalForces>& forces) {
  std::vector<double> pos, vel, frc;
  std::vector<std::int32_t> tri, owner;
  long base = 0;
  for (long p = 0; p < sys.size(); ++p) {
    Eigen::Matrix3Xd r = sys.positions(p), u = sys.velocities(p);
    const long n = r.cols();
    for (long i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        pos.push_back(r(k, i));
        vel.push_back(u(k, i));
        frc.push_back(!forces.empty() && forces[p].force.cols() == n ? forces[p].force(k, i) : 0.0);
      }
    owner.insert(owner.end(), n, static_cast<std::int32_t>(p));
    for (const auto& t : sys.triangles(p))
      for (int k = 0; k < 3; ++k) tri.push_back(static_cast<std::int32_t>(base + t[k]));
    base += n;
  }
  const std::uint64_t N = static_cast<std::uint64_t>(base), T = tri.size() / 3;
  char name[64];
  std::snprintf(name, sizeof name, "surfaces_%08ld.h5", step);
  coupling::io::H5File f(folder_ / name);
  f.write("positions", pos.data(), {N, 3});
  f.write("velocities", vel.data(), {N, 3});
  f.write("forces", frc.data(), {N, 3});
  f.write("particle", owner.data(), {N});
  f.write("triangles", tri.data(), {T, 3});
  f.attribute("time", sys.time());
  f.attribute("step", static_cast<double>(step));
  f.commit();
  using coupling::io::xdmf_data_item;
  std::string g;
  g += "        <Topology TopologyType=\"Triangle\" NumberOfElements=\"" + std::to_string(T) +
       "\">" + xdmf_data_item(name, "/triangles", {T, 3}, "Int", 4) + "</Topology>\n";
  g += "        <Geometry GeometryType=\"XYZ\">" +
       xdmf_data_item(name, "/positions", {N, 3}, "Float", 8) + "</Geometry>\n";
  for (const char* a : {"velocities", "forces"})
    g += std::string("        <Attribute Name=\"") + a +
         "\" AttributeType=\"Vector\" Center=\"Node\">" +
         xdmf_data_item(name, std::string("/") + a, {N, 3}, "Float", 8) + "</Attribute>\n";
  g += "        <Attribute Name=\"particle\" AttributeType=\"Scalar\" Center=\"Node\">" +
       xdmf_data_item(name, "/particle", {N}, "Int", 4) + "</Attribute>\n";
  series_.add_step(sys.time(), g);
  return folder_ / name;
}

}  // namespace lbfea::solid
