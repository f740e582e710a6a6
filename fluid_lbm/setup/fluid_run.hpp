// One standalone fluid run under the run contract (coupling_protocol/run/run.hpp): build the solver
// from the case, step it with periodic checks (mass, momentum, Mach number, NaN/Inf) and field
// output, and report the analytic comparison and the measured MLUPS as summary metrics.
// A failed check writes the current fields (fields_<step>_unstable.h5) and throws
// coupling::NumericalInstability naming the check, the step and the node.
#pragma once

#include "coupling_protocol/run/run.hpp"

namespace lbfea::fluid {

coupling::RunResult run_fluid(coupling::RunContext& ctx);

}  // namespace lbfea::fluid
