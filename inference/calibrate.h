// `hepaflow calibrate`: fits free parameters of the solver's parameter file to measured targets.
//
// Targets y_i (a quantity of inference/quantities.h at one vessel and location, with a standard
// deviation sd_i) and free parameters θ_j (any numeric key, inference/parameter_keys.h, with bounds and
// a log or linear scale) come from one TOML file (docs/inference.md). The fit minimises
//   χ²(θ) = Σ_i ((m_i(θ) − y_i) / sd_i)²
// over the box of the free parameters, in the scaled coordinates u_j ∈ [0, 1] (log: u = ln(θ/min) /
// ln(max/min)), with NLopt's derivative-free bounded BOBYQA (Powell 2009). Every evaluation runs the
// solver with at least the same Δt (SolverRunSettings). By default each run continues from the previous
// run's final state (warm start) and goes on until periodic to a tolerance tighter than the solver's,
// so that χ² depends on the evaluation order by less than that tolerance; without a warm start every
// run has the same number of periods. Either way χ² is a smooth function of θ. At the optimum it reports the
// local sensitivities J_ij = ∂m_i/∂ln θ_j (central differences) and the correlations of the parameter
// estimates from the covariance (JᵀWJ)⁻¹, W = diag(1/sd_i²), in ln θ (a pseudo-inverse when the targets
// cannot tell parameters apart).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "inference/model.h"
#include "inference/quantities.h"

namespace hepaflow::inference {

// One point of a waveform target: the pressure (mmHg) or flow (mL/s) of the period at phase t/T.
enum class WaveformSignal { kPressure, kFlow };
struct WaveformPoint {
  WaveformSignal signal = WaveformSignal::kPressure;
  double phase = 0.0;  // t/T in [0, 1); t = 0 is the start of the inflow period
};

// One residual of χ². A [[target]] with a quantity is one of them; a [[target]] with a waveform file
// becomes `points` of them, the file resampled at phases i/points (same vessel, location and sd).
struct Target {
  OutputQuantity output;  // vessel and location (and the quantity of a scalar target)
  double value = 0.0;     // measured, in the quantity's unit
  double sd = 1.0;        // its standard deviation, same unit
  std::optional<WaveformPoint> waveform;
  int entry = 0;  // index of its [[target]] in the file
  // "vessel_0_mid_p_mean_mmHg", or "vessel_0_mid_p_waveform_mmHg@0.25" for a waveform point
  std::string name() const;
};

// The target's model value in `result` (a waveform point: the recorded series of the last period
// interpolated linearly and periodically at its phase).
double target_model_value(const solver::SimulationResult& result, const Target& target,
                          const std::filesystem::path& file = {}, const std::string& item = {});

struct TargetsFile {
  std::vector<Target> targets;
  std::vector<ParameterRange> free;
};

// Reads [[target]] (vessel, location, quantity, value, sd; or vessel, location, waveform, sd, points)
// and [[free]] (key, min, max, scale, start) entries; every problem is an Error naming the file and the
// entry, or a waveform file and its row. A waveform file (relative to the targets file) has columns t_s
// and p_mmHg or q_ml_s over one period, from t = 0 to t = T; with `period_s` (the parameter file's)
// T must be it to 0.1 %.
TargetsFile read_targets(const std::filesystem::path& file, std::optional<double> period_s = std::nullopt);

struct CalibrateOptions {
  std::filesystem::path network;  // *.network.json or an Olufsen folder (solver/solve.h)
  std::filesystem::path params;   // parameter file to start from (TOML)
  std::filesystem::path inflow;   // inflow waveform CSV
  std::filesystem::path targets;  // targets and free parameters (TOML)
  std::filesystem::path output;   // output folder
  int max_evaluations = 200;      // most solver runs of the optimiser
  double xtol = 1e-6;             // stop when a step changes every scaled u_j by less than this
  double ftol = 1e-10;            // ... or χ² by less than this fraction
  std::optional<int> periods;     // periods per run, cold-started; unset: see warm_start
  // Unset periods: each run continues from the previous run's final state until periodic to
  // periodicity_tolerance (of the inlet pulse). False: each run starts from the steady state and has
  // the periods that the start needed to be periodic, + 2.
  bool warm_start = true;
  double periodicity_tolerance = 1e-5;
  double jacobian_step = 1e-3;  // central-difference step in ln θ (linear-scale: in θ/|θ|)

  template <class F>
  void fields(F& f) {
    f("network", network, "network: *.network.json, or a folder with connectivity.txt and dimensions.txt");
    f("params", params, "solver parameter file to start from (TOML)");
    f("inflow", inflow, "inflow waveform CSV (t_s,q_ml_per_s), one period");
    f("targets", targets, "targets and free parameters (TOML: [[target]], [[free]])");
    f("output", output, "output folder");
    f("max_evaluations", max_evaluations, "most solver runs of the optimiser");
    f("xtol", xtol, "stop when a step moves every scaled parameter (0..1) by less than this");
    f("ftol", ftol, "stop when a step changes chi^2 by less than this fraction");
    f("periods", periods, "periods per solver run, each from the steady state (default: see warm_start)");
    f("warm_start", warm_start,
      "each run continues from the previous run's final state until periodic to periodicity_tolerance "
      "(false: from the steady state, with the periods the start needed + 2)");
    f("periodicity_tolerance", periodicity_tolerance,
      "warm start: periodic when the inlet pressure changes by less than this fraction of its pulse "
      "between periods");
    f("jacobian_step", jacobian_step, "finite-difference step in ln(parameter) for the sensitivities");
  }
  void check() const;
};

struct CalibrationEvaluation {
  std::vector<double> x;  // parameter values
  double chi2 = 0.0;      // NaN: the solver failed there
  int periods = 0;        // the solver's periods (0: it failed)
};

struct CalibrationResult {
  std::vector<double> x_start, x_fit;  // parameter values
  std::vector<double> m_start, m_fit;  // model values of the targets
  std::vector<CalibrationEvaluation> history;
  double chi2_start = 0.0, chi2_fit = 0.0;
  std::string stop_reason;
  // J[i][j] = ∂m_i/∂ln θ_j at the fit (∂m_i/∂θ_j for a linear-scale θ_j ≤ 0: with_respect_to_log false)
  std::vector<std::vector<double>> jacobian;
  std::vector<bool> with_respect_to_log;
  std::vector<std::vector<double>> covariance;  // of (ln) θ, from (JᵀWJ)⁻¹
  std::vector<std::vector<double>> correlation;
  int rank = 0;     // of JᵀWJ: fewer than the free parameters means some cannot be told apart
  int periods = 0;  // per run when fixed; 0: each run to periodicity (warm start)
  int steps_per_period = 0;
  long total_periods = 0;          // over every solver run, the sensitivities' included
  int n_runs = 0;                  // solver runs, the sensitivities' included
  int n_warm_ignored = 0;          // warm starts that the solver could not use
  std::string first_warm_ignored;  // the solver's reason, for the first of them
};

// The fit itself on a model (tests call it in memory).
CalibrationResult calibrate_model(SolverModel& model, const TargetsFile& targets,
                                  const CalibrateOptions& options);

// The driver: reads the inputs, fits, and writes into `output` params.toml (the calibrated parameter
// file), parameters.csv, residuals.csv, sensitivity.csv, correlations.csv, convergence.csv,
// convergence.png and manifest.json.
CalibrationResult calibrate(const CalibrateOptions& options);

}  // namespace hepaflow::inference
