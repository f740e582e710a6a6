#include "fluid_lbm/io/field_output.hpp"

#include <cstdio>
#include <sstream>

namespace lbfea::fluid {

FieldOutput::FieldOutput(std::filesystem::path dir)
    : dir_(std::move(dir)), series_(dir_ / "fields.xmf", "fluid") {}

std::filesystem::path FieldOutput::write(const FluidSolver& s, const std::string& tag) {
  const Grid& g = s.params().grid;
  std::vector<double> rho, u;
  s.macroscopic(rho, u);
  char name[64];
  std::snprintf(name, sizeof name, "fields_%08ld%s%s.h5", s.time(), tag.empty() ? "" : "_",
                tag.c_str());
  const std::vector<std::uint64_t> dims = {std::uint64_t(g.nz), std::uint64_t(g.ny),
                                           std::uint64_t(g.nx)};
  const std::vector<std::uint64_t> vdims = {dims[0], dims[1], dims[2], 3};
  coupling::io::H5File h5(dir_ / name);
  h5.write("density", rho.data(), dims);
  h5.write("velocity", u.data(), vdims);
  h5.attribute("time", double(s.time()));
  h5.commit();
  if (tag.empty()) {
    // The step's Uniform grid and its <Time> are XdmfSeries' (one grid per step, no nesting).
    std::ostringstream xml;
    xml << "        <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << g.nz << " " << g.ny
        << " " << g.nx << "\"/>\n"
        << "        <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
        << "          <DataItem Dimensions=\"3\" Format=\"XML\">0.5 0.5 0.5</DataItem>\n"
        << "          <DataItem Dimensions=\"3\" Format=\"XML\">1 1 1</DataItem>\n"
        << "        </Geometry>\n"
        << "        <Attribute Name=\"density\" AttributeType=\"Scalar\" Center=\"Node\">"
        << coupling::io::xdmf_data_item(name, "/density", dims, "Float", 8) << "</Attribute>\n"
        << "        <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">"
        << coupling::io::xdmf_data_item(name, "/velocity", vdims, "Float", 8) << "</Attribute>\n";
    series_.add_step(double(s.time()), xml.str());
  }
  return dir_ / name;
}

}  // namespace lbfea::fluid
