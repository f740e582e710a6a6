// bench-packing: packs a case's [[solid.population]]s as lbfea-solid does at start
// (solid_fea/coupled/placement.hpp) and prints the packing report: particles, volume fraction, the
// exact minimum surface gap, sweeps and the packing's wall time (the figure of merit).
//   bench-packing CASE.toml [section.key=value ...] [--csv FILE]
// --csv writes the placed particles in solid.particles_csv's format (type,x,y,z,rx,ry,rz,vx,vy,vz,
// full precision), so that other runs (scripts/bench-suspension) start from one packing without
// packing again.
// e.g. the paper's scale, 200 red cells at 40 % between Lees-Edwards faces (docs/packing.md):
//   bench-packing cases/suspension_packing.toml fluid.nx=127 fluid.ny=127 fluid.nz=85
//     solid.population.volume_fraction=0.40  (one line)
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "coupling_protocol/endpoint/coupling_section.hpp"
#include "coupling_protocol/errors/errors.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "solid_fea/app/solid_case.hpp"
#include "solid_fea/coupled/placement.hpp"

int main(int argc, char** argv) {
  using namespace lbfea;
  if (argc < 2) {
    std::cerr << "usage: bench-packing CASE.toml [section.key=value ...] [--csv FILE]\n";
    return 2;
  }
  std::vector<std::string> overrides;
  std::string csv;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--csv") {
      if (i + 1 == argc) {
        std::cerr << "bench-packing: --csv needs a file name\n";
        return 2;
      }
      csv = argv[++i];
    } else {
      overrides.push_back(a);
    }
  }
  try {
    auto schema = solid::solid_schema();
    coupling::protocol::add_coupling_section(schema);
    const auto c = coupling::Case::load(argv[1], schema, overrides);
    const auto t0 = std::chrono::steady_clock::now();
    const auto placed = solid::place_particles(c, coupling::protocol::flow_scales(c).whole_box());
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << placed.summary << "\n" << placed.packing.dump(1) << "\n";
    std::printf("wall time with meshes and the exact gap measure: %.2f s\n", total);
    if (!csv.empty()) {
      std::ofstream out(csv);
      out << "type,x,y,z,rx,ry,rz,vx,vy,vz\n";
      char row[512];
      for (const auto& p : placed.particles) {
        const auto& x = p.init.position;
        const auto& r = p.init.rotation;
        const auto& v = p.init.velocity;
        std::snprintf(row, sizeof row, ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                      x[0], x[1], x[2], r[0], r[1], r[2], v[0], v[1], v[2]);
        out << p.type << row;
      }
      if (!out) {
        std::cerr << "bench-packing: could not write " << csv << "\n";
        return 2;
      }
      std::printf("wrote %zu particles to %s\n", placed.particles.size(), csv.c_str());
    }
  } catch (const coupling::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
