// bench-packing: packs a case's [[solid.population]]s as lbfea-solid does at start
// (solid_fea/coupled/placement.hpp) and prints the packing report: particles, volume fraction, the
// exact minimum surface gap, sweeps and the packing's wall time (the figure of merit).
//   bench-packing CASE.toml [section.key=value ...]
// e.g. the paper's scale, 200 red cells at 40 % between Lees-Edwards faces (docs/packing.md):
//   bench-packing cases/suspension_packing.toml fluid.nx=127 fluid.ny=127 fluid.nz=85
//     solid.population.volume_fraction=0.40  (one line)
#include <chrono>
#include <cstdio>
#include <iostream>

#include "coupling_protocol/endpoint/coupling_section.hpp"
#include "coupling_protocol/errors/errors.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "solid_fea/app/solid_case.hpp"
#include "solid_fea/coupled/placement.hpp"

int main(int argc, char** argv) {
  using namespace lbfea;
  if (argc < 2) {
    std::cerr << "usage: bench-packing CASE.toml [section.key=value ...]\n";
    return 2;
  }
  std::vector<std::string> overrides(argv + 2, argv + argc);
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
  } catch (const coupling::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
