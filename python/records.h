#pragma once
/// What the Python package hands back: one run as `smasim run` writes it
/// (its io::RunRecord, so numpy arrays and the HDF5 file hold the same
/// numbers), and a scenario's runs, which Result.to_hdf5 writes as the
/// CLI's file.

#include <string>
#include <vector>

#include "io/run_record.h"
#include "simulation/scenario.h"

namespace smasim::python {

struct Run {
  io::RunRecord record;
  std::string variant;  ///< kinetics law; empty for study groups that have none
  bool completed = false;
  std::string message;  ///< why it failed, when it did
  std::vector<std::string> warnings;
  std::string log;      ///< what the run printed (pid_zn's ultimate-gain search)
};

struct RunFile {
  simulation::Scenario scenario;
  std::vector<Run> runs;
};

}  // namespace smasim::python
