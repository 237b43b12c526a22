#include "inference/sensitivity.h"

#include <algorithm>
#include <boost/random/sobol.hpp>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "pipeline/plot.h"
#include "pipeline/progress.h"
#include "solver/solve.h"

namespace hepaflow::inference {
namespace {

using options_detail::enum_name;

// Exact decimal form (17 significant digits), so that files compare bit for bit.
std::string exact(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

std::string csv_text(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

double mean_of(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

// Quantile with linear interpolation between order statistics (Hyndman & Fan type 7).
double quantile(const std::vector<double>& sorted, double q) {
  const double h = (static_cast<double>(sorted.size()) - 1.0) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

// S1 and ST of one output and parameter over rows `rows` of the N base points.
struct SobolEstimate {
  double s1, st;
};
SobolEstimate estimate(const std::vector<double>& f_a, const std::vector<double>& f_b,
                       const std::vector<double>& f_ab, const std::vector<std::size_t>& rows) {
  const auto n = static_cast<double>(rows.size());
  double sum = 0.0;
  for (std::size_t r : rows) sum += f_a[r] + f_b[r];
  const double mean = sum / (2.0 * n);
  // Centred on the mean: the first-order estimator's expectation does not change (E[f_ABi − f_A] = 0),
  // but its variance does, by mean²/V, which for a pressure of 88 ± 2 mmHg is 2000 times; and the
  // variance from Σ(f − mean)², not E[f²] − mean², which would cancel to a few digits.
  double variance_sum = 0.0, s1 = 0.0, st = 0.0;
  for (std::size_t r : rows) {
    variance_sum += (f_a[r] - mean) * (f_a[r] - mean) + (f_b[r] - mean) * (f_b[r] - mean);
    s1 += (f_b[r] - mean) * (f_ab[r] - f_a[r]);
    st += (f_a[r] - f_ab[r]) * (f_a[r] - f_ab[r]);
  }
  const double variance = variance_sum / (2.0 * n);
  if (!(variance > 0.0)) return {0.0, 0.0};  // a constant output: no parameter explains anything
  return {s1 / n / variance, st / (2.0 * n) / variance};
}

// Half-width of the 95 % percentile interval.
double half_width_95(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return 0.5 * (quantile(values, 0.975) - quantile(values, 0.025));
}

}  // namespace

SensitivityDesign sobol_design(const std::vector<ParameterRange>& ranges, int n_base) {
  const std::size_t k = ranges.size();
  const auto n = static_cast<std::size_t>(n_base);
  boost::random::sobol_engine<std::uint32_t, 32> sequence(2 * k);
  sequence.discard(2 * k);  // the first point is the origin, a corner of every range
  std::vector<std::vector<double>> a(n, std::vector<double>(k)), b = a;
  constexpr double kScale = 1.0 / 4294967296.0;  // 2^-32: the engine gives 32-bit integers
  for (std::size_t row = 0; row < n; ++row) {
    for (std::size_t j = 0; j < 2 * k; ++j) {
      const double u = static_cast<double>(sequence()) * kScale;
      (j < k ? a[row][j] : b[row][j - k]) = j < k ? ranges[j].value_at(u) : ranges[j - k].value_at(u);
    }
  }
  SensitivityDesign design;
  design.n_base = n;
  design.points = a;
  design.points.insert(design.points.end(), b.begin(), b.end());
  for (std::size_t i = 0; i < k; ++i) {
    for (std::size_t row = 0; row < n; ++row) {
      std::vector<double> point = a[row];
      point[i] = b[row][i];
      design.points.push_back(point);
    }
  }
  return design;
}

SensitivityDesign morris_design(const std::vector<ParameterRange>& ranges, int n_trajectories, int levels,
                                std::uint64_t seed) {
  const std::size_t k = ranges.size();
  const double delta = levels / (2.0 * (levels - 1.0));
  const int n_starts = levels / 2;  // grid values x with x + Δ ≤ 1: 0, 1/(p−1), ..., 1 − Δ
  std::mt19937_64 engine(seed);
  SensitivityDesign design;
  design.n_base = static_cast<std::size_t>(n_trajectories);
  for (int t = 0; t < n_trajectories; ++t) {
    std::vector<double> u(k);
    std::vector<double> direction(k);
    for (std::size_t j = 0; j < k; ++j) {
      const double x_star =
          static_cast<double>(engine() % static_cast<std::uint64_t>(n_starts)) / (levels - 1.0);
      direction[j] = (engine() & 1u) ? 1.0 : -1.0;
      u[j] = direction[j] > 0.0 ? x_star : x_star + delta;
    }
    std::vector<std::size_t> order(k);
    std::iota(order.begin(), order.end(), std::size_t{0});
    for (std::size_t j = k; j > 1; --j) std::swap(order[j - 1], order[engine() % j]);  // Fisher–Yates
    auto to_values = [&](const std::vector<double>& unit) {
      std::vector<double> x(k);
      for (std::size_t j = 0; j < k; ++j) x[j] = ranges[j].value_at(std::clamp(unit[j], 0.0, 1.0));
      return x;
    };
    design.points.push_back(to_values(u));
    for (std::size_t j : order) {
      u[j] += direction[j] * delta;
      design.points.push_back(to_values(u));
    }
  }
  return design;
}

std::vector<IndexRow> sobol_indices(const SensitivityDesign& design,
                                    const std::vector<std::vector<double>>& outputs,
                                    const std::vector<std::string>& parameter_names,
                                    const std::vector<std::string>& output_names, int bootstrap,
                                    std::uint64_t seed) {
  const std::size_t n = design.n_base, k = parameter_names.size();
  std::vector<std::size_t> all_rows(n);
  std::iota(all_rows.begin(), all_rows.end(), std::size_t{0});
  // The same resamples for every output and parameter.
  std::mt19937_64 engine(seed);
  std::vector<std::vector<std::size_t>> resamples(static_cast<std::size_t>(bootstrap),
                                                  std::vector<std::size_t>(n));
  for (auto& rows : resamples) {
    for (std::size_t& r : rows) r = static_cast<std::size_t>(engine() % n);
  }
  std::vector<IndexRow> rows;
  for (std::size_t o = 0; o < output_names.size(); ++o) {
    auto column = [&](std::size_t block) {
      std::vector<double> f(n);
      for (std::size_t r = 0; r < n; ++r) f[r] = outputs[block * n + r][o];
      return f;
    };
    const std::vector<double> f_a = column(0), f_b = column(1);
    for (std::size_t i = 0; i < k; ++i) {
      const std::vector<double> f_ab = column(2 + i);
      const SobolEstimate full = estimate(f_a, f_b, f_ab, all_rows);
      std::vector<double> s1_boot, st_boot;
      for (const auto& resample : resamples) {
        const SobolEstimate e = estimate(f_a, f_b, f_ab, resample);
        s1_boot.push_back(e.s1);
        st_boot.push_back(e.st);
      }
      IndexRow row;
      row.output = output_names[o];
      row.parameter = parameter_names[i];
      row.s1 = full.s1;
      row.st = full.st;
      row.s1_ci = bootstrap > 1 ? half_width_95(s1_boot) : 0.0;
      row.st_ci = bootstrap > 1 ? half_width_95(st_boot) : 0.0;
      rows.push_back(row);
    }
  }
  return rows;
}

std::vector<IndexRow> morris_indices(const SensitivityDesign& design,
                                     const std::vector<std::vector<double>>& outputs,
                                     const std::vector<ParameterRange>& ranges,
                                     const std::vector<std::string>& output_names) {
  const std::size_t k = ranges.size(), r = design.n_base;
  std::vector<IndexRow> rows;
  for (std::size_t o = 0; o < output_names.size(); ++o) {
    std::vector<std::vector<double>> effects(k);
    for (std::size_t t = 0; t < r; ++t) {
      const std::size_t first = t * (k + 1);
      for (std::size_t step = 0; step < k; ++step) {
        const std::vector<double>& before = design.points[first + step];
        const std::vector<double>& after = design.points[first + step + 1];
        std::size_t moved = k;
        for (std::size_t j = 0; j < k; ++j) {
          if (before[j] != after[j]) moved = j;
        }
        if (moved == k) throw InternalError("Morris trajectory step moves no parameter");
        const double du = ranges[moved].unit_of(after[moved]) - ranges[moved].unit_of(before[moved]);
        effects[moved].push_back((outputs[first + step + 1][o] - outputs[first + step][o]) / du);
      }
    }
    for (std::size_t j = 0; j < k; ++j) {
      IndexRow row;
      row.output = output_names[o];
      row.parameter = ranges[j].key.text;
      const std::vector<double>& ee = effects[j];
      row.mu = mean_of(ee);
      double abs_sum = 0.0, sq = 0.0;
      for (double e : ee) {
        abs_sum += std::abs(e);
        sq += (e - row.mu) * (e - row.mu);
      }
      row.mu_star = abs_sum / static_cast<double>(ee.size());
      row.sigma = ee.size() > 1 ? std::sqrt(sq / static_cast<double>(ee.size() - 1)) : 0.0;
      rows.push_back(row);
    }
  }
  return rows;
}

SensitivityResult run_sensitivity(const Model& model, const std::vector<ParameterRange>& ranges,
                                  const SensitivitySettings& settings, const MpiSession& session) {
  SensitivityResult result;
  result.method = settings.method;
  for (const ParameterRange& range : ranges) result.parameter_names.push_back(range.key.text);
  result.output_names = model.output_names();
  result.design = settings.method == SensitivityMethod::kSobol
                      ? sobol_design(ranges, settings.samples)
                      : morris_design(ranges, settings.samples, settings.levels, settings.seed);
  const std::vector<Evaluation> evaluations = evaluate_distributed(
      model, result.design.points, session, settings.threads, "sensitivity (model runs)");
  if (session.rank() != 0) return result;
  std::size_t n_failed = 0, first_failed = 0;
  for (std::size_t idx = 0; idx < evaluations.size(); ++idx) {
    if (!evaluations[idx].error.empty() && n_failed++ == 0) first_failed = idx;
    result.outputs.push_back(evaluations[idx].outputs);
  }
  if (n_failed > 0) {
    std::string point;
    for (std::size_t j = 0; j < ranges.size(); ++j) {
      point += (j ? ", " : "") + ranges[j].key.text + " = " + exact(result.design.points[first_failed][j]);
    }
    throw Error("", "sample " + std::to_string(first_failed),
                std::to_string(n_failed) + " of " + std::to_string(evaluations.size()) +
                    " model runs failed, the first at " + point + ": " + evaluations[first_failed].error +
                    " (narrow the ranges)");
  }
  result.indices = settings.method == SensitivityMethod::kSobol
                       ? sobol_indices(result.design, result.outputs, result.parameter_names,
                                       result.output_names, settings.bootstrap, settings.seed)
                       : morris_indices(result.design, result.outputs, ranges, result.output_names);
  // Distributions: Sobol's A and B points (the quasi-random sample of the ranges) or every point.
  const std::size_t n_points =
      settings.method == SensitivityMethod::kSobol ? 2 * result.design.n_base : result.outputs.size();
  for (std::size_t o = 0; o < result.output_names.size(); ++o) {
    std::vector<double> values;
    for (std::size_t idx = 0; idx < n_points; ++idx) values.push_back(result.outputs[idx][o]);
    std::sort(values.begin(), values.end());
    DistributionRow row;
    row.output = result.output_names[o];
    row.n = values.size();
    row.mean = mean_of(values);
    double sq = 0.0;
    for (double v : values) sq += (v - row.mean) * (v - row.mean);
    row.sd = values.size() > 1 ? std::sqrt(sq / static_cast<double>(values.size() - 1)) : 0.0;
    row.min = values.front();
    row.max = values.back();
    row.q05 = quantile(values, 0.05);
    row.q25 = quantile(values, 0.25);
    row.q50 = quantile(values, 0.50);
    row.q75 = quantile(values, 0.75);
    row.q95 = quantile(values, 0.95);
    result.distributions.push_back(row);
  }
  return result;
}

std::vector<std::filesystem::path> write_sensitivity(const std::filesystem::path& dir,
                                                     const SensitivityResult& result) {
  std::vector<std::filesystem::path> written;
  const bool sobol = result.method == SensitivityMethod::kSobol;

  written.push_back(dir / "samples.csv");
  write_stream_atomically(written.back(), [&](std::ostream& out) {
    out << "# every model run: parameter values in their keys' units, outputs in theirs (mmHg, mL/s, Pa);\n"
        << "# block: " << (sobol ? "A, B, or AB_<i> (A with parameter i from B)" : "trajectory index")
        << "\n";
    out << "sample,block";
    for (const std::string& p : result.parameter_names) out << "," << csv_text(p);
    for (const std::string& o : result.output_names) out << "," << csv_text(o);
    out << "\n";
    const std::size_t n = result.design.n_base, k = result.parameter_names.size();
    for (std::size_t idx = 0; idx < result.design.points.size(); ++idx) {
      std::string block;
      if (sobol) {
        const std::size_t b = idx / n;
        block = b == 0 ? "A" : b == 1 ? "B" : "AB_" + std::to_string(b - 1);
      } else {
        block = std::to_string(idx / (k + 1));
      }
      out << idx << "," << block;
      for (double x : result.design.points[idx]) out << "," << exact(x);
      for (double y : result.outputs[idx]) out << "," << exact(y);
      out << "\n";
    }
  });

  written.push_back(dir / (sobol ? "sobol.csv" : "morris.csv"));
  write_stream_atomically(written.back(), [&](std::ostream& out) {
    if (sobol) {
      out << "# Sobol indices (dimensionless): S1 first order (Saltelli 2010), ST total (Jansen); *_ci: "
             "half-width\n"
          << "# of the 95 % bootstrap percentile interval; N = " << result.design.n_base << " base points\n";
      out << "output,parameter,S1,S1_ci,ST,ST_ci\n";
      for (const IndexRow& row : result.indices) {
        out << csv_text(row.output) << "," << csv_text(row.parameter) << "," << exact(row.s1) << ","
            << exact(row.s1_ci) << "," << exact(row.st) << "," << exact(row.st_ci) << "\n";
      }
    } else {
      out << "# Morris elementary effects per unit of the scaled range (output unit): mu_star = mean |EE|, "
             "mu,\n"
          << "# sigma = standard deviation; r = " << result.design.n_base << " trajectories\n";
      out << "output,parameter,mu_star,mu,sigma\n";
      for (const IndexRow& row : result.indices) {
        out << csv_text(row.output) << "," << csv_text(row.parameter) << "," << exact(row.mu_star) << ","
            << exact(row.mu) << "," << exact(row.sigma) << "\n";
      }
    }
  });

  written.push_back(dir / "distributions.csv");
  write_stream_atomically(written.back(), [&](std::ostream& out) {
    out << "# distribution of each output (its unit) over the parameter ranges: n runs, mean, sample sd, "
           "quantiles\n";
    out << "output,n,mean,sd,min,q05,q25,q50,q75,q95,max\n";
    for (const DistributionRow& row : result.distributions) {
      out << csv_text(row.output) << "," << row.n << "," << exact(row.mean) << "," << exact(row.sd) << ","
          << exact(row.min) << "," << exact(row.q05) << "," << exact(row.q25) << "," << exact(row.q50) << ","
          << exact(row.q75) << "," << exact(row.q95) << "," << exact(row.max) << "\n";
    }
  });

  // Bar plots, one per output: bars drawn as outlines, parameter j at x = j + 1 (named in the title).
  const std::size_t k = result.parameter_names.size();
  for (std::size_t o = 0; o < result.output_names.size(); ++o) {
    LinePlot plot;
    plot.title = result.output_names[o] + ":";
    for (std::size_t j = 0; j < k; ++j)
      plot.title += " " + std::to_string(j + 1) + "=" + result.parameter_names[j];
    plot.x_label = "parameter";
    plot.y_label = sobol ? "Sobol index" : "Morris mu* and sigma (output unit)";
    PlotSeries first{{}, {}, sobol ? "S1" : "mu*", {}}, second{{}, {}, sobol ? "ST" : "sigma", {}};
    auto bar = [](PlotSeries& s, double left, double right, double height) {
      for (const auto& [x, y] : std::vector<std::pair<double, double>>{
               {left, 0.0}, {left, height}, {right, height}, {right, 0.0}}) {
        s.x.push_back(x);
        s.y.push_back(y);
      }
    };
    for (std::size_t j = 0; j < k; ++j) {
      const IndexRow& row = result.indices[o * k + j];
      const double x = static_cast<double>(j + 1);
      bar(first, x - 0.35, x - 0.02, sobol ? row.s1 : row.mu_star);
      bar(second, x + 0.02, x + 0.35, sobol ? row.st : row.sigma);
    }
    plot.series = {first, second};
    written.push_back(dir / "plots" / (result.output_names[o] + ".png"));
    write_line_plot_png(written.back(), plot);
  }
  return written;
}

void SensitivityOptions::check() const {
  require_option(!network.empty(), "network", "is required");
  require_option(!params.empty(), "params", "is required");
  require_option(!inflow.empty(), "inflow", "is required");
  require_option(!ranges.empty(), "ranges", "is required");
  require_option(!output.empty(), "output", "is required");
  require_option(samples >= 2, "samples", "must be at least 2");
  require_option(bootstrap >= 0, "bootstrap", "must be non-negative");
  require_option(levels >= 2 && levels % 2 == 0, "levels", "must be even and at least 2");
  require_option(seed >= 0, "seed", "must be non-negative");
  require_option(threads >= 0, "threads", "must be non-negative");
  require_option(!periods || (*periods >= 1 && *periods <= kMostPeriods), "periods",
                 "must be from 1 to " + std::to_string(kMostPeriods));
}

void sensitivity(const SensitivityOptions& options) {
  options.check();
  MpiSession session;
  if (session.rank() != 0) Progress::set_quiet(true);
  const auto start = std::chrono::steady_clock::now();
  const Network network = solver::read_solver_network(options.network);
  const solver::SolverParameters params = solver::read_parameters(options.params);

  const toml::value root_value = parse_toml_file(options.ranges);
  require(root_value.is_table(), options.ranges, "", "must be a TOML table");
  const toml::table& root = root_value.as_table();
  require_known_keys(root, {"parameter", "output"}, options.ranges, "");
  const std::vector<ParameterRange> ranges = read_parameter_ranges(root, "parameter", options.ranges);
  std::vector<OutputQuantity> outputs;
  std::vector<std::string> items;
  const auto found = root.find("output");
  if (found != root.end()) {
    require(found->second.is_array(), options.ranges, "output", "must be an array of tables ([[output]])");
    for (const toml::value& entry : found->second.as_array()) {
      items.push_back("output[" + std::to_string(outputs.size()) + "]");
      require(entry.is_table(), options.ranges, items.back(), "must be a table");
      require_known_keys(entry.as_table(), {"vessel", "location", "quantity"}, options.ranges, items.back());
      outputs.push_back(read_output_quantity(entry.as_table(), options.ranges, items.back()));
    }
  } else {
    // The root's mean and pulse pressure and mean WSS at its midpoint, and every terminal's outflow.
    for (Quantity q : {Quantity::kPMean, Quantity::kPPulse, Quantity::kWssMean})
      outputs.push_back({0, Location::kMid, q});
    for (int id : network.terminal_ids()) outputs.push_back({id, Location::kDist, Quantity::kQMean});
    items.assign(outputs.size(), "default outputs");
  }
  check_against_network(network, ranges, outputs, items, options.ranges);
  check_ranges_within_bounds(params, ranges, options.ranges);
  std::vector<ParameterKey> keys;
  std::vector<double> centre;
  for (const ParameterRange& range : ranges) {
    keys.push_back(range.key);
    centre.push_back(range.value_at(0.5));
  }
  SolverModel model(network, params, options.params, solver::read_inflow_samples(options.inflow),
                    options.inflow, keys, outputs);
  // One Δt for every run (the finest any corner of the box needs), so that samples differ by their
  // parameters only.
  model.settings().min_steps_per_period = steps_for_ranges(model, ranges, centre);
  model.settings().fixed_periods = options.periods;

  SensitivitySettings settings;
  settings.method = options.method;
  settings.samples = options.samples;
  settings.bootstrap = options.bootstrap;
  settings.levels = options.levels;
  settings.seed = static_cast<std::uint64_t>(options.seed);
  settings.threads = options.threads;
  const std::size_t k = ranges.size();
  const std::size_t n_runs = static_cast<std::size_t>(options.samples) *
                             (options.method == SensitivityMethod::kSobol ? k + 2 : k + 1);
  Progress::note("sensitivity: " + std::to_string(n_runs) + " solver runs over " +
                 std::to_string(session.size()) + " process(es), " +
                 std::to_string(*model.settings().min_steps_per_period) + " steps per period");
  const SensitivityResult result = run_sensitivity(model, ranges, settings, session);
  if (session.rank() != 0) return;
  const std::vector<std::filesystem::path> written = write_sensitivity(options.output, result);

  StageRecord record;
  record.stage = "sensitivity";
  record.options = options_to_json(options);
  std::vector<std::filesystem::path> inputs = {options.params, options.inflow, options.ranges};
  if (std::filesystem::is_regular_file(options.network)) inputs.push_back(options.network);
  record.input_sha256 = hash_inputs(inputs);
  for (const auto& p : written)
    record.outputs.push_back(std::filesystem::relative(p, options.output).string());
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  record.wall_time_s = wall_s;
  record_standalone_stage(options.output, record);
  std::fprintf(stderr, "sensitivity: %zu runs in %.2f s (%.3g runs/s) on %d process(es)\n", n_runs, wall_s,
               static_cast<double>(n_runs) / wall_s, session.size());
}

}  // namespace hepaflow::inference
