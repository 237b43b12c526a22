// The time loop of the 1D network solver: set up the grid of every vessel, then per step the
// Lax–Wendroff interior (solver/lax_wendroff.h), the inflow, the junctions (solver/junction.h) and the
// outlets (solver/outlets.h), guarded against NaN, non-positive areas and CFL violations; periods
// are repeated until the inlet pressure repeats to a tolerance and the network stores next to
// nothing of the inflow over a period, and the last period is the result.
// CGS units inside (pressure dyn/cm^2, flow cm^3/s, area cm^2, shear stress dyn/cm^2).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "graph/network.h"
#include "solver/impulse_cache.h"
#include "solver/inflow.h"
#include "solver/outlets.h"
#include "solver/parameters.h"

namespace hepaflow::solver {

enum class InitialState {
  kRest,    // q = 0, A = A0 (p = p0) everywhere
  kSteady,  // the steady flow of the mean inflow through the network's resistances (faster to periodic)
};

// The whole state of a run at the end of its last step, from which another run can continue (warm
// start): per vessel p and q at every grid point, each outlet's state (RCR capacitor,
// structured-tree past flows), each junction's last pressure, and the clock. A run is a whole number of
// periods, so the state is always at the start of an inflow period (phase 0); the clock only keeps the
// inflow's sampling times those of one continuous run. Its size is that of the grid and the outlets'
// histories (N−1 flows per structured tree), not of the recorded series.
struct SimulationState {
  // The grid it belongs to: a run continues from it only on the same one (see SimulationOptions).
  int n_steps_per_period = 0;
  double dt_s = 0.0;
  std::vector<int> n_points;  // per vessel
  // Per vessel, per grid point: p (dyn/cm^2) and q (cm^3/s). Pressure, not area: the continuing run
  // takes its areas from its own wall law, so a change of stiffness between the runs is no jump of
  // the pressure (which would start a transient many pulses large).
  std::vector<std::vector<double>> pressure, flow;
  // The steady state of the mean inflow for the state's parameters (flow per vessel, pressure at its
  // ends, the outlets' capacitor pressures). A run of other parameters continues from the state's
  // deviations from it, added to its own steady state: the mean, which its resistances fix, is then
  // right from the start, and only the pulsatile part is carried over.
  std::vector<double> steady_flow, steady_p_prox, steady_p_dist;
  std::vector<double> steady_capacitor_pressure;  // per outlet, dyn/cm^2 (RCR; 0 otherwise)
  std::vector<int> outlet_vessels;                // ids of the vessels with an outlet, ascending
  std::vector<OutletState> outlets;               // in the order of outlet_vessels
  // Per junction (parents in id order): its last two pressures, dyn/cm^2.
  std::vector<std::array<double, 2>> junction_pressure;
  long step_idx = 0;  // steps since t = 0 of the first run of the chain
};

struct SimulationOptions {
  InitialState initial_state = InitialState::kSteady;  // state at t = 0 (without a usable warm start)
  // Warm start: continue from the final state of an earlier run (SimulationResult::final_state),
  // typically of other parameter values, instead of `initial_state`. Used only on the same grid: the
  // same vessels with the same point counts, the same steps per period and Δt, the same outlet kinds.
  // Otherwise it is ignored, the run starts from `initial_state`, and SimulationResult::warm_start
  // says why (a CFL restart or the grid fallback changes the grid, so these can always happen).
  const SimulationState* warm_start = nullptr;
  bool keep_final_state = false;          // fill SimulationResult::final_state
  std::optional<int> fixed_periods;       // run exactly this many periods, no periodicity test
  std::optional<int> n_steps_per_period;  // override the automatic T/Δt (must satisfy CFL)
  bool naive_convolution = false;         // structured trees: the O(N)-per-step reference form
  // Structured trees' impulse responses shared with other runs (solver/impulse_cache.h; not owned):
  // an ensemble's runs whose trees do not change build them once. The results are the same bits.
  ImpulseResponseCache* impulse_cache = nullptr;
  bool record_point_means = true;  // mean p, q, WSS at every grid point (for results.vtp)
  // The recorded time series keep every k-th step, k the smallest giving at most this many samples
  // per period: memory then grows with the network, not with the number of steps.
  int max_samples_per_period = 2048;
  // A CFL violation during the run restarts it with a Δt small enough for the speed met, at most
  // this many times, before it is an Error.
  int max_cfl_restarts = 3;
  // A run on the wavelength grid that fails (NaN, supercritical flow, a blow-up) is made again on the
  // uniform grid of numerics.points_per_cm, once, with a warning in the plan.
  bool grid_fallback = true;
};

// Time series of one point over the last period, sampled at t_k = k·sample_dt_s from its start.
struct PointSeries {
  std::vector<double> p, q, a, wss;  // dyn/cm^2, cm^3/s, cm^2, dyn/cm^2
};

struct VesselResult {
  int id = 0;
  double length_cm = 0.0;
  int n_points = 0;
  std::array<PointSeries, 3> series;             // proximal (x = 0), mid (x = L/2), distal (x = L)
  std::vector<double> mean_p, mean_q, mean_wss;  // per grid point over the last period
  // Means over the steps of the last period of the flows through the two ends (each step's
  // (q^n + q^{n+1})/2), cm^3/s, and the change of the vessel's volume over that period, cm^3:
  // mean_q_in − mean_q_out = ΔV/T to round-off, whatever the periodicity.
  double mean_q_in = 0.0, mean_q_out = 0.0, volume_change_cm3 = 0.0;
};

// The network's balance over the last period, cm^3/s: inflow at the root, outflow summed over the
// terminals, and the rate at which the vessels stored volume. inflow − outflow − storage is round-off.
struct MassBalance {
  double inflow = 0.0, outflow = 0.0, storage = 0.0;
  // |outflow/inflow − 1|, the figure that a periodic state must bring to round-off.
  double relative_imbalance() const;
};

struct SimulationTimings {
  double setup_s = 0.0;      // grid, steady state, outlets (structured-tree impulse responses)
  double interior_s = 0.0;   // Lax–Wendroff steps
  double junctions_s = 0.0;  // junction Newton solves
  double outlets_s = 0.0;    // outlet conditions, including the structured-tree convolutions
  double other_s = 0.0;      // inflow, end volumes, guards, recording
};

// What a run will cost and what its steady state looks like, known before any time step: the
// grid, Δt, the smallest vessel, the memory it will hold, the steady pressures of the mean inflow
// through the network's resistances, and warnings where those look wrong.
struct SimulationPlan {
  int n_vessels = 0, n_terminals = 0;
  long n_points = 0;
  double dt_s = 0.0;
  int n_steps_per_period = 0;
  int sample_stride = 1;  // recorded series keep every sample_stride-th step
  int shortest_vessel = 0;
  double shortest_length_cm = 0.0, shortest_radius_cm = 0.0;
  double memory_bytes = 0.0;                                // estimate of what the run holds
  double steady_inlet_pressure_mmHg = 0.0;                  // root inlet, at the mean inflow
  double steady_min_pressure_mmHg = 0.0;                    // lowest end pressure of any vessel
  int fastest_vessel = 0;                                   // the vessel nearest to critical flow
  double steady_speed_ratio = 0.0, peak_speed_ratio = 0.0;  // its |u|/c at the mean and peak inflow
  std::vector<std::string> warnings;
  // The report printed by `solve` before time stepping, one line per item.
  std::vector<std::string> describe() const;
};

// Grid, time step and steady state of a run; an Error naming the vessel if the case cannot be stable
// (its steady flow reaches the wave speed, or its steady pressure has no area under the wall law).
SimulationPlan plan_simulation(const Network& network, const SolverParameters& params,
                               const InflowWaveform& inflow, const SimulationOptions& options = {});

// The part of the plan known before any inflow: the grid, Δt as the CFL condition sets it at the
// reference state (a flowing inflow only shortens it: more steps), and the memory estimate with that
// Δt; no steady state, no warnings. An Error (naming no file) for a grid beyond
// numerics.max_grid_points or more steps per period than any machine runs; the memory limit is the
// caller's to judge. For `check`, which has a network and perhaps parameters but no inflow.
SimulationPlan plan_grid(const Network& network, const SolverParameters& params,
                         const SimulationOptions& options = {});

struct SimulationResult {
  SimulationPlan plan;
  double dt_s = 0.0;
  int n_steps_per_period = 0;
  double sample_dt_s = 0.0;  // spacing of the recorded series (a whole number of steps)
  int n_periods = 0;
  int n_cfl_restarts = 0;                        // runs restarted with a smaller Δt
  double periodicity_error = 0.0;                // of the last period (see NumericsParameters)
  std::vector<double> periodicity_history;       // per period from the second
  std::vector<VesselResult> vessels;             // by vessel id
  MassBalance mass_balance;                      // of the last period
  std::vector<double> outlet_steady_resistance;  // per vessel (0 for non-terminals), dyn·s/cm^5
  std::vector<int> max_junction_iterations;      // per vessel with children: the most Newton iterations
  SimulationTimings timings;
  double wall_time_s = 0.0;
  // How the run started: "" without a warm start, "warm" when it continued from one, otherwise the
  // reason it was ignored ("ignored: ...").
  std::string warm_start;
  std::optional<SimulationState> final_state;  // with SimulationOptions::keep_final_state
};

// The grid points of a vessel (lengths in cm): grid = wavelength gives Δx ≤ c0·T/(K·m) (c0 the
// vessel's slowest reference wave speed sqrt(f/(2ρ)), K harmonics, m points per wavelength), so that
// with Δt = cfl·min(Δx/c0) the Courant number is about the same in every vessel; grid = points_per_cm
// gives round(L·points_per_cm) intervals. At least min_points, and odd so that the midpoint is a grid
// point. A double, so that a mistyped resolution is counted before it overflows.
double grid_points(const Vessel& vessel_cm, const SolverParameters& params);

// Runs the network (any length unit) with the parameters and inflow. Errors name the vessel or
// junction and the time (NaN, non-positive area, CFL, non-convergence) or say that periodicity was
// not reached within max_periods.
SimulationResult simulate(const Network& network, const SolverParameters& params,
                          const InflowWaveform& inflow, const SimulationOptions& options = {});

// Wall shear stress (dyn/cm^2, signed with q) from the velocity profile: Stokes: the core velocity ū
// solves q = ū·π(R² − Rδ + δ²/3) (flat core, linear layer of thickness δ ≤ R), τ = μū/δ; power law:
// τ = μ(γ+2)·(q/A)/R. R = sqrt(A/π).
double wall_shear_stress(const SolverParameters& params, double area, double q);

// The Stokes layer thickness δ = sqrt(νT/2π), cm.
double stokes_layer_cm(const SolverParameters& params);

}  // namespace hepaflow::solver
