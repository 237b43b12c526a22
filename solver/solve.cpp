#include "solver/solve.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/olufsen_format.h"
#include "solver/parameters.h"
#include "solver/pvd_series.h"
#include "solver/results.h"

namespace hepaflow::solver {

void SolveOptions::check() const {
  require_option(!network.empty(), "network", "is required");
  require_option(!params.empty(), "params", "is required");
  require_option(!inflow.empty(), "inflow", "is required");
  require_option(!output.empty(), "output", "is required");
  require_option(max_rows >= 2, "max_rows", "must be at least 2");
  require_option(pvd_frames >= 0 && pvd_frames <= 10000, "pvd_frames", "must be in 0..10000");
}

namespace {

// A vessel's declared length against the length its centerline points trace. Lengths from `graph` lie
// within the points' length plus 2 radii and above it minus 4 radii (junction trimming) on every
// vessel of the phantom's, the real MSD and atlas networks and the benchmarks; a length half as long
// again as its points, or under two thirds of them beyond the trimming, is another unit or a
// hand edit. Said, not refused: the solver uses the length, and a user may mean it.
constexpr double kMostLengthOverPoints = 1.5;

void warn_lengths_unlike_points(const Network& network, const std::filesystem::path& file) {
  int n_unlike = 0;
  std::string first;
  for (const Vessel& v : network.vessels) {
    if (v.points.size() < 2) continue;
    double traced = 0.0;
    for (std::size_t i = 1; i < v.points.size(); ++i) {
      double squared = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double d = v.points[i].position[static_cast<std::size_t>(k)] -
                         v.points[i - 1].position[static_cast<std::size_t>(k)];
        squared += d * d;
      }
      traced += std::sqrt(squared);
    }
    const double r = std::max(v.radius_in, v.radius_out);
    if (v.length <= kMostLengthOverPoints * traced + 2.0 * r &&
        v.length >= traced / kMostLengthOverPoints - 4.0 * r)
      continue;
    if (n_unlike++ == 0) {
      first = "vessel " + std::to_string(v.id) + " is " + format_number(v.length) + " " +
              length_unit_name(network.length_unit) + " long but its points trace " + format_number(traced) +
              " " + length_unit_name(network.length_unit);
    }
  }
  if (n_unlike == 0) return;
  Progress::note(file.string() + ": warning: " + first +
                 (n_unlike > 1 ? " (and " + std::to_string(n_unlike - 1) + " more vessels)" : std::string()) +
                 "; the solver uses the length (another unit, or a hand edit?)");
}

}  // namespace

Network read_solver_network(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) {
    return read_olufsen_network(path / "connectivity.txt", path / "dimensions.txt");
  }
  Network network = read_network(path);
  warn_lengths_unlike_points(network, path);
  return network;
}

void check_overrides_match(const SolverParameters& params, const Network& network,
                           const std::filesystem::path& file) {
  for (const auto& [id, outlet] : params.terminal_outlets) {
    require(id >= 0 && static_cast<std::size_t>(id) < network.vessels.size() &&
                network.vessels[static_cast<std::size_t>(id)].is_terminal(),
            file, "terminals." + std::to_string(id), "is not a terminal vessel of the network");
  }
  for (const auto& [id, wall] : params.vessel_walls) {
    require(id >= 0 && static_cast<std::size_t>(id) < network.vessels.size(), file,
            "vessels." + std::to_string(id), "is not a vessel of the network");
  }
}

namespace {

// The parameter file, with the cardiac period of --period-s if given: an inflow imposed on another
// patient (the paper's simulations 5 and 6) brings its own heart rate.
SolverParameters read_solve_parameters(const SolveOptions& options) {
  SolverParameters params = read_parameters(options.params);
  if (options.period_s) params.flow.period_s = *options.period_s;
  return params;
}

// --plot-vessels, or the root and up to three terminals spread over the id range (near, middle, far
// from the root).
std::vector<int> vessels_to_plot(const SolveOptions& options, const Network& network) {
  std::vector<int> plots = options.plot_vessels;
  if (plots.empty()) {
    plots.push_back(0);
    const std::vector<int> terminals = network.terminal_ids();
    for (std::size_t k = 0; k < std::min<std::size_t>(3, terminals.size()); ++k) {
      const int id = terminals[k * (terminals.size() - 1) /
                               std::max<std::size_t>(1, std::min<std::size_t>(3, terminals.size()) - 1)];
      if (std::find(plots.begin(), plots.end(), id) == plots.end()) plots.push_back(id);
    }
  }
  for (int id : plots) {
    require(id >= 0 && static_cast<std::size_t>(id) < network.vessels.size(),
            "solve: --plot-vessels: vessel " + std::to_string(id) + " does not exist");
  }
  return plots;
}

// The tables, the plots, (with --vtp) results.vtp and (with --pvd-frames > 0) series/; returns the
// paths written.
std::vector<std::filesystem::path> write_results(const SolveOptions& options, const Network& network,
                                                 const SimulationResult& result) {
  std::vector<std::filesystem::path> written =
      write_result_tables(options.output, network, result, options.max_rows);
  const std::vector<int> plots = vessels_to_plot(options, network);
  for (const auto& p : write_result_plots(options.output, result, plots)) written.push_back(p);
  if (options.vtp) written.push_back(write_result_vtp(options.output, network, result));
  for (const auto& p : write_pvd_series(options.output, network, result, options.pvd_frames))
    written.push_back(p);
  return written;
}

void write_manifest(const SolveOptions& options, const std::filesystem::path& folder,
                    const std::vector<std::filesystem::path>& written,
                    std::chrono::steady_clock::time_point start) {
  StageRecord record;
  record.stage = "solve";
  record.options = options_to_json(options);
  std::vector<std::filesystem::path> inputs = {options.params, options.inflow};
  if (std::filesystem::is_directory(options.network)) {
    inputs.push_back(options.network / "connectivity.txt");
    inputs.push_back(options.network / "dimensions.txt");
  } else {
    inputs.push_back(options.network);
  }
  record.input_sha256 = hash_inputs(inputs);
  for (const auto& p : written) record.outputs.push_back(std::filesystem::relative(p, folder).string());
  record.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  record_standalone_stage(folder, record);
}

void report(const SimulationResult& result) {
  std::fprintf(
      stderr,
      "solve: periodic after %d periods (change %.2e of the pulse), dt = %.3g s, %d steps/period, %.2f s\n",
      result.n_periods, result.periodicity_error, result.dt_s, result.n_steps_per_period, result.wall_time_s);
  const MassBalance& balance = result.mass_balance;
  std::fprintf(stderr,
               "solve: mass balance: inflow %.6g mL/s, outflow %.6g mL/s, stored %.3g mL/s "
               "(|outflow/inflow - 1| = %.1e)\n",
               balance.inflow, balance.outflow, balance.storage, balance.relative_imbalance());
}

// Errors of the simulation name the vessel and the time, or a numerics key; the file they come from is
// the network's or the parameter file's.
SimulationResult simulate_naming_files(const Network& network, const SolverParameters& params,
                                       const InflowWaveform& inflow, const SimulationOptions& sim,
                                       const SolveOptions& options) {
  try {
    for (const std::string& line : plan_simulation(network, params, inflow, sim).describe())
      Progress::note(line);
    return simulate(network, params, inflow, sim);
  } catch (const Error& e) {
    if (!e.file().empty()) throw;
    const bool numerics = e.item().rfind("numerics.", 0) == 0;
    throw Error(numerics ? options.params : options.network, "", e.what());
  }
}

}  // namespace

SimulationResult solve(const SolveOptions& options) {
  options.check();
  const auto start = std::chrono::steady_clock::now();
  const Network network = read_solver_network(options.network);
  const SolverParameters params = read_solve_parameters(options);
  const InflowWaveform inflow =
      read_inflow(options.inflow, params.flow.period_s,
                  options.period_s ? std::string("--period-s")
                                   : "flow.period_s of " + options.params.string() + ", or its default");
  check_overrides_match(params, network, options.params);
  SimulationOptions sim;
  sim.naive_convolution = options.naive_convolution;
  sim.record_point_means = options.vtp;
  SimulationResult result = simulate_naming_files(network, params, inflow, sim, options);
  // The output folder is replaced whole: no vessel table of an earlier, larger network remains.
  OutputFolder folder(options.output);
  SolveOptions staged = options;
  staged.output = folder.path();
  write_manifest(options, folder.path(), write_results(staged, network, result), start);
  folder.commit();
  report(result);
  return result;
}

}  // namespace hepaflow::solver
