#include "inference/model.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"

namespace hepaflow::inference {

SolverModel::SolverModel(Network network, solver::SolverParameters base, std::filesystem::path params_file,
                         solver::InflowSamples inflow, std::filesystem::path inflow_file,
                         std::vector<ParameterKey> keys, std::vector<OutputQuantity> outputs,
                         SolverRunSettings settings)
    : network_(std::move(network)),
      network_cm_(convert_length_unit(network_, LengthUnit::kCentimetre)),
      base_(std::move(base)),
      params_file_(std::move(params_file)),
      inflow_(std::move(inflow)),
      inflow_file_(std::move(inflow_file)),
      keys_(std::move(keys)),
      outputs_(std::move(outputs)),
      settings_(settings) {}

std::vector<std::string> SolverModel::parameter_names() const {
  std::vector<std::string> names;
  for (const ParameterKey& key : keys_) names.push_back(key.text);
  return names;
}

std::vector<std::string> SolverModel::output_names() const {
  std::vector<std::string> names;
  for (const OutputQuantity& output : outputs_) names.push_back(output.name());
  return names;
}

solver::SolverParameters SolverModel::parameters_at(const std::vector<double>& x) const {
  solver::SolverParameters params = base_;
  set_parameters(params, keys_, x);
  params.check(params_file_);
  return params;
}

solver::InflowWaveform SolverModel::inflow_for(const solver::SolverParameters& params) const {
  return solver::InflowWaveform(inflow_.t_s, inflow_.q_ml_per_s, params.flow.period_s, inflow_file_,
                                "flow.period_s of " + params_file_.string() + ", or its default");
}

int SolverModel::planned_steps_at(const std::vector<double>& x) const {
  const solver::SolverParameters params = parameters_at(x);
  solver::SimulationOptions options;
  options.initial_state = settings_.initial_state;
  return solver::plan_simulation(network_, params, inflow_for(params), options).n_steps_per_period;
}

void SolverModel::clear_warm_state() {
  std::lock_guard<std::mutex> lock(warm_mutex_);
  warm_states_.clear();
}

SolverModel::GridKey SolverModel::grid_key(const solver::SolverParameters& params,
                                           int n_steps_per_period) const {
  GridKey key = {n_steps_per_period};
  for (const Vessel& vessel : network_cm_.vessels)
    key.push_back(static_cast<int>(solver::grid_points(vessel, params)));
  return key;
}

solver::SimulationResult SolverModel::simulate_at(const std::vector<double>& x) const {
  solver::SolverParameters params = parameters_at(x);
  if (settings_.periodicity_tolerance)
    params.numerics.periodicity_tolerance = *settings_.periodicity_tolerance;
  const solver::InflowWaveform inflow = inflow_for(params);
  solver::SimulationOptions options;
  options.initial_state = settings_.initial_state;
  options.fixed_periods = settings_.fixed_periods;
  options.record_point_means = false;
  options.impulse_cache = &impulse_cache_;
  int planned = 0;
  if (settings_.min_steps_per_period) {
    planned = solver::plan_simulation(network_, params, inflow, options).n_steps_per_period;
    options.n_steps_per_period = std::max(planned, *settings_.min_steps_per_period);
  }
  if (!settings_.warm_start) return solver::simulate(network_, params, inflow, options);
  if (!options.n_steps_per_period)
    planned = solver::plan_simulation(network_, params, inflow, options).n_steps_per_period;
  std::shared_ptr<const solver::SimulationState> start;
  {
    std::lock_guard<std::mutex> lock(warm_mutex_);
    const auto found = warm_states_.find(grid_key(params, options.n_steps_per_period.value_or(planned)));
    if (found != warm_states_.end()) {
      start = found->second.state;
      found->second.last_use = ++warm_uses_;
    }
  }
  options.warm_start = start.get();
  options.keep_final_state = true;
  solver::SimulationResult result = solver::simulate(network_, params, inflow, options);
  // Filed under the grid it ran on (a CFL restart or the grid fallback may have changed it).
  GridKey ran_on = {result.n_steps_per_period};
  for (const solver::VesselResult& vessel : result.vessels) ran_on.push_back(vessel.n_points);
  {
    std::lock_guard<std::mutex> lock(warm_mutex_);
    warm_states_[ran_on] = {std::make_shared<const solver::SimulationState>(std::move(*result.final_state)),
                            ++warm_uses_};
    if (warm_states_.size() > kMostWarmStates) {
      const auto oldest = std::min_element(
          warm_states_.begin(), warm_states_.end(),
          [](const auto& a, const auto& b) { return a.second.last_use < b.second.last_use; });
      warm_states_.erase(oldest);
    }
  }
  result.final_state.reset();
  return result;
}

std::vector<double> SolverModel::evaluate(const std::vector<double>& x) const {
  const solver::SimulationResult result = simulate_at(x);
  std::vector<double> values;
  values.reserve(outputs_.size());
  for (const OutputQuantity& output : outputs_) values.push_back(quantity_value(result, output));
  return values;
}

int steps_for_ranges(const SolverModel& model, const std::vector<ParameterRange>& free,
                     const std::vector<double>& x_start) {
  int steps = model.planned_steps_at(x_start);
  for (std::size_t j = 0; j < free.size(); ++j) {
    for (double bound : {free[j].min, free[j].max}) {
      std::vector<double> x = x_start;
      x[j] = bound;
      try {
        steps = std::max(steps, model.planned_steps_at(x));
      } catch (const Error& e) {
        Progress::note("no plan at " + free[j].key.text + " = " + std::to_string(bound) + ": " + e.what());
      }
    }
  }
  return steps;
}

double ParameterRange::value_at(double u) const {
  if (scale == Scale::kLog) return min * std::pow(max / min, u);
  return min + u * (max - min);
}

double ParameterRange::unit_of(double value) const {
  if (scale == Scale::kLog) return std::log(value / min) / std::log(max / min);
  return (value - min) / (max - min);
}

std::vector<ParameterRange> read_parameter_ranges(const toml::table& table, const std::string& array_name,
                                                  const std::filesystem::path& file) {
  std::vector<ParameterRange> ranges;
  const auto found = table.find(array_name);
  require(found != table.end(), file, array_name,
          "missing: give at least one [[" + array_name + "]] entry (key, min, max, scale)");
  require(found->second.is_array(), file, array_name, "must be an array of tables ([[" + array_name + "]])");
  std::size_t index = 0;
  std::set<std::string> seen;
  for (const toml::value& entry_value : found->second.as_array()) {
    const std::string item = array_name + "[" + std::to_string(index++) + "]";
    require(entry_value.is_table(), file, item, "must be a table");
    const toml::table& entry = entry_value.as_table();
    require_known_keys(entry, {"key", "min", "max", "scale", "start"}, file, item);
    for (const char* needed : {"key", "min", "max"}) {
      require(entry.count(needed) == 1, file, item + "." + needed, "missing");
    }
    ParameterRange range;
    const std::string key = options_detail::toml_to<std::string>(entry.at("key"), file, item + ".key", {});
    range.key = parse_parameter_key(key, file, item + ".key");
    require(seen.insert(key).second, file, item + ".key", "parameter key '" + key + "' is given twice");
    range.min = options_detail::toml_to<double>(entry.at("min"), file, item + ".min", {});
    range.max = options_detail::toml_to<double>(entry.at("max"), file, item + ".max", {});
    if (entry.count("scale") == 1)
      range.scale = options_detail::toml_to<Scale>(entry.at("scale"), file, item + ".scale", {});
    if (entry.count("start") == 1)
      range.start = options_detail::toml_to<double>(entry.at("start"), file, item + ".start", {});
    require(std::isfinite(range.min) && std::isfinite(range.max) && range.min < range.max, file, item,
            "min and max must be finite with min < max");
    require(range.scale == Scale::kLinear || range.min > 0.0, file, item + ".min",
            "must be positive for scale = \"log\"");
    require(!range.start || (*range.start >= range.min && *range.start <= range.max), file, item + ".start",
            "must lie within [min, max]");
    ranges.push_back(range);
  }
  require(!ranges.empty(), file, array_name, "at least one entry is required");
  return ranges;
}

OutputQuantity read_output_quantity(const toml::table& entry, const std::filesystem::path& file,
                                    const std::string& item) {
  OutputQuantity output;
  for (const char* needed : {"vessel", "location", "quantity"}) {
    require(entry.count(needed) == 1, file, item + "." + needed, "missing");
  }
  output.vessel_id = options_detail::toml_to<int>(entry.at("vessel"), file, item + ".vessel", {});
  output.location = options_detail::toml_to<Location>(entry.at("location"), file, item + ".location", {});
  output.quantity = options_detail::toml_to<Quantity>(entry.at("quantity"), file, item + ".quantity", {});
  return output;
}

void check_ranges_within_bounds(const solver::SolverParameters& base,
                                const std::vector<ParameterRange>& ranges,
                                const std::filesystem::path& file) {
  for (const ParameterRange& range : ranges) {
    for (const auto& [bound_name, bound] : {std::pair{"min", range.min}, std::pair{"max", range.max}}) {
      solver::SolverParameters params = base;
      set_parameter(params, range.key, bound);
      try {
        params.check("");
      } catch (const Error& e) {
        // Only the key's own bound: a constraint between keys (min_periods <= max_periods) may hold at
        // the bound for the values the run will have, and is checked per sample.
        if (e.item() != range.key.text) continue;
        throw Error(file, range.key.text + " " + bound_name, format_number(bound) + ": " + e.problem());
      }
    }
  }
}

void check_against_network(const Network& network, const std::vector<ParameterRange>& ranges,
                           const std::vector<OutputQuantity>& outputs,
                           const std::vector<std::string>& output_items, const std::filesystem::path& file) {
  const int n_vessels = static_cast<int>(network.vessels.size());
  for (const ParameterRange& range : ranges) {
    if (!range.key.is_override()) continue;
    require(range.key.id < n_vessels, file, range.key.text,
            "vessel " + std::to_string(range.key.id) + " is not a vessel of the network");
    require(range.key.section != "terminals" ||
                network.vessels[static_cast<std::size_t>(range.key.id)].is_terminal(),
            file, range.key.text,
            "vessel " + std::to_string(range.key.id) + " is not a terminal of the network");
  }
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    require(outputs[k].vessel_id >= 0 && outputs[k].vessel_id < n_vessels, file, output_items[k] + ".vessel",
            "vessel " + std::to_string(outputs[k].vessel_id) + " is not a vessel of the network (it has " +
                std::to_string(n_vessels) + ")");
  }
}

}  // namespace hepaflow::inference
