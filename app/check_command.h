#pragma once

#include <CLI/CLI.hpp>

namespace hepaflow {

// `hepaflow check FILE...`: validates each file by its kind (network JSON or Olufsen-style network
// folder, case file, solver parameter file, inflow waveform, calibration targets), as thoroughly as
// the command that reads it would, and prints one summary line per file; the first invalid file is an
// Error. A parameter file's period applies to the inflow files and waveform targets after it.
void setup_check_command(CLI::App& app);

}  // namespace hepaflow
