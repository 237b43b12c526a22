#include "inference/calibrate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <nlopt.hpp>
#include <sstream>

#include "pipeline/atomic_file.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "pipeline/plot.h"
#include "pipeline/progress.h"
#include "solver/parameter_writer.h"
#include "solver/solve.h"

namespace hepaflow::inference {
namespace {

using options_detail::enum_name;
using options_detail::toml_to;

double chi2_of(const std::vector<Target>& targets, const std::vector<double>& m) {
  double chi2 = 0.0;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const double r = (m[i] - targets[i].value) / targets[i].sd;
    chi2 += r * r;
  }
  return chi2;
}

std::string format(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

}  // namespace

namespace {

// The largest magnitude a measured value or its sd may have, in the quantity's own unit (mmHg, mL/s,
// dyn/cm²): a million of any of them is no measurement, and a value near the doubles' limit would
// make χ² infinite and leave the optimiser without a single usable run.
constexpr double kLargestMeasurement = 1e6;

void require_measurement(double value, const std::filesystem::path& file, const std::string& item) {
  require(std::isfinite(value) && std::abs(value) <= kLargestMeasurement, file, item,
          format(value) + " is not a measurement (at most " + format(kLargestMeasurement) +
              " in its unit: mmHg, mL/s or dyn/cm^2)");
}

// The values of a waveform file at phases i/n_points of its period, and its signal (from its column).
struct ResampledWaveform {
  WaveformSignal signal = WaveformSignal::kPressure;
  std::vector<double> values;
};

ResampledWaveform resample_waveform_file(const std::filesystem::path& csv, int n_points,
                                         std::optional<double> period_s) {
  const CsvTable table = read_csv(csv);
  const bool has_p = std::find(table.header.begin(), table.header.end(), "p_mmHg") != table.header.end();
  const bool has_q = std::find(table.header.begin(), table.header.end(), "q_ml_s") != table.header.end();
  require(has_p != has_q, csv, "header", "needs a column t_s and one of p_mmHg (pressure) or q_ml_s (flow)");
  ResampledWaveform out;
  out.signal = has_p ? WaveformSignal::kPressure : WaveformSignal::kFlow;
  const std::vector<double> t = table.column_values("t_s", csv);
  const std::vector<double> y = table.column_values(has_p ? "p_mmHg" : "q_ml_s", csv);
  require(t.size() >= 2, csv, "", "needs at least 2 rows (t = 0 and t = T)");
  auto row = [](std::size_t r) { return "row " + std::to_string(r + 1) + " (data rows counted from 1)"; };
  for (std::size_t r = 0; r < y.size(); ++r) require_measurement(y[r], csv, row(r));
  for (std::size_t r = 1; r < t.size(); ++r) {
    require(t[r] > t[r - 1], csv, row(r),
            "t_s = " + format(t[r]) + " s does not increase (previous row " + format(t[r - 1]) + " s)");
  }
  // One period, t = 0 (the start of the inflow period) to t = T; to 0.1 % of T, what a recording's
  // clock is good to.
  const double period = t.back();
  require(std::abs(t.front()) <= 1e-3 * period, csv, row(0),
          "t_s = " + format(t.front()) + " s: a waveform starts at t = 0, the start of the inflow period");
  if (period_s) {
    require(std::abs(period - *period_s) <= 1e-3 * *period_s, csv, row(t.size() - 1),
            "the waveform ends at t = " + format(period) + " s: it must cover one period, to t = T = " +
                format(*period_s) + " s (flow.period_s of the parameter file)");
  }
  for (int i = 0; i < n_points; ++i) {
    const double ti = period * static_cast<double>(i) / n_points;
    const auto upper = std::upper_bound(t.begin(), t.end(), ti);
    if (upper == t.begin()) {
      out.values.push_back(y.front());
      continue;
    }
    const auto k = static_cast<std::size_t>(upper - t.begin()) - 1;
    if (k + 1 >= t.size()) {
      out.values.push_back(y.back());
      continue;
    }
    const double w = (ti - t[k]) / (t[k + 1] - t[k]);
    out.values.push_back((1.0 - w) * y[k] + w * y[k + 1]);
  }
  return out;
}

std::vector<Target> read_waveform_target(const toml::table& entry, const std::filesystem::path& file,
                                         const std::string& item, std::optional<double> period_s) {
  for (const char* needed : {"vessel", "location", "sd"})
    require(entry.count(needed) == 1, file, item + "." + needed, "missing");
  for (const char* scalar_only : {"quantity", "value"}) {
    require(entry.count(scalar_only) == 0, file, item + "." + scalar_only,
            "a waveform target has no " + std::string(scalar_only) + " (its file's column gives the signal)");
  }
  Target base;
  base.output.vessel_id = toml_to<int>(entry.at("vessel"), file, item + ".vessel", {});
  base.output.location = toml_to<Location>(entry.at("location"), file, item + ".location", {});
  base.sd = toml_to<double>(entry.at("sd"), file, item + ".sd", {});
  require_measurement(base.sd, file, item + ".sd");
  require(base.sd > 0.0, file, item + ".sd", "must be positive");
  const int n_points =
      entry.count("points") ? toml_to<int>(entry.at("points"), file, item + ".points", {}) : 20;
  require(n_points >= 2 && n_points <= 1000, file, item + ".points", "must be between 2 and 1000");
  const std::filesystem::path csv =
      file.parent_path() / toml_to<std::string>(entry.at("waveform"), file, item + ".waveform", {});
  const ResampledWaveform waveform = resample_waveform_file(csv, n_points, period_s);
  std::vector<Target> points;
  for (int i = 0; i < n_points; ++i) {
    Target point = base;
    point.value = waveform.values[static_cast<std::size_t>(i)];
    point.waveform = WaveformPoint{waveform.signal, static_cast<double>(i) / n_points};
    points.push_back(point);
  }
  return points;
}

}  // namespace

std::string Target::name() const {
  if (!waveform) return output.name();
  return "vessel_" + std::to_string(output.vessel_id) + "_" + enum_name(output.location) +
         (waveform->signal == WaveformSignal::kPressure ? "_p_waveform_mmHg@" : "_q_waveform_ml_s@") +
         format(waveform->phase);
}

double target_model_value(const solver::SimulationResult& result, const Target& target,
                          const std::filesystem::path& file, const std::string& item) {
  if (!target.waveform) return quantity_value(result, target.output, file, item);
  const auto vessel = static_cast<std::size_t>(target.output.vessel_id);
  require(target.output.vessel_id >= 0 && vessel < result.vessels.size(), file, item,
          "vessel " + std::to_string(target.output.vessel_id) + " is not a vessel of the network");
  const solver::PointSeries& series =
      result.vessels[vessel].series[static_cast<std::size_t>(target.output.location)];
  const bool pressure = target.waveform->signal == WaveformSignal::kPressure;
  const std::vector<double>& y = pressure ? series.p : series.q;
  if (y.empty()) throw InternalError("empty series of vessel " + std::to_string(target.output.vessel_id));
  // Sample k is at t = k·T/n over the period: periodic linear interpolation at phase·n.
  const double position = target.waveform->phase * static_cast<double>(y.size());
  const auto k = static_cast<std::size_t>(std::floor(position)) % y.size();
  const double w = position - std::floor(position);
  const double value = (1.0 - w) * y[k] + w * y[(k + 1) % y.size()];
  return pressure ? value / solver::kDynPerCm2PerMmHg : value;  // mmHg, or cm^3/s = mL/s
}

TargetsFile read_targets(const std::filesystem::path& file, std::optional<double> period_s) {
  const toml::value root_value = parse_toml_file(file);
  require(root_value.is_table(), file, "", "must be a TOML table");
  const toml::table& root = root_value.as_table();
  require_known_keys(root, {"target", "free"}, file, "");
  TargetsFile targets;
  targets.free = read_parameter_ranges(root, "free", file);
  const auto found = root.find("target");
  require(found != root.end() && found->second.is_array() && !found->second.as_array().empty(), file,
          "target", "give at least one [[target]] entry (vessel, location, quantity, value, sd)");
  int index = 0;
  for (const toml::value& entry_value : found->second.as_array()) {
    const int entry_idx = index++;
    const std::string item = "target[" + std::to_string(entry_idx) + "]";
    require(entry_value.is_table(), file, item, "must be a table");
    const toml::table& entry = entry_value.as_table();
    if (entry.count("waveform") == 1) {
      require_known_keys(entry, {"vessel", "location", "waveform", "sd", "points"}, file, item);
      for (Target& point : read_waveform_target(entry, file, item, period_s)) {
        point.entry = entry_idx;
        targets.targets.push_back(point);
      }
      continue;
    }
    require_known_keys(entry, {"vessel", "location", "quantity", "value", "sd"}, file, item);
    Target target;
    target.entry = entry_idx;
    target.output = read_output_quantity(entry, file, item);
    for (const char* needed : {"value", "sd"})
      require(entry.count(needed) == 1, file, item + "." + needed, "missing");
    target.value = toml_to<double>(entry.at("value"), file, item + ".value", {});
    target.sd = toml_to<double>(entry.at("sd"), file, item + ".sd", {});
    require_measurement(target.value, file, item + ".value");
    require_measurement(target.sd, file, item + ".sd");
    require(target.sd > 0.0, file, item + ".sd", "must be positive");
    targets.targets.push_back(target);
  }
  return targets;
}

void CalibrateOptions::check() const {
  require_option(!network.empty(), "network", "is required");
  require_option(!params.empty(), "params", "is required");
  require_option(!inflow.empty(), "inflow", "is required");
  require_option(!targets.empty(), "targets", "is required");
  require_option(!output.empty(), "output", "is required");
  require_option(max_evaluations >= 1, "max_evaluations", "must be at least 1");
  require_option(xtol > 0.0 && xtol < 1.0, "xtol", "must be in (0, 1)");
  require_option(ftol >= 0.0, "ftol", "must be non-negative");
  require_option(!periods || (*periods >= 1 && *periods <= kMostPeriods), "periods",
                 "must be from 1 to " + std::to_string(kMostPeriods));
  require_option(periodicity_tolerance > 0.0 && periodicity_tolerance < 1.0, "periodicity_tolerance",
                 "must be in (0, 1)");
  require_option(jacobian_step > 0.0 && jacobian_step < 0.5, "jacobian_step", "must be in (0, 0.5)");
}

CalibrationResult calibrate_model(SolverModel& model, const TargetsFile& targets,
                                  const CalibrateOptions& options) {
  const std::vector<ParameterRange>& free = targets.free;
  const std::size_t k = free.size();
  CalibrationResult result;
  for (std::size_t j = 0; j < k; ++j) {
    const std::string item = "free[" + std::to_string(j) + "]";
    const double x0 =
        free[j].start ? *free[j].start : get_parameter(model.base(), free[j].key, options.targets, item);
    require(x0 >= free[j].min && x0 <= free[j].max, options.targets, item,
            free[j].key.text + " starts at " + format(x0) + " (from " + options.params.string() +
                "), outside [min, max]: give a start or widen the range");
    result.x_start.push_back(x0);
  }

  // The same grid in time for every run; and either the same number of periods, or each run from the
  // last one's state to a tight periodicity.
  SolverRunSettings& settings = model.settings();
  settings.fixed_periods.reset();
  settings.warm_start = false;
  settings.periodicity_tolerance.reset();
  model.clear_warm_state();
  settings.min_steps_per_period = steps_for_ranges(model, free, result.x_start);
  result.steps_per_period = *settings.min_steps_per_period;
  if (options.periods) {
    settings.fixed_periods = *options.periods;
  } else if (options.warm_start) {
    settings.warm_start = true;
    settings.periodicity_tolerance = options.periodicity_tolerance;
  } else {
    const solver::SimulationResult start = model.simulate_at(result.x_start);
    settings.fixed_periods = start.n_periods + 2;
  }
  result.periods = settings.fixed_periods.value_or(0);
  Progress::note("calibrate: " +
                 (result.periods > 0 ? std::to_string(result.periods) + " periods per run"
                                     : "each run from the last one's state until periodic to " +
                                           format(options.periodicity_tolerance) + " of the pulse") +
                 ", at least " + std::to_string(result.steps_per_period) + " steps per period");

  int last_periods = 0;  // of the latest run
  auto model_values = [&](const std::vector<double>& x) {
    const solver::SimulationResult run = model.simulate_at(x);
    last_periods = run.n_periods;
    result.total_periods += run.n_periods;
    ++result.n_runs;
    if (run.warm_start.rfind("ignored", 0) == 0 && result.n_warm_ignored++ == 0)
      result.first_warm_ignored = run.warm_start;
    std::vector<double> m;
    for (std::size_t i = 0; i < targets.targets.size(); ++i) {
      m.push_back(target_model_value(run, targets.targets[i], options.targets,
                                     "target[" + std::to_string(targets.targets[i].entry) + "]"));
    }
    return m;
  };
  result.m_start = model_values(result.x_start);
  result.chi2_start = chi2_of(targets.targets, result.m_start);
  result.history.push_back({result.x_start, result.chi2_start, last_periods});

  // BOBYQA on u ∈ [0, 1]^k. Solver Errors inside the box are a large χ² (the optimiser backs off);
  // anything else stops the optimiser and is rethrown.
  double worst_chi2 = result.chi2_start;
  std::exception_ptr failure;
  auto to_x = [&](const std::vector<double>& u) {
    std::vector<double> x(k);
    for (std::size_t j = 0; j < k; ++j) x[j] = free[j].value_at(std::clamp(u[j], 0.0, 1.0));
    return x;
  };
  struct Best {
    double chi2 = std::numeric_limits<double>::infinity();
    std::vector<double> x, m;
  } best{result.chi2_start, result.x_start, result.m_start};
  Progress progress("calibrate (solver runs)", static_cast<std::size_t>(options.max_evaluations));
  auto objective = [&](const std::vector<double>& u) -> double {
    const std::vector<double> x = to_x(u);
    try {
      const std::vector<double> m = model_values(x);
      const double chi2 = chi2_of(targets.targets, m);
      result.history.push_back({x, chi2, last_periods});
      worst_chi2 = std::max(worst_chi2, chi2);
      if (chi2 < best.chi2) best = {chi2, x, m};
      progress.advance();
      return chi2;
    } catch (const Error& e) {
      Progress::note("calibrate: the solver failed at this point (a large chi^2 instead): " +
                     std::string(e.what()));
      result.history.push_back({x, std::numeric_limits<double>::quiet_NaN(), 0});
      progress.advance();
      return 10.0 * worst_chi2 + 1e6;
    } catch (...) {
      failure = std::current_exception();
      throw nlopt::forced_stop();
    }
  };
  nlopt::opt optimiser(k >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_COBYLA, static_cast<unsigned>(k));
  optimiser.set_lower_bounds(std::vector<double>(k, 0.0));
  optimiser.set_upper_bounds(std::vector<double>(k, 1.0));
  optimiser.set_xtol_abs(options.xtol);
  optimiser.set_ftol_rel(options.ftol);
  optimiser.set_maxeval(options.max_evaluations);
  std::vector<double> u(k), step(k);
  for (std::size_t j = 0; j < k; ++j) {
    u[j] = std::clamp(free[j].unit_of(result.x_start[j]), 0.0, 1.0);
    step[j] = 0.1;
  }
  optimiser.set_initial_step(step);
  std::function<double(const std::vector<double>&)> objective_function = objective;
  optimiser.set_min_objective(
      [](const std::vector<double>& u_now, std::vector<double>& /*grad*/, void* data) {
        return (*static_cast<std::function<double(const std::vector<double>&)>*>(data))(u_now);
      },
      &objective_function);
  double chi2_min = 0.0;
  try {
    switch (optimiser.optimize(u, chi2_min)) {
      case nlopt::XTOL_REACHED:
        result.stop_reason = "xtol reached";
        break;
      case nlopt::FTOL_REACHED:
        result.stop_reason = "ftol reached";
        break;
      case nlopt::MAXEVAL_REACHED:
        result.stop_reason = "max_evaluations reached";
        break;
      case nlopt::STOPVAL_REACHED:
        result.stop_reason = "stopval reached";
        break;
      default:
        result.stop_reason = "converged";
        break;
    }
  } catch (const nlopt::roundoff_limited&) {
    result.stop_reason = "round-off limited";
  } catch (const nlopt::forced_stop&) {
    if (failure) std::rethrow_exception(failure);
    throw InternalError("calibrate: the optimiser stopped without a cause");
  }
  progress.finish();
  result.x_fit = best.x;
  result.m_fit = best.m;
  result.chi2_fit = best.chi2;

  // Local sensitivities at the fit by central differences (one-sided at a bound).
  const std::size_t n_targets = targets.targets.size();
  result.jacobian.assign(n_targets, std::vector<double>(k, 0.0));
  result.with_respect_to_log.assign(k, true);
  const double h = options.jacobian_step;
  for (std::size_t j = 0; j < k; ++j) {
    const double x0 = result.x_fit[j];
    const bool log_step = x0 > 0.0;
    result.with_respect_to_log[j] = log_step;
    const double scale = log_step ? 1.0 : std::max(std::abs(x0), 1e-12);
    auto shifted = [&](double sign) {
      std::vector<double> x = result.x_fit;
      x[j] = log_step ? x0 * std::exp(sign * h) : x0 + sign * h * scale;
      return x;
    };
    std::vector<double> x_plus = shifted(+1.0), x_minus = shifted(-1.0);
    double width = 2.0 * h;
    std::vector<double> m_plus, m_minus;
    if (x_plus[j] > free[j].max) {
      m_plus = result.m_fit;
      width = h;
    } else {
      m_plus = model_values(x_plus);
    }
    if (x_minus[j] < free[j].min) {
      m_minus = result.m_fit;
      width = h;
    } else {
      m_minus = model_values(x_minus);
    }
    const double dparam = log_step ? width : width * scale;
    for (std::size_t i = 0; i < n_targets; ++i) result.jacobian[i][j] = (m_plus[i] - m_minus[i]) / dparam;
  }

  // Covariance (JᵀWJ)⁻¹ of the estimates; a pseudo-inverse where the targets do not determine them.
  Eigen::MatrixXd jw(static_cast<Eigen::Index>(n_targets), static_cast<Eigen::Index>(k));
  for (std::size_t i = 0; i < n_targets; ++i) {
    for (std::size_t j = 0; j < k; ++j) {
      jw(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          result.jacobian[i][j] / targets.targets[i].sd;
    }
  }
  const Eigen::MatrixXd fisher = jw.transpose() * jw;
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> decomposition(fisher);
  decomposition.setThreshold(1e-12);
  result.rank = static_cast<int>(decomposition.rank());
  const Eigen::MatrixXd covariance = decomposition.pseudoInverse();
  result.covariance.assign(k, std::vector<double>(k, 0.0));
  result.correlation.assign(k, std::vector<double>(k, 0.0));
  for (std::size_t a = 0; a < k; ++a) {
    for (std::size_t b = 0; b < k; ++b) {
      const auto ia = static_cast<Eigen::Index>(a), ib = static_cast<Eigen::Index>(b);
      result.covariance[a][b] = covariance(ia, ib);
      const double norm = std::sqrt(covariance(ia, ia) * covariance(ib, ib));
      result.correlation[a][b] =
          norm > 0.0 ? covariance(ia, ib) / norm : std::numeric_limits<double>::quiet_NaN();
    }
  }
  for (std::size_t j = 0; j < k; ++j) {
    bool all_zero = true;
    for (std::size_t i = 0; i < n_targets; ++i) all_zero = all_zero && result.jacobian[i][j] == 0.0;
    if (all_zero) {
      Progress::note(
          "calibrate: no target changes with " + free[j].key.text +
          " near the fit (a parameter with steps, such as r_min_cm: a structured tree's depth is a "
          "whole number of generations, so only the plateau it lies on is determined)");
    }
  }
  if (result.n_warm_ignored > 0) {
    Progress::note("calibrate: " + std::to_string(result.n_warm_ignored) +
                   " runs could not continue from the previous state and started from the steady state "
                   "(the first: " +
                   result.first_warm_ignored + ")");
  }
  if (result.rank < static_cast<int>(k)) {
    Progress::note("calibrate: the targets determine only " + std::to_string(result.rank) + " of " +
                   std::to_string(k) + " parameter combinations (see correlations.csv)");
  }
  return result;
}

namespace {

std::string csv_text(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string target_name(const Target& target) { return target.name(); }

// The quantity column of residuals.csv: a waveform point's signal.
std::string quantity_text(const Target& target) {
  if (!target.waveform) return enum_name(target.output.quantity);
  return target.waveform->signal == WaveformSignal::kPressure ? "p_waveform_mmHg" : "q_waveform_ml_s";
}

std::vector<std::filesystem::path> write_outputs(const CalibrateOptions& options, const SolverModel& model,
                                                 const TargetsFile& targets,
                                                 const CalibrationResult& result) {
  const std::filesystem::path& dir = options.output;
  std::vector<std::filesystem::path> written;
  const std::vector<ParameterRange>& free = targets.free;
  const std::size_t k = free.size();

  solver::SolverParameters calibrated = model.base();
  std::vector<ParameterKey> keys;
  for (const ParameterRange& range : free) keys.push_back(range.key);
  set_parameters(calibrated, keys, result.x_fit);
  std::vector<std::string> comments = {"Calibrated by hepaflow calibrate " + std::string(hepaflow_version()) +
                                           " from " + options.params.string(),
                                       "to the targets of " + options.targets.string() + " (chi^2 " +
                                           format(result.chi2_start) + " -> " + format(result.chi2_fit) +
                                           ", " + result.stop_reason + "); fitted:"};
  for (std::size_t j = 0; j < k; ++j) {
    comments.push_back("  " + free[j].key.text + " = " + format(result.x_fit[j]) + " (start " +
                       format(result.x_start[j]) + ")");
  }
  written.push_back(dir / "params.toml");
  solver::write_parameters(written.back(), calibrated, comments);

  written.push_back(dir / "parameters.csv");
  write_stream_atomically(written.back(), [&](std::ostream& out) {
    out << "# fitted parameters in their keys' units; sd_log: standard deviation of ln(value) from (J^T W "
           "J)^-1\n";
    out << "key,start,fit,min,max,scale,sd_log\n";
    for (std::size_t j = 0; j < k; ++j) {
      out << csv_text(free[j].key.text) << "," << format(result.x_start[j]) << "," << format(result.x_fit[j])
          << "," << format(free[j].min) << "," << format(free[j].max) << "," << enum_name(free[j].scale)
          << "," << format(std::sqrt(std::max(0.0, result.covariance[j][j]))) << "\n";
    }
  });

  written.push_back(dir / "residuals.csv");
  write_stream_atomically(written.back(), [&](std::ostream& out) {
    out << "# targets in their quantities' units (mmHg, mL/s, Pa); residual = (model - value) / sd; a "
           "waveform\n# target has one row per resampled point, at phase t/T of the period (empty for the "
           "others)\n";
    out << "target,vessel,location,quantity,value,sd,model_start,model_fit,residual_start,residual_fit,"
           "phase\n";
    for (std::size_t i = 0; i < targets.targets.size(); ++i) {
      const Target& t = targets.targets[i];
      out << i << "," << t.output.vessel_id << "," << enum_name(t.output.location) << "," << quantity_text(t)
          << "," << format(t.value) << "," << format(t.sd) << "," << format(result.m_start[i]) << ","
          << format(result.m_fit[i]) << "," << format((result.m_start[i] - t.value) / t.sd) << ","
          << format((result.m_fit[i] - t.value) / t.sd) << ","
          << (t.waveform ? format(t.waveform->phase) : std::string()) << "\n";
    }
  });

  written.push_back(dir / "sensitivity.csv");
  write_stream_atomically(written.back(), [&](std::ostream& out) {
    out << "# local sensitivity at the fit: derivative of the target's model value (its unit) with respect "
           "to\n"
        << "# ln(parameter) (with_respect_to = log) or to the parameter (= value, a non-positive linear "
           "one);\n"
        << "# per_sd = derivative / sd of the target\n";
    out << "target,name,parameter,with_respect_to,derivative,per_sd\n";
    for (std::size_t i = 0; i < targets.targets.size(); ++i) {
      for (std::size_t j = 0; j < k; ++j) {
        out << i << "," << target_name(targets.targets[i]) << "," << csv_text(free[j].key.text) << ","
            << (result.with_respect_to_log[j] ? "log" : "value") << "," << format(result.jacobian[i][j])
            << "," << format(result.jacobian[i][j] / targets.targets[i].sd) << "\n";
      }
    }
  });

  written.push_back(dir / "correlations.csv");
  write_stream_atomically(written.back(), [&](std::ostream& out) {
    out << "# correlation and covariance of the estimates of ln(parameter), from (J^T W J)^-1 at the fit;\n"
        << "# |correlation| near 1: the targets cannot tell the two apart. Rank of J^T W J: " << result.rank
        << " of " << k << "\n";
    out << "parameter_a,parameter_b,correlation,covariance\n";
    for (std::size_t a = 0; a < k; ++a) {
      for (std::size_t b = 0; b < k; ++b) {
        out << csv_text(free[a].key.text) << "," << csv_text(free[b].key.text) << ","
            << format(result.correlation[a][b]) << "," << format(result.covariance[a][b]) << "\n";
      }
    }
  });

  written.push_back(dir / "convergence.csv");
  write_stream_atomically(written.back(), [&](std::ostream& out) {
    out << "# one row per solver run of the optimiser (0: the start); chi2 dimensionless (nan: the solver "
           "failed); periods: the run's (0: it failed)\n";
    out << "evaluation,chi2,best_chi2,periods";
    for (const ParameterRange& range : free) out << "," << csv_text(range.key.text);
    out << "\n";
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t e = 0; e < result.history.size(); ++e) {
      if (std::isfinite(result.history[e].chi2)) best = std::min(best, result.history[e].chi2);
      out << e << "," << format(result.history[e].chi2) << "," << format(best) << ","
          << result.history[e].periods;
      for (double x : result.history[e].x) out << "," << format(x);
      out << "\n";
    }
  });

  LinePlot plot;
  plot.title = "calibrate: convergence";
  plot.x_label = "solver run";
  plot.y_label = "log10 chi^2";
  PlotSeries each{{}, {}, "each run", {}}, best_so_far{{}, {}, "best so far", {}};
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t e = 0; e < result.history.size(); ++e) {
    const double chi2 = result.history[e].chi2;
    if (!std::isfinite(chi2)) continue;
    best = std::min(best, chi2);
    each.x.push_back(static_cast<double>(e));
    each.y.push_back(std::log10(std::max(chi2, 1e-300)));
    best_so_far.x.push_back(static_cast<double>(e));
    best_so_far.y.push_back(std::log10(std::max(best, 1e-300)));
  }
  plot.series = {each, best_so_far};
  written.push_back(dir / "convergence.png");
  write_line_plot_png(written.back(), plot);
  return written;
}

}  // namespace

CalibrationResult calibrate(const CalibrateOptions& options) {
  options.check();
  const auto start = std::chrono::steady_clock::now();
  const Network network = solver::read_solver_network(options.network);
  const solver::SolverParameters params = solver::read_parameters(options.params);
  const TargetsFile targets = read_targets(options.targets, params.flow.period_s);
  std::vector<OutputQuantity> outputs;
  std::vector<std::string> items;
  for (std::size_t i = 0; i < targets.targets.size(); ++i) {
    outputs.push_back(targets.targets[i].output);
    items.push_back("target[" + std::to_string(targets.targets[i].entry) + "]");
  }
  check_against_network(network, targets.free, outputs, items, options.targets);
  check_ranges_within_bounds(params, targets.free, options.targets);
  std::vector<ParameterKey> keys;
  for (const ParameterRange& range : targets.free) keys.push_back(range.key);
  SolverModel model(network, params, options.params, solver::read_inflow_samples(options.inflow),
                    options.inflow, keys, outputs);
  const CalibrationResult result = calibrate_model(model, targets, options);
  const std::vector<std::filesystem::path> written = write_outputs(options, model, targets, result);

  StageRecord record;
  record.stage = "calibrate";
  record.options = options_to_json(options);
  std::vector<std::filesystem::path> inputs = {options.params, options.inflow, options.targets};
  if (std::filesystem::is_regular_file(options.network)) inputs.push_back(options.network);
  record.input_sha256 = hash_inputs(inputs);
  for (const auto& p : written)
    record.outputs.push_back(std::filesystem::relative(p, options.output).string());
  record.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  record_standalone_stage(options.output, record);
  std::fprintf(stderr, "calibrate: chi^2 %.4g -> %.4g after %zu solver runs (%s)\n", result.chi2_start,
               result.chi2_fit, result.history.size(), result.stop_reason.c_str());
  std::fprintf(stderr, "calibrate: %d solver runs in all, %.2f periods per run\n", result.n_runs,
               static_cast<double>(result.total_periods) / std::max(1, result.n_runs));
  for (std::size_t j = 0; j < targets.free.size(); ++j) {
    std::fprintf(stderr, "calibrate: %s = %.6g (start %.6g)\n", targets.free[j].key.text.c_str(),
                 result.x_fit[j], result.x_start[j]);
  }
  return result;
}

}  // namespace hepaflow::inference
