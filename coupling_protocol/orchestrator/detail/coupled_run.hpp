// Private to the orchestrator: a coupled run. Validates the case ([coupling] and the common
// sections here, [fluid] and [solid] by asking each solver to --check it), creates the run folder
// and the shared-memory segment (unique name, mode 0600, stale ones of dead runs removed first),
// starts both solvers with passive OpenMP waiting, relays their stderr, supervises them (exit
// statuses, signals: SIGINT/SIGTERM ask both to checkpoint at the same step and stop; a second one
// aborts), ends a survivor when its peer fails, and writes the top-level summary.json. No process
// and no segment outlive it.
#pragma once

namespace lbfea::coupling::orchestrator {

/// argv as given to `lbfea` (argv[1] is "run" or "check"); returns the exit status.
int run_coupled(int argc, char** argv);

}  // namespace lbfea::coupling::orchestrator
