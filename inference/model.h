// What calibration and sensitivity analysis evaluate: a model mapping the values of its parameters to
// a vector of named outputs. The solver is one such model (SolverModel: the network, the parameter
// file with some keys set from the vector, and outputs of inference/quantities.h); tests put closed-
// form functions through the same machinery.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <toml.hpp>
#include <utility>
#include <vector>

#include "graph/network.h"
#include "inference/parameter_keys.h"
#include "inference/quantities.h"
#include "solver/impulse_cache.h"
#include "solver/inflow.h"
#include "solver/parameters.h"
#include "solver/simulation.h"

namespace hepaflow::inference {

class Model {
 public:
  virtual ~Model() = default;
  virtual std::vector<std::string> parameter_names() const = 0;
  virtual std::vector<std::string> output_names() const = 0;
  // The outputs at parameter values `x` (one per parameter, in its own units). Must depend on `x`
  // only, and be safe to call from several threads at once.
  virtual std::vector<double> evaluate(const std::vector<double>& x) const = 0;
};

// How a SolverModel runs the solver. With fixed periods and a fixed Δt the outputs are smooth
// functions of the parameters (no jump where the periodicity test passes one period earlier or the
// automatic time step changes), which a derivative-free optimiser and finite differences need.
// With a warm start each run continues from the final state of the previous one (solver/simulation.h)
// and goes on to periodicity: its outputs then depend on the previous run's parameters too, but by
// no more than the periodicity tolerance, which a warm-started calibration tightens for that reason.
// The most periods per run that `periods` may ask for: a periodic state takes 5 to 60, so more is a
// mistyped count that would keep an optimiser or a sample running for hours.
inline constexpr int kMostPeriods = 1000;

struct SolverRunSettings {
  std::optional<int> fixed_periods;         // unset: run to periodicity (numerics tolerances)
  std::optional<int> min_steps_per_period;  // Δt from at least this many steps (more if CFL needs)
  solver::InitialState initial_state = solver::InitialState::kSteady;
  bool warm_start = false;                      // continue from the previous run's final state
  std::optional<double> periodicity_tolerance;  // overrides numerics.periodicity_tolerance
};

// The solver as a Model. Parameter j sets `keys[j]` of `base` (inference/parameter_keys.h); a key
// flow.period_s also rescales the inflow file's period.
class SolverModel : public Model {
 public:
  SolverModel(Network network, solver::SolverParameters base, std::filesystem::path params_file,
              solver::InflowSamples inflow, std::filesystem::path inflow_file, std::vector<ParameterKey> keys,
              std::vector<OutputQuantity> outputs, SolverRunSettings settings = {});

  std::vector<std::string> parameter_names() const override;
  std::vector<std::string> output_names() const override;
  std::vector<double> evaluate(const std::vector<double>& x) const override;

  // The parameters at `x`, checked (an Error names the parameter file and the key).
  solver::SolverParameters parameters_at(const std::vector<double>& x) const;
  // The whole run at `x` (with settings().warm_start, from the previous run's final state, and it
  // keeps its own for the next).
  solver::SimulationResult simulate_at(const std::vector<double>& x) const;
  // Forgets the state that the next warm-started run would continue from.
  void clear_warm_state();
  // The automatic steps per period at `x` (from the plan, no time stepping).
  int planned_steps_at(const std::vector<double>& x) const;

  const solver::SolverParameters& base() const { return base_; }
  const Network& network() const { return network_; }
  const std::vector<ParameterKey>& keys() const { return keys_; }
  const std::vector<OutputQuantity>& outputs() const { return outputs_; }
  const solver::ImpulseResponseCache& impulse_cache() const { return impulse_cache_; }
  SolverRunSettings& settings() { return settings_; }
  const SolverRunSettings& settings() const { return settings_; }

 private:
  solver::InflowWaveform inflow_for(const solver::SolverParameters& params) const;

  Network network_;
  Network network_cm_;  // the same in cm, as solver::grid_points takes it
  solver::SolverParameters base_;
  std::filesystem::path params_file_;
  solver::InflowSamples inflow_;
  std::filesystem::path inflow_file_;
  std::vector<ParameterKey> keys_;
  std::vector<OutputQuantity> outputs_;
  SolverRunSettings settings_;
  // The grid of a run: steps per period, then the points of every vessel (on the default wavelength
  // grid they depend on the wall stiffness, so a fit of k3 moves between a few grids).
  using GridKey = std::vector<int>;
  GridKey grid_key(const solver::SolverParameters& params, int n_steps_per_period) const;
  // The final state of the last run on each grid, for the next warm start on that grid. Runs on several
  // threads take turns to read and replace them; which state a run starts from then depends on their
  // order.
  // Only the kMostWarmStates grids used last keep theirs: each state is the size of the run's grid and
  // tree histories, and a fit that wanders over many grids would otherwise hold one per grid.
  static constexpr std::size_t kMostWarmStates = 4;
  struct WarmState {
    std::shared_ptr<const solver::SimulationState> state;
    long last_use = 0;
  };
  // The structured trees' impulse responses of every run so far: where the free parameters are not
  // the trees', every run after the first builds none.
  mutable solver::ImpulseResponseCache impulse_cache_;
  mutable std::mutex warm_mutex_;
  mutable std::map<GridKey, WarmState> warm_states_;
  mutable long warm_uses_ = 0;
};

// A range of one parameter: a [[free]] entry of a targets file or a [[parameter]] of a ranges file.
enum class Scale { kLog, kLinear };
inline std::array<std::pair<Scale, const char*>, 2> enum_names(Scale /*tag*/) {
  return {{{Scale::kLog, "log"}, {Scale::kLinear, "linear"}}};
}

struct ParameterRange {
  ParameterKey key;
  double min = 0.0, max = 0.0;
  Scale scale = Scale::kLog;
  std::optional<double> start;  // calibration: the start value (default: the parameter file's)

  // The value at u in [0, 1] of the scaled range (log: geometric), and back.
  double value_at(double u) const;
  double unit_of(double value) const;
};

// The steps per period for runs anywhere in the box of `ranges`: the most the automatic Δt needs at
// `x` and with each parameter at its bounds (the others at `x`). Inside the box Δt then does not
// change when the wave speed is monotonic in each parameter. A bound where the plan fails is noted.
int steps_for_ranges(const SolverModel& model, const std::vector<ParameterRange>& ranges,
                     const std::vector<double>& x);

// Reads an array of tables `array_name` ([[free]] or [[parameter]]) of `table`: key, min, max, scale
// (default log), start; an Error names `file` and the entry. At least one entry is required.
std::vector<ParameterRange> read_parameter_ranges(const toml::table& table, const std::string& array_name,
                                                  const std::filesystem::path& file);

// Reads the vessel, location and quantity of a [[target]] or [[output]] entry (the caller checks
// which other keys the entry may have).
OutputQuantity read_output_quantity(const toml::table& entry, const std::filesystem::path& file,
                                    const std::string& item);

// Checks that each range's min and max are values the parameter file could hold for its key (the
// physical bounds of solver/parameters.cpp, with the other parameters at `base`); an Error names
// `file` and the range, not the parameter file a sample would otherwise be blamed on.
void check_ranges_within_bounds(const solver::SolverParameters& base,
                                const std::vector<ParameterRange>& ranges, const std::filesystem::path& file);

// Checks that every per-vessel and per-terminal key and every output names a vessel of `network`
// (a terminal for terminals.<id>).
void check_against_network(const Network& network, const std::vector<ParameterRange>& ranges,
                           const std::vector<OutputQuantity>& outputs,
                           const std::vector<std::string>& output_items, const std::filesystem::path& file);

}  // namespace hepaflow::inference
