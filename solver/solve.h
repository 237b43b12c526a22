// The solve stage's driver: reads the network (hepaflow network file, or the Olufsen text form), the
// parameter file and the inflow, runs the simulation to periodicity and writes the result files of
// solver/results.h, the ParaView time series of solver/pvd_series.h and a standalone manifest into the
// output folder.
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "graph/network.h"
#include "solver/simulation.h"

namespace hepaflow::solver {

struct SolveOptions {
  // *.network.json, or a folder holding connectivity.txt and dimensions.txt (solver/olufsen_format.h).
  std::filesystem::path network;
  std::filesystem::path params;    // parameter file (TOML, solver/parameters.h)
  std::filesystem::path inflow;    // inflow waveform, CSV t_s,q_ml_per_s, one period
  std::filesystem::path output;    // output folder
  std::vector<int> plot_vessels;   // vessels to plot; empty: the root and up to three terminals
  int max_rows = 1000;             // most rows of each vessels/<id>.csv (the time series are thinned)
  bool vtp = true;                 // write results.vtp
  int pvd_frames = 50;             // frames of series/series.pvd, the last period for ParaView (0: none)
  bool naive_convolution = false;  // structured trees: the O(N)-per-step reference convolution
  std::optional<double> period_s;  // overrides the parameter file's cardiac period T (s)

  template <class F>
  void fields(F& f) {
    f("network", network, "network: *.network.json, or a folder with connectivity.txt and dimensions.txt");
    f("params", params, "solver parameter file (TOML)");
    f("inflow", inflow, "inflow waveform CSV (t_s,q_ml_per_s), one period");
    f("output", output, "output folder");
    f("plot_vessels", plot_vessels, "vessel ids to plot (default: the root and up to three terminals)");
    f("max_rows", max_rows, "most rows per vessel time-series file");
    f("vtp", vtp, "write results.vtp");
    f("pvd_frames", pvd_frames,
      "frames of series/series.pvd: the last period as a ParaView time series of VTP files (0: none)");
    f("naive_convolution", naive_convolution, "use the naive O(N) structured-tree convolution (reference)");
    f("period_s", period_s,
      "cardiac period T in s, overriding the parameter file's (an inflow from another patient brings its "
      "own)");
  }
  void check() const;
};

// Reads a network in either accepted form (see SolveOptions::network).
Network read_solver_network(const std::filesystem::path& path);

// The parameter file's [terminals.<id>] and [vessels.<id>] must name vessels (terminals) of
// `network`; an Error names `file` and the section.
void check_overrides_match(const SolverParameters& params, const Network& network,
                           const std::filesystem::path& file);

// Runs the stage; returns the simulation for callers that want the numbers.
SimulationResult solve(const SolveOptions& options);

}  // namespace hepaflow::solver
