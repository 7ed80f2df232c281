#pragma once
/// The cases the benchmarks time (bench/README.md): the embedded scenarios
/// as the solver study builds them (validation/solver_study.h), on the
/// default and on the stiff plant (data/params/stiff.toml).

#include <string>

#include "validation/solver_study.h"

namespace smasim::bench {

/// "major_loop" or "step_tdc" (the 100 s closed-loop TDC step of paper
/// Table 1, t_end as shipped), on the default plant or with `stiff` on
/// data/params/stiff.toml.
validation::StudyCase bench_case(const std::string& scenario, bool stiff);

/// The case with its solver set as the solver study's sweep point
/// (validation::sweep_settings: rtol = value, atol = value/100).
validation::StudyCase with_solver(validation::StudyCase c, const std::string& solver, double rtol);

/// The reference of a case: ida at rtol 1e-12, atol 1e-14 (the solver
/// study's reference is tighter, 1e-13; a benchmark that compares against
/// it only needs it well below the 1e-6° it checks).
simulation::ClosedLoopResult reference_run(const validation::StudyCase& c);

}  // namespace smasim::bench
