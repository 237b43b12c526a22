#include "app/check_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "driver/case_file.h"
#include "driver/run.h"
#include "graph/network.h"
#include "inference/calibrate.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/parameters.h"
#include "solver/simulation.h"
#include "solver/solve.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;

enum class FileKind { kAuto, kNetwork, kCase, kParams, kInflow, kTargets };
inline std::array<std::pair<FileKind, const char*>, 6> enum_names(FileKind /*tag*/) {
  return {{{FileKind::kAuto, "auto"},
           {FileKind::kNetwork, "network"},
           {FileKind::kCase, "case"},
           {FileKind::kParams, "params"},
           {FileKind::kInflow, "inflow"},
           {FileKind::kTargets, "targets"}}};
}

struct CheckOptions {
  std::vector<fs::path> files;
  FileKind kind = FileKind::kAuto;
  // An inflow file or a waveform target alone does not say its period; the solver takes it from the
  // parameter file, and so does check from a parameter file given before them.
  std::optional<double> period_s;

  template <class Fields>
  void fields(Fields& f) {
    f("kind", kind, "what the files are (auto: from the name and contents)");
    f("period_s", period_s,
      "cardiac period for inflow files and waveform targets, s (default: that of a parameter file given "
      "before them; else an inflow's last sample time, and waveform periods unchecked)");
  }
};

// What the files before the one being checked set: the period (for inflow files and waveform targets)
// and the parameters (for the size of a network's run).
struct CheckContext {
  std::optional<double> period_s;
  std::optional<solver::SolverParameters> params;
  fs::path params_file;
};

// The size of the network's run (solver::plan_grid) under the parameters given before it, or under
// hepaflow's defaults: beyond a limit it is an Error naming the parameter file, or with the defaults
// a warning, since the parameters `solve` will be given are not known (a 20 000-outlet star needs
// 11 GB at the default grid).
std::string run_size_note(const Network& network, const fs::path& file, const CheckContext& context) {
  const solver::SolverParameters params = context.params.value_or(solver::SolverParameters{});
  const std::string under =
      context.params ? "under " + context.params_file.string() : std::string("under the default parameters");
  auto too_large = [&](const std::string& item, const std::string& problem) {
    if (context.params) throw Error(context.params_file, item, "for " + file.string() + ": " + problem);
    Progress::note(file.string() + ": warning: " + under + ", `solve` would refuse it (" + item +
                   "): " + problem + "; give the parameter file before the network to check with it");
  };
  try {
    const solver::SimulationPlan plan = solver::plan_grid(network, params);
    const double limit_mb = params.numerics.max_memory_mb;
    if (!(plan.memory_bytes <= limit_mb * 1e6)) {
      too_large("numerics.max_memory_mb",
                "the run would hold about " + std::to_string(std::lround(plan.memory_bytes / 1e6)) +
                    " MB, more than the limit " + std::to_string(std::lround(limit_mb)) + " MB");
    }
    return "; " + under + " a run has " + std::to_string(plan.n_points) + " grid points, at least " +
           std::to_string(plan.n_steps_per_period) + " steps per period, about " +
           std::to_string(std::lround(plan.memory_bytes / 1e6)) + " MB";
  } catch (const Error& e) {
    if (!e.file().empty()) throw;
    too_large(e.item(), e.problem());
    return "";
  }
}

void check_network(const fs::path& file, const CheckContext& context) {
  const Network network = solver::read_solver_network(file);
  if (context.params) solver::check_overrides_match(*context.params, network, context.params_file);
  double total_length = 0.0;
  for (const Vessel& v : network.vessels) total_length += v.length;
  const std::string size = run_size_note(network, file, context);
  std::printf("%s: valid network '%s': %zu vessels, %zu terminals, total length %.4g %s%s\n", file.c_str(),
              network.name.c_str(), network.vessels.size(), network.terminal_ids().size(), total_length,
              length_unit_name(network.length_unit), size.c_str());
}

// A case is valid when `run` would start it: the file, every stage's options (planning reads them
// all) and each scenario's parameter, inflow and targets files (waveform targets against the period).
void check_case(const fs::path& file) {
  const CaseFile c = read_case_file(file);
  const std::size_t n_tasks = plan_case(c).size();
  for (const Scenario& scenario : c.scenarios) {
    for (const auto& [network, inputs] : scenario.networks) {
      solver::SolverParameters params = solver::read_parameters(inputs.params);
      if (inputs.period_s) params.flow.period_s = *inputs.period_s;
      solver::read_inflow(inputs.inflow, params.flow.period_s,
                          inputs.period_s
                              ? "period_s of the case file"
                              : "flow.period_s of " + inputs.params.string() + ", or its default");
      if (!inputs.targets.empty()) inference::read_targets(inputs.targets, params.flow.period_s);
    }
  }
  std::printf("%s: valid case '%s': entry point %s, %zu networks, %zu scenarios, %zu tasks, workspace %s\n",
              file.c_str(), c.name.c_str(), entry_point_name(c.entry), c.network_names.size(),
              c.scenarios.size(), n_tasks, c.workspace.c_str());
}

// Returns the parameters, for the networks, inflow files and targets that follow.
solver::SolverParameters check_params(const fs::path& file) {
  solver::SolverParameters p = solver::read_parameters(file);
  std::printf(
      "%s: valid solver parameters: period %.4g s, %s wall, %s outlets, %zu vessel and %zu terminal "
      "overrides\n",
      file.c_str(), p.flow.period_s, options_detail::enum_name(p.wall.law).c_str(),
      options_detail::enum_name(p.outlet.kind).c_str(), p.vessel_walls.size(), p.terminal_outlets.size());
  return p;
}

void check_inflow(const fs::path& file, std::optional<double> period_s) {
  // Without a period, the last sample's time is taken as the period: the file must then cover the
  // whole beat.
  const solver::InflowSamples samples = solver::read_inflow_samples(file);
  require(!samples.t_s.empty(), file, "", "holds no samples");
  const solver::InflowWaveform inflow(samples.t_s, samples.q_ml_per_s, period_s.value_or(samples.t_s.back()),
                                      file);
  std::printf("%s: valid inflow: %zu samples, period %.4g s, mean %.4g mL/s, peak |q| %.4g mL/s\n",
              file.c_str(), samples.t_s.size(), inflow.period_s(), inflow.mean(), inflow.peak_magnitude());
}

void check_targets(const fs::path& file, std::optional<double> period_s) {
  const inference::TargetsFile targets = inference::read_targets(file, period_s);
  const bool has_waveform = std::any_of(targets.targets.begin(), targets.targets.end(),
                                        [](const inference::Target& t) { return t.waveform.has_value(); });
  std::string period_note;
  if (has_waveform) {
    period_note = period_s ? ", waveforms cover the period of " + format_number(*period_s) + " s"
                           : " (waveform periods not checked: give the parameter file before the targets, or "
                             "--period-s)";
  }
  std::printf("%s: valid calibration targets: %zu targets, %zu free parameters%s\n", file.c_str(),
              targets.targets.size(), targets.free.size(), period_note.c_str());
}

// The kind of a TOML file, from its top-level sections.
FileKind toml_kind(const fs::path& file) {
  const toml::value root = parse_toml_file(file);
  require(root.is_table(), file, "", "must be a TOML table");
  const toml::table& table = root.as_table();
  for (const char* key : {"input", "case", "networks", "scenario"}) {
    if (table.count(key) > 0) return FileKind::kCase;
  }
  for (const char* key : {"blood", "wall", "flow", "outlet", "numerics", "vessels", "terminals"}) {
    if (table.count(key) > 0) return FileKind::kParams;
  }
  if (table.count("target") > 0 || table.count("free") > 0) return FileKind::kTargets;
  throw Error(file, "",
              "cannot tell what this TOML file is (a case file has [input], a solver parameter file "
              "[blood], [wall], [flow], [outlet] or [numerics], a targets file [[target]]); give --kind");
}

FileKind kind_of(const fs::path& file) {
  require(fs::exists(file), file, "", "no such file or folder");
  if (fs::is_directory(file)) {
    require(fs::exists(file / "connectivity.txt"), file, "",
            "a folder is checked as an Olufsen-style network and needs connectivity.txt");
    return FileKind::kNetwork;
  }
  const std::string extension = file.extension().string();
  if (extension == ".json") return FileKind::kNetwork;
  if (extension == ".toml") return toml_kind(file);
  if (extension == ".csv" || extension == ".flow" || extension == ".dat") return FileKind::kInflow;
  throw Error(file, "",
              "unknown kind of file (check reads network .json or folders, case and parameter .toml, "
              "inflow .csv/.flow files; or give --kind)");
}

// Checks `file`; a parameter file sets the context's parameters, and its period unless --period-s did,
// for the files after it.
void check_file(const fs::path& file, const CheckOptions& options, CheckContext& context) {
  switch (options.kind == FileKind::kAuto ? kind_of(file) : options.kind) {
    case FileKind::kNetwork:
      return check_network(file, context);
    case FileKind::kCase:
      return check_case(file);
    case FileKind::kParams: {
      context.params = check_params(file);
      context.params_file = file;
      if (!options.period_s) context.period_s = context.params->flow.period_s;
      return;
    }
    case FileKind::kInflow:
      return check_inflow(file, context.period_s);
    case FileKind::kTargets:
      return check_targets(file, context.period_s);
    case FileKind::kAuto:
      break;
  }
  throw InternalError("check: file kind not resolved");
}

}  // namespace

void setup_check_command(CLI::App& app) {
  auto options = std::make_shared<CheckOptions>();
  app.add_option("files", options->files,
                 "files to validate: networks (.json, Olufsen folder), case, parameter and calibration "
                 "targets files (.toml), inflow waveforms (.csv, .flow)")
      ->required();
  add_cli_options(app, *options);
  app.callback([options] {
    CheckContext context;
    context.period_s = options->period_s;
    for (const auto& file : options->files) check_file(file, *options, context);
  });
}

}  // namespace hepaflow
