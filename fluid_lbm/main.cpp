// lbfea-fluid: the D3Q19 lattice-Boltzmann fluid run on its own (a case without particles).
//   lbfea-fluid cases/poiseuille.toml [--set fluid.tau=0.9] [--out DIR]
// Recipe: schema -> validate -> build the solver -> run with checks and output -> summary.json.
#include "coupling_protocol/run/run.hpp"
#include "fluid_lbm/setup/fluid_case.hpp"
#include "fluid_lbm/setup/fluid_run.hpp"

int main(int argc, char** argv) {
  using namespace lbfea;
  coupling::SolverInfo info{"lbfea-fluid", "D3Q19 lattice-Boltzmann fluid (BGK/TRT, AA pattern)",
                            fluid::fluid_schema(), fluid::check_fluid_case};
  return coupling::run_solver_main(argc, argv, std::move(info), fluid::run_fluid);
}
