// lbfea-solid: the finite-element particle solver.
//   lbfea-solid cases/shell_breathing.toml [--set ...] [--out DIR]     standalone, prescribed loads
//   lbfea-solid CASE --channel NAME | --replay FILE                    coupled (started by lbfea)
// A recipe: schema, checks, run body (app/solid_case.hpp). A case with [coupling.synthetic]
// exchanges the protocol's deterministic stand-in payloads
// (coupling_protocol/endpoint/synthetic.hpp) until the coupling physics fills in real ones.
#include "coupling_protocol/endpoint/coupling_section.hpp"
#include "coupling_protocol/endpoint/synthetic.hpp"
#include "coupling_protocol/run/run.hpp"
#include "solid_fea/app/solid_case.hpp"
#include "solid_fea/coupled/coupled_case.hpp"

int main(int argc, char** argv) {
  using namespace lbfea;
  coupling::Schema schema = solid::solid_schema();
  coupling::protocol::add_coupling_section(schema);
  coupling::SolverInfo info{
      "lbfea-solid",
      "linear finite-element particle solver (shells, tetrahedra, rigid bodies; Newmark)",
      std::move(schema),
      [](const coupling::Case& c) {
        // A synthetic scene carries no physics: only the schema applies to it.
        if (!c.has("coupling.synthetic")) solid::check_solid_case(c);
        coupling::protocol::check_coupling(c);
      },
      [](coupling::Case& c) { c.annotate("solid", solid::dimensionless_report(c)); }};
  return coupling::run_solver_main(argc, argv, std::move(info), [](coupling::RunContext& ctx) {
    if (ctx.c.has("coupling.synthetic")) return coupling::protocol::run_synthetic_solid(ctx);
    return solid::run_solid(ctx);
  });
}
