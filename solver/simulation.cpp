#include "solver/simulation.h"

#include <omp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>

#include "pipeline/error.h"
#include "pipeline/progress.h"
#include "solver/boundary.h"
#include "solver/junction.h"
#include "solver/lax_wendroff.h"
#include "solver/model.h"
#include "solver/outlets.h"
#include "solver/structured_tree.h"

namespace hepaflow::solver {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

[[noreturn]] void fail(int vessel_id, double t_s, const std::string& problem) {
  throw Error("", "vessel " + std::to_string(vessel_id), problem + " at t = " + std::to_string(t_s) + " s");
}

}  // namespace

double grid_points(const Vessel& vessel_cm, const SolverParameters& params) {
  const NumericsParameters& num = params.numerics;
  double n_intervals = std::round(vessel_cm.length * num.points_per_cm);
  if (num.grid == GridSpacing::kWavelength) {
    // The stiffness laws are monotone in r0, so the slowest reference wave speed is at one end.
    const WallParameters& wall = params.wall_of(vessel_cm.id);
    const double f = std::min(wall.stiffness(vessel_cm.radius_in), wall.stiffness(vessel_cm.radius_out));
    const double c0 = std::sqrt(f / (2.0 * params.blood.density_g_per_cm3));
    const double dx_max = c0 * params.flow.period_s / (num.harmonics * num.points_per_wavelength);
    n_intervals = std::ceil(vessel_cm.length / dx_max - 1e-9);
    // A tapered vessel's characteristics cross a changing r0 between neighbours: the boundary values
    // at its ends stay consistent only while r0 changes little per interval (r0 is linear in x, so
    // the relative change is largest at the narrow end).
    const double taper = std::abs(vessel_cm.radius_out - vessel_cm.radius_in) /
                         std::min(vessel_cm.radius_in, vessel_cm.radius_out);
    if (num.max_taper_per_interval > 0.0) {
      n_intervals = std::max(n_intervals, std::ceil(taper / num.max_taper_per_interval - 1e-9));
    }
  }
  double n = std::max(static_cast<double>(num.min_points), n_intervals + 1.0);
  if (std::fmod(n, 2.0) == 0.0) n += 1.0;
  return n;
}

namespace {

VesselModel make_vessel(const Vessel& vessel, const SolverParameters& params) {
  const WallParameters& wall = params.wall_of(vessel.id);
  VesselModel v;
  v.id = vessel.id;
  v.law = wall.law;
  v.length_cm = vessel.length;
  const int n = static_cast<int>(grid_points(vessel, params));
  v.n_points = n;
  v.dx_cm = vessel.length / (n - 1);
  v.p0 = wall.p0_mmHg * kDynPerCm2PerMmHg;
  const double nu = params.blood.viscosity_g_per_cm_s / params.blood.density_g_per_cm3;
  v.stokes = params.flow.profile == VelocityProfile::kStokes;
  v.friction_coefficient = v.stokes ? 2.0 * std::sqrt(std::numbers::pi) * nu / stokes_layer_cm(params)
                                    : 2.0 * std::numbers::pi * (params.flow.gamma + 2.0) * nu;
  // Exponential taper r0(x) = r_in·(r_out/r_in)^{x/L} (Olufsen et al. 2000).
  const double log_ratio = std::log(vessel.radius_out / vessel.radius_in) / vessel.length;
  const double sqrt_pi = std::sqrt(std::numbers::pi);
  auto fill = [&](double x, double& r0, double& f, double& s0, double& g, double& dgdx, double& dfdx) {
    r0 = vessel.radius_in * std::exp(log_ratio * x);
    const double dr0dx = r0 * log_ratio;
    f = wall.stiffness(r0);
    dfdx = wall.stiffness_derivative(r0) * dr0dx;
    s0 = sqrt_pi * r0;
    const double ds0dx = sqrt_pi * dr0dx;
    g = law_g(wall.law, f, s0);
    dgdx = wall.law == WallLaw::kOlufsen ? dfdx * s0 + f * ds0dx : dfdx / s0 - f * ds0dx / (s0 * s0);
  };
  const auto un = static_cast<std::size_t>(n);
  for (auto* a : {&v.r0, &v.f, &v.s0, &v.g, &v.dgdx, &v.dfdx, &v.area, &v.flow, &v.area_next, &v.flow_next,
                  &v.flux, &v.source, &v.pressure_work}) {
    a->assign(un, 0.0);
  }
  for (auto* a : {&v.fh, &v.s0h, &v.gh, &v.dgdxh, &v.dfdxh, &v.area_half, &v.flow_half})
    a->assign(un - 1, 0.0);
  double unused = 0.0;
  for (std::size_t j = 0; j < un; ++j) {
    fill(static_cast<double>(j) * v.dx_cm, v.r0[j], v.f[j], v.s0[j], v.g[j], v.dgdx[j], v.dfdx[j]);
    if (j + 1 < un) {
      fill((static_cast<double>(j) + 0.5) * v.dx_cm, unused, v.fh[j], v.s0h[j], v.gh[j], v.dgdxh[j],
           v.dfdxh[j]);
    }
    v.area[j] = v.s0[j] * v.s0[j];
  }
  v.s0_log_step = log_ratio * v.dx_cm;
  return v;
}

// Steady pressure drop per unit flow along a vessel at its reference area (the friction term alone).
double vessel_resistance(const VesselModel& v, double rho) {
  double r = 0.0;
  for (int j = 0; j + 1 < v.n_points; ++j) {
    auto per_length = [&](int k) {
      const double a = v.s0[k] * v.s0[k];
      return v.stokes ? rho * v.friction_coefficient / (a * std::sqrt(a))
                      : rho * v.friction_coefficient / (a * a);
    };
    r += 0.5 * (per_length(j) + per_length(j + 1)) * v.dx_cm;
  }
  return r;
}

// Point recording helper: p, q, A, WSS at grid point j of the current level.
void record_point(const VesselModel& v, int j, const SolverParameters& params, PointSeries& s,
                  std::size_t m) {
  const double a = v.area[j];
  const double q = v.flow[j];
  s.p[m] = v.pressure(j, a);
  s.q[m] = q;
  s.a[m] = a;
  s.wss[m] = wall_shear_stress(params, a, q);
}

// The volume of a vessel, cm^3: the trapezoidal sum over its grid, the measure that the interior
// update and conserve_end_volumes keep exactly.
double vessel_volume(const VesselModel& v) {
  double sum = 0.0;
  for (int j = 0; j < v.n_points; ++j) sum += v.area[static_cast<std::size_t>(j)];
  sum -= 0.5 * (v.area.front() + v.area.back());
  return sum * v.dx_cm;
}

std::vector<VesselModel> build_vessels(const Network& network, const SolverParameters& params) {
  std::vector<VesselModel> vessels;
  vessels.reserve(network.vessels.size());
  for (const Vessel& vessel : network.vessels) vessels.push_back(make_vessel(vessel, params));
  return vessels;
}

// The steady flow of the mean inflow through the network's resistances (vessels by Poiseuille-like
// friction at their reference areas, outlets at zero frequency), cm^3/s and dyn/cm^2 at both ends.
struct SteadyState {
  std::vector<double> flow, p_prox, p_dist, r_vessel, r_outlet;
};

SteadyState steady_state(const Network& network, const std::vector<VesselModel>& vessels,
                         const SolverParameters& params, double q_inflow) {
  const double rho = params.blood.density_g_per_cm3;
  const auto n = network.vessels.size();
  SteadyState s;
  s.flow.assign(n, 0.0);
  s.p_prox.assign(n, 0.0);
  s.p_dist.assign(n, 0.0);
  s.r_vessel.assign(n, 0.0);
  s.r_outlet.assign(n, 0.0);
  std::vector<double> r_subtree(n, 0.0), p_ref(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) s.r_vessel[i] = vessel_resistance(vessels[i], rho);
  for (const Vessel& vessel : network.vessels) {
    if (!vessel.is_terminal()) continue;
    const auto i = static_cast<std::size_t>(vessel.id);
    const OutletParameters& outlet = params.outlet_of(vessel.id);
    try {
      s.r_outlet[i] = outlet_steady_resistance(outlet, params, vessel.radius_out);
    } catch (const Error& e) {
      throw Error(e, "outlet of vessel " + std::to_string(vessel.id));
    }
    p_ref[i] = outlet_reference_pressure(outlet, params);
  }
  // Ids are ordered parents first, so a reverse sweep meets every daughter before its parent.
  auto children_conductance = [&](const Vessel& vessel) {
    double conductance = 0.0;
    for (int child : vessel.children) conductance += 1.0 / r_subtree[static_cast<std::size_t>(child)];
    return conductance;
  };
  for (std::size_t k = n; k-- > 0;) {
    const Vessel& vessel = network.vessels[k];
    r_subtree[k] =
        s.r_vessel[k] + (vessel.is_terminal() ? s.r_outlet[k] : 1.0 / children_conductance(vessel));
  }
  s.flow[0] = q_inflow;
  for (const Vessel& vessel : network.vessels) {
    if (vessel.is_terminal()) continue;
    const double conductance = children_conductance(vessel);
    for (int child : vessel.children) {
      const auto c = static_cast<std::size_t>(child);
      s.flow[c] = s.flow[static_cast<std::size_t>(vessel.id)] / r_subtree[c] / conductance;
    }
  }
  for (std::size_t k = n; k-- > 0;) {
    const Vessel& vessel = network.vessels[k];
    if (vessel.is_terminal()) {
      s.p_dist[k] = p_ref[k] + s.flow[k] * s.r_outlet[k];
    } else {
      double sum = 0.0;
      for (int child : vessel.children) sum += s.p_prox[static_cast<std::size_t>(child)];
      s.p_dist[k] = sum / static_cast<double>(vessel.children.size());
    }
    s.p_prox[k] = s.p_dist[k] + s.flow[k] * s.r_vessel[k];
  }
  return s;
}

template <class... Numbers>
std::string format(const char* pattern, Numbers... numbers) {
  char buffer[1024];
  std::snprintf(buffer, sizeof buffer, pattern, numbers...);
  return buffer;
}

// What a run holds besides its arrays, per vessel: the headers and heap blocks of VesselModel's 20 and
// VesselResult's 15 arrays, the network's vessel, its outlet and junction (about 1.5 kB measured).
constexpr double kBytesPerVessel = 2e3;

// Bytes a run holds (SimulationPlan::memory_bytes), counted before anything is allocated: per grid
// point the 13 point and 7 half-point arrays of VesselModel and the 3 period means; per vessel the
// 3 × 4 recorded series and kBytesPerVessel; per outlet what it holds through the run (a structured
// tree's impulse response, convolution spectra, history and FFTW plans: solver/outlets.h) and, when
// the run keeps its final state, that state's copy of the grid and of the outlets' histories; and
// the set-up of as many outlets at once as threads build them (build_outlets).
double estimate_memory_bytes(const Network& network, const SolverParameters& params,
                             const SimulationOptions& options, long n_points, int n_steps, int n_samples) {
  const auto n_vessels = static_cast<double>(network.vessels.size());
  double bytes = 8.0 * (23.0 * static_cast<double>(n_points) + 12.0 * n_vessels * n_samples) +
                 kBytesPerVessel * n_vessels;
  if (options.keep_final_state) bytes += 8.0 * 2.0 * static_cast<double>(n_points);
  double largest_setup = 0.0;
  for (const Vessel& vessel : network.vessels) {
    if (!vessel.is_terminal()) continue;
    const OutletParameters& outlet = params.outlet_of(vessel.id);
    const OutletMemory memory =
        outlet_memory(outlet, params, vessel.radius_out, n_steps, options.naive_convolution);
    bytes += memory.held_bytes;
    largest_setup = std::max(largest_setup, memory.setup_bytes);
    if (options.keep_final_state && outlet.kind == OutletKind::kStructuredTree) bytes += 8.0 * (n_steps - 1);
  }
  return bytes + largest_setup * omp_get_max_threads();
}

// The bytes this process may still map under its address-space limit (ulimit -v), which the run's
// allocations must fit in: beyond it they fail inside FFTW or the structured trees' set-up (an abort,
// not an error message). Infinite without a limit.
double address_space_left_bytes() {
  rlimit limit{};
  if (getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY)
    return std::numeric_limits<double>::infinity();
  double mapped_pages = 0.0;  // the first field of statm: the whole address space, in pages
  std::ifstream("/proc/self/statm") >> mapped_pages;
  return static_cast<double>(limit.rlim_cur) - mapped_pages * static_cast<double>(sysconf(_SC_PAGESIZE));
}

// The thresholds of the plan's warnings: steady pressures outside [0, 150] mmHg are not those of any
// vessel of the liver (portal venous ~5–20 mmHg, hepatic arterial ~60–120 mmHg), and flows above
// half the wave speed at the inflow's peak come close to where no subcritical solution exists.
constexpr double kHighestPlausiblePressureMmHg = 150.0;
constexpr double kLowestPlausiblePressureMmHg = 0.0;
constexpr double kWarnSpeedRatio = 0.5;

// --- the plan ---

// A terminal at or below its structured tree's r_min gets a tree of one segment ending in Z = 0: a
// much lower impedance than its neighbours', which a user seldom means (an r_min in mm, say).
void add_single_segment_tree_warnings(const Network& network, const SolverParameters& params,
                                      SimulationPlan& plan) {
  for (const Vessel& vessel : network.vessels) {
    if (!vessel.is_terminal()) continue;
    const OutletParameters& outlet = params.outlet_of(vessel.id);
    if (outlet.kind != OutletKind::kStructuredTree || outlet.tree.r_min_cm < vessel.radius_out) continue;
    plan.warnings.push_back("outlet of vessel " + std::to_string(vessel.id) + ": r_min (" +
                            format("%.3g", outlet.tree.r_min_cm) + " cm) is not below the outlet radius (" +
                            format("%.3g", vessel.radius_out) +
                            " cm): its structured tree is a single segment ending in zero impedance");
  }
}

// The grid size, counted before any vessel is built (a vessel's arrays are allocated with it).
void check_grid_size(const Network& network, const SolverParameters& params) {
  const NumericsParameters& num = params.numerics;
  double n_points = 0.0;
  for (const Vessel& vessel : network.vessels) n_points += grid_points(vessel, params);
  if (!(n_points <= num.max_grid_points)) {
    throw Error(
        "", "numerics.max_grid_points",
        "the grid would have " + format("%.3g", n_points) + " points over " +
            std::to_string(network.vessels.size()) + " vessels, more than the limit " +
            format("%.3g", num.max_grid_points) +
            "; coarsen the grid (numerics.points_per_wavelength, points_per_cm or min_points) or raise "
            "the limit");
  }
}

// The run's memory estimate against numerics.max_memory_mb and against what the process may still
// allocate; an Error with the estimate and what it is made of.
void check_memory(const SimulationPlan& plan, const NumericsParameters& num) {
  const std::string estimate = "the run would hold about " + format("%.0f", plan.memory_bytes / 1e6) +
                               " MB (" + std::to_string(plan.n_points) + " grid points, " +
                               std::to_string(plan.n_vessels) + " vessels, " +
                               std::to_string(plan.n_terminals) + " outlets, " +
                               std::to_string(plan.n_steps_per_period) + " steps per period)";
  if (!(plan.memory_bytes <= num.max_memory_mb * 1e6)) {
    throw Error("", "numerics.max_memory_mb",
                estimate + ", more than the limit " + format("%.0f", num.max_memory_mb) +
                    " MB; coarsen the grid or raise the limit");
  }
  const double left_bytes = address_space_left_bytes();
  if (!(plan.memory_bytes <= left_bytes)) {
    throw Error("", "memory estimate",
                estimate + ", more than the " + format("%.0f", std::max(0.0, left_bytes) / 1e6) +
                    " MB this process may still allocate under its address-space limit (ulimit -v); "
                    "use fewer outlets or a coarser grid, or raise the limit");
  }
}

// The vessel and grid-point counts and the shortest vessel.
void count_grid(const Network& network, const std::vector<VesselModel>& vessels, SimulationPlan& plan) {
  plan.n_vessels = static_cast<int>(vessels.size());
  plan.n_terminals = static_cast<int>(network.terminal_ids().size());
  for (const VesselModel& v : vessels) {
    plan.n_points += v.n_points;
    if (v.id == 0 || v.length_cm < plan.shortest_length_cm) {
      plan.shortest_vessel = v.id;
      plan.shortest_length_cm = v.length_cm;
      plan.shortest_radius_cm = std::min(v.r0.front(), v.r0.back());
    }
  }
}

// The inflow's peak over its mean magnitude, at least 1: how much faster than in the steady state of
// the mean inflow the flow may become.
double inflow_peak_factor(const InflowWaveform& inflow) {
  double factor = 1.0;
  if (std::abs(inflow.mean()) > 0.0)
    factor = std::max(1.0, inflow.peak_magnitude() / std::abs(inflow.mean()));
  return factor;
}

struct EndSpeeds {
  double flow_speed = 0.0;  // |u|, cm/s
  double wave_speed = 0.0;  // c, cm/s
};

// |u| and c at grid point j of a vessel at steady pressure p and flow q; an Error naming the vessel if
// the wall law has no area for p or the flow is not subcritical there.
EndSpeeds steady_speeds(const VesselModel& v, int j, double p, double q, double rho) {
  const double a =
      law_area(v.law, v.f[static_cast<std::size_t>(j)], v.s0[static_cast<std::size_t>(j)], v.p0, p);
  require(a > 0.0, "", "vessel " + std::to_string(v.id),
          format("the steady pressure of the mean inflow, %.4g mmHg, has no area under the wall law "
                 "(the vessel would burst or collapse): lower the inflow or raise the outlets' resistance",
                 p / kDynPerCm2PerMmHg));
  const double speed = std::abs(q / a);
  const double c = v.wave_speed(j, a, rho);
  require(speed < c, "", "vessel " + std::to_string(v.id),
          format("the mean inflow's steady flow of %.4g mL/s moves at |u| = %.4g cm/s, beyond the wave "
                 "speed c = %.4g cm/s of a vessel of radius %.3g cm: no subcritical (stable) solution "
                 "exists; the inflow is too large for it or its outlets too little resistant",
                 q, speed, c, v.r0[static_cast<std::size_t>(j)]));
  return {speed, c};
}

// Records the steady state's pressures and speeds at both ends of every vessel in the plan, and
// returns the largest Δt for which the speeds estimated at the inflow's peak keep the ends' Courant
// number below 0.9.
double check_steady_state(const std::vector<VesselModel>& vessels, const SteadyState& steady,
                          const SolverParameters& params, double peak_factor, SimulationPlan& plan) {
  const double rho = params.blood.density_g_per_cm3;
  double dt_peak = params.flow.period_s;
  plan.steady_inlet_pressure_mmHg = steady.p_prox[0] / kDynPerCm2PerMmHg;
  plan.steady_min_pressure_mmHg = plan.steady_inlet_pressure_mmHg;
  for (std::size_t k = 0; k < vessels.size(); ++k) {
    const VesselModel& v = vessels[k];
    for (int j : {0, v.n_points - 1}) {
      const double p = j == 0 ? steady.p_prox[k] : steady.p_dist[k];
      plan.steady_min_pressure_mmHg = std::min(plan.steady_min_pressure_mmHg, p / kDynPerCm2PerMmHg);
      const EndSpeeds s = steady_speeds(v, j, p, steady.flow[k], rho);
      if (s.flow_speed / s.wave_speed > plan.steady_speed_ratio) {
        plan.steady_speed_ratio = s.flow_speed / s.wave_speed;
        plan.fastest_vessel = v.id;
      }
      // At the peak the area is larger too, but the speed scales with the flow to first order.
      dt_peak = std::min(dt_peak, 0.9 * v.dx_cm / (s.wave_speed + peak_factor * s.flow_speed));
    }
  }
  plan.peak_speed_ratio = plan.steady_speed_ratio * peak_factor;
  return dt_peak;
}

void add_plausibility_warnings(SimulationPlan& plan) {
  if (plan.peak_speed_ratio >= kWarnSpeedRatio) {
    plan.warnings.push_back(
        "vessel " + std::to_string(plan.fastest_vessel) +
        format(" reaches |u|/c = %.2f at the inflow's peak (%.2f at the mean): near critical "
               "flow the run may stop; check the inflow against the network's size",
               plan.peak_speed_ratio, plan.steady_speed_ratio));
  }
  if (plan.steady_inlet_pressure_mmHg > kHighestPlausiblePressureMmHg) {
    plan.warnings.push_back(
        format("the steady inlet pressure, %.1f mmHg, is above %.0f mmHg: the outlets' "
               "resistance or the inflow is likely wrong for this network",
               plan.steady_inlet_pressure_mmHg, kHighestPlausiblePressureMmHg));
  }
  if (plan.steady_min_pressure_mmHg < kLowestPlausiblePressureMmHg) {
    plan.warnings.push_back(
        format("a steady pressure falls to %.1f mmHg, below %.0f mmHg: the network's "
               "resistance is too high for the inflow (vessels too narrow or too long?)",
               plan.steady_min_pressure_mmHg, kLowestPlausiblePressureMmHg));
  }
}

// The fewest steps per period for which Δt = T/steps meets the CFL number at the reference wave speed
// c0 = sqrt(f/(2ρ)) of every grid point and is at most dt_peak.
int cfl_steps_per_period(const std::vector<VesselModel>& vessels, const SolverParameters& params,
                         double dt_peak) {
  const double rho = params.blood.density_g_per_cm3;
  double dt_max = dt_peak;
  for (const VesselModel& v : vessels) {
    for (int j = 0; j < v.n_points; ++j)
      dt_max = std::min(
          dt_max, params.numerics.cfl * v.dx_cm / std::sqrt(v.f[static_cast<std::size_t>(j)] / (2.0 * rho)));
  }
  const double n_steps = std::ceil(params.flow.period_s / dt_max - 1e-9);
  // Past this a period takes days on any machine: the grid or the wave speed is wrong, not the budget.
  constexpr double kMostStepsPerPeriod = 1e8;
  if (!(n_steps <= kMostStepsPerPeriod)) {
    throw Error("", "numerics.cfl",
                "the CFL condition needs " + format("%.3g", n_steps) +
                    " time steps per period (dt = " + format("%.3g", dt_max) +
                    " s); check the shortest vessels, the grid (numerics) and the wall stiffness");
  }
  return static_cast<int>(n_steps);
}

// Steps per period (at least the CFL's, as requested), the sample stride and Δt. T/Δt is a whole
// number of steps because the structured-tree convolution samples exactly one period.
void choose_time_step(int n_steps_cfl, const SimulationOptions& options, double period_s,
                      SimulationPlan& plan) {
  int n_steps = n_steps_cfl;
  if (options.n_steps_per_period) {
    require(*options.n_steps_per_period >= n_steps,
            "the requested " + std::to_string(*options.n_steps_per_period) +
                " steps per period violate the CFL condition (at least " + std::to_string(n_steps) +
                " needed)");
    n_steps = *options.n_steps_per_period;
  }
  require(options.max_samples_per_period >= 2, "the recorded series need at least 2 samples per period");
  plan.sample_stride = (n_steps + options.max_samples_per_period - 1) / options.max_samples_per_period;
  // A whole number of strides per period, so that the samples are evenly spaced over it and their
  // plain means are the period's (more steps only lower the Courant number).
  n_steps = plan.sample_stride * ((n_steps + plan.sample_stride - 1) / plan.sample_stride);
  plan.n_steps_per_period = n_steps;
  plan.dt_s = period_s / n_steps;
}

// --- the run ---

// The balance of the period just run: the root's inflow, the terminals' outflow and the vessels'
// stored volume per period.
MassBalance network_balance(const Network& network, const std::vector<VesselResult>& vessels,
                            double period_s) {
  MassBalance balance;
  balance.inflow = vessels.front().mean_q_in;
  for (const Vessel& vessel : network.vessels) {
    const VesselResult& v = vessels[static_cast<std::size_t>(vessel.id)];
    if (vessel.is_terminal()) balance.outflow += v.mean_q_out;
    balance.storage += v.volume_change_cm3 / period_s;
  }
  return balance;
}

// Adds the time since `lap` to `total` and starts the next lap.
void add_lap(double& total, Clock::time_point& lap) {
  const Clock::time_point now = Clock::now();
  total += std::chrono::duration<double>(now - lap).count();
  lap = now;
}

// One run at the plan's Δt: set up, then periods of steps until the state is periodic. A
// CflViolation escapes it for simulate() to restart with a smaller Δt.
class Run {
 public:
  Run(const Network& network, const SolverParameters& params, const InflowWaveform& inflow,
      const SimulationOptions& options, const SimulationPlan& plan)
      : network_(network),
        params_(params),
        inflow_(inflow),
        options_(options),
        plan_(plan),
        rho_(params.blood.density_g_per_cm3),
        dt_(plan.dt_s),
        n_steps_(static_cast<std::size_t>(plan.n_steps_per_period)),
        stride_(static_cast<std::size_t>(plan.sample_stride)),
        n_samples_((n_steps_ + stride_ - 1) / stride_),
        // The per-point period means (for results.vtp) are sampled at every mean_stride_-th step,
        // about 500 samples per period: the trapezoidal mean of a smooth periodic signal converges
        // faster than any power of the sample count, and it keeps the cost of the means small
        // against the step itself.
        mean_stride_(std::max<std::size_t>(1, n_steps_ / 500)) {}
  Run(const Run&) = delete;  // the junctions point into vessels_
  Run& operator=(const Run&) = delete;

  SimulationResult execute() {
    const auto start = Clock::now();
    vessels_ = build_vessels(network_, params_);
    const bool steady = options_.initial_state == InitialState::kSteady;
    const SteadyState initial = steady_state(network_, vessels_, params_, steady ? inflow_.mean() : 0.0);
    build_outlets(initial.flow);
    set_initial_state(initial, steady);
    build_junctions();
    allocate_result();
    if (options_.warm_start || options_.keep_final_state)
      steady_ = steady ? initial : steady_state(network_, vessels_, params_, inflow_.mean());
    if (options_.warm_start) warm_start(*options_.warm_start);
    result_.timings.setup_s = seconds_since(start);
    run_to_periodicity();
    if (options_.keep_final_state) result_.final_state = final_state();
    result_.wall_time_s = seconds_since(start);
    return std::move(result_);
  }

 private:
  // The outlets' impulse responses are most of the set-up and independent of each other: built on
  // all cores (OpenMP; OMP_NUM_THREADS limits them). An error inside is carried out of the loop.
  void build_outlets(const std::vector<double>& initial_flow) {
    outlets_.resize(vessels_.size());
    result_.outlet_steady_resistance.assign(vessels_.size(), 0.0);
    const std::vector<int> terminals = network_.terminal_ids();
    std::vector<std::exception_ptr> failures(terminals.size());
#pragma omp parallel for schedule(dynamic)
    for (std::size_t t = 0; t < terminals.size(); ++t) {
      try {
        const auto i = static_cast<std::size_t>(terminals[t]);
        const Vessel& vessel = network_.vessels[i];
        outlets_[i] = std::make_unique<Outlet>(params_.outlet_of(vessel.id), params_, vessel.radius_out, dt_,
                                               plan_.n_steps_per_period, initial_flow[i],
                                               options_.naive_convolution, options_.impulse_cache);
        result_.outlet_steady_resistance[i] = outlets_[i]->steady_resistance();
      } catch (const Error& e) {
        failures[t] = std::make_exception_ptr(Error(e, "outlet of vessel " + std::to_string(terminals[t])));
      } catch (...) {
        failures[t] = std::current_exception();
      }
    }
    for (const std::exception_ptr& failure : failures) {
      if (failure) std::rethrow_exception(failure);
    }
  }

  // Every vessel at its steady state's flow and at the pressure interpolated linearly between its
  // ends' (where the wall law has an area for it), or at rest.
  void set_initial_state(const SteadyState& initial, bool steady) {
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      VesselModel& v = vessels_[k];
      for (int j = 0; j < v.n_points; ++j) {
        const auto uj = static_cast<std::size_t>(j);
        const double w = static_cast<double>(j) / (v.n_points - 1);
        const double p = steady ? (1.0 - w) * initial.p_prox[k] + w * initial.p_dist[k] : v.p0;
        const double a = law_area(v.law, v.f[uj], v.s0[uj], v.p0, p);
        v.area[uj] = a > 0.0 ? a : v.s0[uj] * v.s0[uj];
        v.flow[uj] = initial.flow[k];
      }
      v.area_next = v.area;
      v.flow_next = v.flow;
    }
  }

  void build_junctions() {
    for (const Vessel& vessel : network_.vessels) {
      if (vessel.is_terminal()) continue;
      std::vector<VesselModel*> daughters;
      for (int child : vessel.children) daughters.push_back(&vessels_[static_cast<std::size_t>(child)]);
      junctions_.emplace_back(&vessels_[static_cast<std::size_t>(vessel.id)], std::move(daughters));
      junction_vessel_.push_back(static_cast<std::size_t>(vessel.id));
    }
  }

  // Continues from `state` where it belongs to this run's grid; otherwise records why not and keeps
  // the initial state.
  void warm_start(const SimulationState& state) {
    std::string mismatch = grid_mismatch(state);
    std::vector<std::vector<double>> areas;
    if (mismatch.empty()) mismatch = areas_of_pressures(state, areas);
    if (!mismatch.empty()) {
      result_.warm_start = "ignored: " + mismatch;
      return;
    }
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      VesselModel& v = vessels_[k];
      v.area = v.area_next = areas[k];
      v.flow = v.flow_next = flows_of_state(state, k);
    }
    for (std::size_t o = 0; o < state.outlet_vessels.size(); ++o) {
      const auto k = static_cast<std::size_t>(state.outlet_vessels[o]);
      OutletState outlet = state.outlets[o];
      const double q_shift = steady_.flow[k] - state.steady_flow[k];
      for (double& q : outlet.past_flows) q += q_shift;
      outlet.q_last += q_shift;
      outlet.p_c +=
          outlets_[k]->steady_capacitor_pressure(steady_.flow[k]) - state.steady_capacitor_pressure[o];
      outlets_[k]->restore(outlet);
    }
    for (std::size_t i = 0; i < junctions_.size(); ++i)
      junctions_[i].set_pressure_guess(state.junction_pressure[i]);
    step_idx_ = state.step_idx;
    result_.warm_start = "warm";
  }

  // The steady pressure at point j of a vessel, interpolated between the steady pressures of its ends
  // as set_initial_state does.
  static double steady_pressure_at(const VesselModel& v, std::size_t j, double p_prox, double p_dist) {
    const double w = static_cast<double>(j) / (v.n_points - 1);
    return (1.0 - w) * p_prox + w * p_dist;
  }

  // The state's flows of vessel k, moved from its run's steady flow to this run's.
  std::vector<double> flows_of_state(const SimulationState& state, std::size_t k) const {
    std::vector<double> flow = state.flow[k];
    for (double& q : flow) q += steady_.flow[k] - state.steady_flow[k];
    return flow;
  }

  // The state's pressures moved from its run's steady state to this run's, and their areas under this
  // run's wall law; "" or the first point without one.
  std::string areas_of_pressures(const SimulationState& state,
                                 std::vector<std::vector<double>>& areas) const {
    areas.resize(vessels_.size());
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      const VesselModel& v = vessels_[k];
      areas[k].resize(state.pressure[k].size());
      for (std::size_t j = 0; j < areas[k].size(); ++j) {
        const double p = state.pressure[k][j] -
                         steady_pressure_at(v, j, state.steady_p_prox[k], state.steady_p_dist[k]) +
                         steady_pressure_at(v, j, steady_.p_prox[k], steady_.p_dist[k]);
        areas[k][j] = law_area(v.law, v.f[j], v.s0[j], v.p0, p);
        if (!(areas[k][j] > 0.0)) {
          return "the state's pressure " + format("%.4g mmHg", p / kDynPerCm2PerMmHg) + " at point " +
                 std::to_string(j) + " of vessel " + std::to_string(v.id) +
                 " has no area under this run's wall law";
        }
      }
    }
    return {};
  }

  // "" when `state` fits this run's grid, else what differs.
  std::string grid_mismatch(const SimulationState& state) const {
    if (state.n_points.size() != vessels_.size() || state.pressure.size() != vessels_.size() ||
        state.flow.size() != vessels_.size()) {
      return "the state has " + std::to_string(state.n_points.size()) + " vessels, the network " +
             std::to_string(vessels_.size());
    }
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      const auto n = static_cast<std::size_t>(vessels_[k].n_points);
      if (static_cast<std::size_t>(state.n_points[k]) != n || state.pressure[k].size() != n ||
          state.flow[k].size() != n) {
        return "vessel " + std::to_string(vessels_[k].id) + " has " + std::to_string(n) +
               " grid points, the state " + std::to_string(state.n_points[k]);
      }
    }
    if (state.n_steps_per_period != plan_.n_steps_per_period || std::abs(state.dt_s - dt_) > 1e-12 * dt_) {
      return "the state has " + std::to_string(state.n_steps_per_period) +
             " steps per period (dt = " + format("%.6g", state.dt_s) + " s), the run " +
             std::to_string(plan_.n_steps_per_period) + " (dt = " + format("%.6g", dt_) + " s)";
    }
    if (state.outlet_vessels != outlet_vessel_ids() || state.outlets.size() != state.outlet_vessels.size()) {
      return "the state's outlets are not at the network's terminals";
    }
    for (std::size_t o = 0; o < state.outlets.size(); ++o) {
      const Outlet& outlet = *outlets_[static_cast<std::size_t>(state.outlet_vessels[o])];
      const OutletState& saved = state.outlets[o];
      const std::size_t n_past = outlet.kind() == OutletKind::kStructuredTree
                                     ? static_cast<std::size_t>(plan_.n_steps_per_period) - 1
                                     : 0;
      if (saved.kind != outlet.kind() || saved.past_flows.size() != n_past) {
        return "the outlet of vessel " + std::to_string(state.outlet_vessels[o]) + " is of another kind";
      }
    }
    if (state.junction_pressure.size() != junctions_.size())
      return "the state's junctions are not the network's";
    if (state.steady_flow.size() != vessels_.size() || state.steady_p_prox.size() != vessels_.size() ||
        state.steady_p_dist.size() != vessels_.size() ||
        state.steady_capacitor_pressure.size() != state.outlets.size()) {
      return "the state has no steady state of its own";
    }
    return {};
  }

  std::vector<int> outlet_vessel_ids() const {
    std::vector<int> ids;
    for (std::size_t k = 0; k < outlets_.size(); ++k) {
      if (outlets_[k]) ids.push_back(vessels_[k].id);
    }
    return ids;
  }

  SimulationState final_state() const {
    SimulationState state;
    state.n_steps_per_period = plan_.n_steps_per_period;
    state.dt_s = dt_;
    for (const VesselModel& v : vessels_) {
      state.n_points.push_back(v.n_points);
      std::vector<double> pressure(v.area.size());
      for (std::size_t j = 0; j < pressure.size(); ++j)
        pressure[j] = v.pressure(static_cast<int>(j), v.area[j]);
      state.pressure.push_back(std::move(pressure));
      state.flow.push_back(v.flow);
    }
    state.steady_flow = steady_.flow;
    state.steady_p_prox = steady_.p_prox;
    state.steady_p_dist = steady_.p_dist;
    state.outlet_vessels = outlet_vessel_ids();
    for (int id : state.outlet_vessels) {
      const Outlet& outlet = *outlets_[static_cast<std::size_t>(id)];
      state.outlets.push_back(outlet.state());
      state.steady_capacitor_pressure.push_back(
          outlet.steady_capacitor_pressure(steady_.flow[static_cast<std::size_t>(id)]));
    }
    for (const Junction& junction : junctions_) state.junction_pressure.push_back(junction.pressure_guess());
    state.step_idx = step_idx_;
    return state;
  }

  void allocate_result() {
    const std::size_t n_vessels = vessels_.size();
    result_.plan = plan_;
    result_.dt_s = dt_;
    result_.n_steps_per_period = plan_.n_steps_per_period;
    result_.sample_dt_s = dt_ * static_cast<double>(stride_);
    result_.max_junction_iterations.assign(n_vessels, 0);
    result_.vessels.resize(n_vessels);
    for (std::size_t k = 0; k < n_vessels; ++k) {
      VesselResult& r = result_.vessels[k];
      r.id = vessels_[k].id;
      r.length_cm = vessels_[k].length_cm;
      r.n_points = vessels_[k].n_points;
      for (PointSeries& s : r.series) {
        for (auto* a : {&s.p, &s.q, &s.a, &s.wss}) a->assign(n_samples_, 0.0);
      }
      const auto un = static_cast<std::size_t>(vessels_[k].n_points);
      r.mean_p.assign(un, 0.0);
      r.mean_q.assign(un, 0.0);
      r.mean_wss.assign(un, 0.0);
    }
    previous_inlet_p_.assign(n_samples_, 0.0);
    volume_at_start_.assign(n_vessels, 0.0);
    for (std::size_t m = 0; m < n_steps_; m += mean_stride_) ++n_mean_samples_;
  }

  void run_to_periodicity() {
    const int max_periods = options_.fixed_periods ? *options_.fixed_periods : params_.numerics.max_periods;
    Progress progress("solve (periods)", static_cast<std::size_t>(max_periods));
    for (int period_idx = 0; period_idx < max_periods; ++period_idx) {
      start_period();
      for (std::size_t m = 0; m < n_steps_; ++m, ++step_idx_) step(m);
      finish_period();
      result_.n_periods = period_idx + 1;
      progress.advance();
      if (is_periodic(period_idx, max_periods)) break;
    }
    progress.finish();
  }

  void start_period() {
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      VesselResult& r = result_.vessels[k];
      std::fill(r.mean_p.begin(), r.mean_p.end(), 0.0);
      std::fill(r.mean_q.begin(), r.mean_q.end(), 0.0);
      std::fill(r.mean_wss.begin(), r.mean_wss.end(), 0.0);
      r.mean_q_in = r.mean_q_out = 0.0;
      volume_at_start_[k] = vessel_volume(vessels_[k]);
    }
  }

  // Step m of the period: from the level at t_m = m·Δt to the next one.
  void step(std::size_t m) {
    SimulationTimings& timings = result_.timings;
    Clock::time_point lap = Clock::now();
    record_level(m);
    const double t_new = static_cast<double>(step_idx_ + 1) * dt_;
    add_lap(timings.other_s, lap);
    for (VesselModel& v : vessels_) lax_wendroff_interior(v, dt_, rho_);
    add_lap(timings.interior_s, lap);
    apply_root_inflow(t_new);
    add_lap(timings.other_s, lap);
    solve_junctions(t_new);
    add_lap(timings.junctions_s, lap);
    apply_outlets(t_new);
    add_lap(timings.outlets_s, lap);
    advance_level(t_new);
    add_lap(timings.other_s, lap);
  }

  // The recorded series at every stride_-th step, the per-point means at every mean_stride_-th.
  void record_level(std::size_t m) {
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      const VesselModel& v = vessels_[k];
      VesselResult& r = result_.vessels[k];
      if (m % stride_ == 0) {
        record_point(v, 0, params_, r.series[0], m / stride_);
        record_point(v, (v.n_points - 1) / 2, params_, r.series[1], m / stride_);
        record_point(v, v.n_points - 1, params_, r.series[2], m / stride_);
      }
      if (options_.record_point_means && m % mean_stride_ == 0) {
        for (int j = 0; j < v.n_points; ++j) {
          const auto uj = static_cast<std::size_t>(j);
          r.mean_p[uj] += v.pressure(j, v.area[uj]);
          r.mean_q[uj] += v.flow[uj];
          r.mean_wss[uj] += wall_shear_stress(params_, v.area[uj], v.flow[uj]);
        }
      }
    }
  }

  void apply_root_inflow(double t_new) {
    VesselModel& root = vessels_[0];
    const double w2 = outgoing_invariant(root, OutletEnd::kInlet, dt_, rho_, t_new);
    apply_inflow(root, inflow_(t_new), w2, rho_, t_new);
  }

  void solve_junctions(double t_new) {
    const NumericsParameters& num = params_.numerics;
    for (std::size_t i = 0; i < junctions_.size(); ++i) {
      junctions_[i].solve(dt_, rho_, num.junction_pressure, num.junction_tolerance,
                          num.junction_max_iterations, t_new);
      int& most = result_.max_junction_iterations[junction_vessel_[i]];
      most = std::max(most, junctions_[i].last_iterations());
    }
  }

  void apply_outlets(double t_new) {
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      if (!outlets_[k]) continue;
      VesselModel& v = vessels_[k];
      const double w1 = outgoing_invariant(v, OutletEnd::kOutlet, dt_, rho_, t_new);
      double a = 0.0, b = 0.0;
      outlets_[k]->affine(a, b);
      outlets_[k]->commit(apply_affine_outlet(v, a, b, w1, rho_, t_new));
    }
  }

  // End volumes from the end flows, the flows through the ends into the period's means, the guards on
  // the new level; then it becomes the current one.
  void advance_level(double t_new) {
    for (VesselModel& v : vessels_) conserve_end_volumes(v, dt_);
    for (Junction& junction : junctions_) junction.balance_volumes();
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      VesselModel& v = vessels_[k];
      // The step's flux through each end, from its half cell's mass balance: (q^n + q^{n+1})/2 where
      // conserve_end_volumes set the area, what balance_volumes moved it to at a junction.
      const int n = v.n_points;
      const double cell_rate = 0.5 * v.dx_cm / dt_;
      result_.vessels[k].mean_q_in += cell_rate * (v.area_next[0] - v.area[0]) + v.flow_half[0];
      result_.vessels[k].mean_q_out += v.flow_half[n - 2] - cell_rate * (v.area_next[n - 1] - v.area[n - 1]);
      check_new_level(v, t_new);
      v.area.swap(v.area_next);
      v.flow.swap(v.flow_next);
    }
  }

  // An Error naming the vessel for a non-positive or NaN area or a non-finite flow; a CflViolation
  // where |u| + c exceeds Δx/Δt.
  void check_new_level(const VesselModel& v, double t_new) const {
    const double courant_limit = v.dx_cm / dt_;
    for (int j = 0; j < v.n_points; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      const double a = v.area_next[uj];
      const double q = v.flow_next[uj];
      if (!(a > 0.0)) fail(v.id, t_new, std::isnan(a) ? "area is NaN" : "area is not positive");
      if (!std::isfinite(q)) fail(v.id, t_new, "flow is not finite");
      // |u| + c ≤ Δx/Δt, as c² ≤ (Δx/Δt − |u|)²: one square root per point instead of two.
      const double room = courant_limit - std::abs(q / a);
      if (!(room > 0.0 && squared_wave_speed(v.law, v.g[uj], rho_, a) <= room * room)) {
        throw CflViolation{v.id, t_new, std::abs(q / a) + v.wave_speed(j, a, rho_), courant_limit};
      }
    }
  }

  // The period's sums become means, and each vessel's volume change over it is recorded.
  void finish_period() {
    const double inv_n = 1.0 / static_cast<double>(n_mean_samples_);
    for (std::size_t k = 0; k < vessels_.size(); ++k) {
      VesselResult& r = result_.vessels[k];
      for (auto* a : {&r.mean_p, &r.mean_q, &r.mean_wss}) {
        for (double& x : *a) x *= inv_n;
      }
      r.mean_q_in /= static_cast<double>(n_steps_);
      r.mean_q_out /= static_cast<double>(n_steps_);
      r.volume_change_cm3 = vessel_volume(vessels_[k]) - volume_at_start_[k];
    }
  }

  // Periodic when, after min_periods, the inlet pressure repeats the previous period's and the
  // network stores next to nothing of the inflow (NumericsParameters); an Error if not by
  // max_periods (unless the number of periods is fixed).
  bool is_periodic(int period_idx, int max_periods) {
    const NumericsParameters& num = params_.numerics;
    result_.mass_balance = network_balance(network_, result_.vessels, params_.flow.period_s);
    // Relative to the mean inflow, or to a thousandth of its peak when the mean is near zero (an
    // oscillating flow), so that a periodic state can always be recognised.
    const double stored_fraction =
        std::abs(result_.mass_balance.storage) /
        std::max({std::abs(result_.mass_balance.inflow), 1e-3 * inflow_.peak_magnitude(), 1e-300});
    const std::vector<double>& inlet_p = result_.vessels[0].series[0].p;
    const auto [lo, hi] = std::minmax_element(inlet_p.begin(), inlet_p.end());
    const double pulse = std::max(*hi - *lo, num.pulse_floor_mmHg * kDynPerCm2PerMmHg);
    if (period_idx > 0) {
      result_.periodicity_error = largest_change_of_inlet_pressure() / pulse;
      result_.periodicity_history.push_back(result_.periodicity_error);
      if (!options_.fixed_periods && period_idx + 1 >= num.min_periods &&
          result_.periodicity_error < num.periodicity_tolerance && stored_fraction < num.storage_tolerance) {
        return true;
      }
    }
    previous_inlet_p_ = inlet_p;
    if (!options_.fixed_periods && period_idx + 1 == max_periods)
      fail_not_periodic(max_periods, stored_fraction);
    return false;
  }

  // max_m |p_m − p_m of the previous period| at the root's inlet, dyn/cm^2.
  double largest_change_of_inlet_pressure() const {
    const std::vector<double>& inlet_p = result_.vessels[0].series[0].p;
    double change = 0.0;
    for (std::size_t m = 0; m < n_samples_; ++m)
      change = std::max(change, std::abs(inlet_p[m] - previous_inlet_p_[m]));
    return change;
  }

  // The longest time a wave takes from the root's inlet to a vessel's end at the reference wave
  // speeds, s, and that vessel: the sum of dx/c0 over each path from the root (vessel 0).
  std::pair<double, int> longest_wave_transit() const {
    std::pair<double, int> longest{0.0, 0};
    std::vector<std::pair<int, double>> to_visit{{0, 0.0}};  // vessel, time its inlet is reached
    while (!to_visit.empty()) {
      const auto [id, inlet_s] = to_visit.back();
      to_visit.pop_back();
      const VesselModel& v = vessels_[static_cast<std::size_t>(id)];
      double end_s = inlet_s;
      for (int j = 0; j + 1 < v.n_points; ++j)
        end_s += v.dx_cm / std::sqrt(v.f[static_cast<std::size_t>(j)] / (2.0 * rho_));
      if (end_s > longest.first) longest = {end_s, id};
      for (int child : network_.vessels[static_cast<std::size_t>(id)].children)
        to_visit.emplace_back(child, end_s);
    }
    return longest;
  }

  // Not periodic by max_periods. When waves take longer than a period to reach a terminal and come
  // back, the network is what is slow (a length in another unit, a 10 m tree): the error then names
  // the network, not the numerics, and says how many periods a round trip takes.
  [[noreturn]] void fail_not_periodic(int max_periods, double stored_fraction) const {
    const NumericsParameters& num = params_.numerics;
    const std::string what = "the run is not periodic after " + std::to_string(max_periods) +
                             " periods (last change of the inlet pressure " +
                             format("%.3g", result_.periodicity_error) + " of the pulse, tolerance " +
                             format("%.3g", num.periodicity_tolerance) + "; volume stored " +
                             format("%.3g", stored_fraction) + " of the inflow, tolerance " +
                             format("%.3g", num.storage_tolerance) + ")";
    const auto [transit_s, terminal] = longest_wave_transit();
    const double round_trip_periods = 2.0 * transit_s / params_.flow.period_s;
    if (round_trip_periods > 1.0) {
      throw NotPeriodic("", "vessel " + std::to_string(terminal),
                        what + ": a wave takes " + format("%.3g", round_trip_periods) +
                            " periods from the root to here and back; are the network's lengths right? (else "
                            "raise numerics.max_periods)");
    }
    throw NotPeriodic("", "numerics.max_periods", what);
  }

  const Network& network_;
  const SolverParameters& params_;
  const InflowWaveform& inflow_;
  const SimulationOptions& options_;
  const SimulationPlan& plan_;
  const double rho_;
  const double dt_;
  const std::size_t n_steps_;      // steps per period
  const std::size_t stride_;       // recorded series: every stride_-th step
  const std::size_t n_samples_;    // recorded samples per period
  const std::size_t mean_stride_;  // per-point means: every mean_stride_-th step
  std::size_t n_mean_samples_ = 0;
  std::vector<VesselModel> vessels_;
  std::vector<std::unique_ptr<Outlet>> outlets_;  // per vessel; null for non-terminals
  std::vector<Junction> junctions_;
  std::vector<std::size_t> junction_vessel_;  // the parent vessel of each junction
  long step_idx_ = 0;                         // steps since t = 0
  std::vector<double> previous_inlet_p_;      // the root's inlet pressure over the previous period
  std::vector<double> volume_at_start_;       // per vessel, at the start of the period, cm^3
  SteadyState steady_;  // of the mean inflow: where a warm start moves the state's deviations to
  SimulationResult result_;
};

}  // namespace

double stokes_layer_cm(const SolverParameters& params) {
  const double nu = params.blood.viscosity_g_per_cm_s / params.blood.density_g_per_cm3;
  return std::sqrt(nu * params.flow.period_s / (2.0 * std::numbers::pi));
}

double wall_shear_stress(const SolverParameters& params, double area, double q) {
  const double mu = params.blood.viscosity_g_per_cm_s;
  const double radius = std::sqrt(area / std::numbers::pi);
  if (params.flow.profile == VelocityProfile::kPowerLaw) {
    return mu * (params.flow.gamma + 2.0) * (q / area) / radius;
  }
  const double delta = std::min(stokes_layer_cm(params), radius);
  const double core_velocity =
      q / (std::numbers::pi * (radius * radius - radius * delta + delta * delta / 3.0));
  return mu * core_velocity / delta;
}

double MassBalance::relative_imbalance() const { return std::abs(outflow / inflow - 1.0); }

std::vector<std::string> SimulationPlan::describe() const {
  std::vector<std::string> lines;
  lines.push_back("solve: " + std::to_string(n_vessels) + " vessels (" + std::to_string(n_terminals) +
                  " outlets), " + std::to_string(n_points) + " grid points; dt = " + format("%.3g", dt_s) +
                  " s, " + std::to_string(n_steps_per_period) + " steps per period");
  lines.push_back("solve: shortest vessel " + std::to_string(shortest_vessel) +
                  format(" (%.3g cm long, radius %.3g cm)", shortest_length_cm, shortest_radius_cm) +
                  "; memory estimate " + format("%.0f MB", memory_bytes / 1e6));
  lines.push_back(
      format("solve: steady state of the mean inflow: inlet %.1f mmHg, lowest %.1f mmHg",
             steady_inlet_pressure_mmHg, steady_min_pressure_mmHg) +
      "; fastest flow in vessel " + std::to_string(fastest_vessel) +
      format(" at |u|/c = %.2f (%.2f at the inflow's peak)", steady_speed_ratio, peak_speed_ratio));
  for (const std::string& w : warnings) lines.push_back("solve: warning: " + w);
  return lines;
}

SimulationPlan plan_simulation(const Network& network_in, const SolverParameters& params,
                               const InflowWaveform& inflow, const SimulationOptions& options) {
  const Network network = convert_length_unit(network_in, LengthUnit::kCentimetre);
  check_grid_size(network, params);
  const std::vector<VesselModel> vessels = build_vessels(network, params);
  SimulationPlan plan;
  count_grid(network, vessels, plan);
  const SteadyState steady = steady_state(network, vessels, params, inflow.mean());
  const double dt_peak = check_steady_state(vessels, steady, params, inflow_peak_factor(inflow), plan);
  add_plausibility_warnings(plan);
  add_single_segment_tree_warnings(network, params, plan);
  choose_time_step(cfl_steps_per_period(vessels, params, dt_peak), options, params.flow.period_s, plan);
  const int n_samples = plan.n_steps_per_period / plan.sample_stride;
  plan.memory_bytes =
      estimate_memory_bytes(network, params, options, plan.n_points, plan.n_steps_per_period, n_samples);
  check_memory(plan, params.numerics);
  return plan;
}

SimulationPlan plan_grid(const Network& network_in, const SolverParameters& params,
                         const SimulationOptions& options) {
  const Network network = convert_length_unit(network_in, LengthUnit::kCentimetre);
  check_grid_size(network, params);
  const std::vector<VesselModel> vessels = build_vessels(network, params);
  SimulationPlan plan;
  count_grid(network, vessels, plan);
  choose_time_step(cfl_steps_per_period(vessels, params, std::numeric_limits<double>::infinity()), options,
                   params.flow.period_s, plan);
  const int n_samples = plan.n_steps_per_period / plan.sample_stride;
  plan.memory_bytes =
      estimate_memory_bytes(network, params, options, plan.n_points, plan.n_steps_per_period, n_samples);
  return plan;
}

namespace {

// The steps per period for the run after `violation`: Δt small enough for the speed met, with a
// tenth to spare for the pulse to come. An Error naming the vessel when no restart is left, or when
// the speed is many times the bound: that is no CFL problem but a blow-up, which a smaller step would
// only make slower.
int steps_after_cfl_violation(const CflViolation& violation, int n_steps_per_period, bool restart_left) {
  const std::string what = "CFL condition violated (|u| + c = " + format("%.6g", violation.speed_cm_per_s) +
                           " cm/s exceeds dx/dt = " + format("%.6g", violation.limit_cm_per_s) + " cm/s)";
  if (!restart_left) fail(violation.vessel_id, violation.t_s, what);
  constexpr double kLargestRestartRatio = 4.0;
  const double ratio = violation.speed_cm_per_s / violation.limit_cm_per_s;
  if (!std::isfinite(ratio) || ratio > kLargestRestartRatio) {
    fail(violation.vessel_id, violation.t_s,
         what + ": the solution is unstable there (check the inflow, the wall stiffness and the outlets)");
  }
  const int n_steps = static_cast<int>(std::ceil(n_steps_per_period * ratio * 1.1));
  Progress::note("solve: warning: vessel " + std::to_string(violation.vessel_id) + ": " + what +
                 " at t = " + format("%.4g", violation.t_s) + " s; restarting with " +
                 std::to_string(n_steps) + " steps per period");
  return n_steps;
}

}  // namespace

SimulationResult simulate(const Network& network_in, const SolverParameters& params_in,
                          const InflowWaveform& inflow, const SimulationOptions& options) {
  const Network network = convert_length_unit(network_in, LengthUnit::kCentimetre);
  SolverParameters params = params_in;
  SimulationOptions attempt = options;
  std::string fallback;
  for (int restart = 0;; ++restart) {
    const SimulationPlan plan = plan_simulation(network, params, inflow, attempt);
    try {
      try {
        SimulationResult result = Run(network, params, inflow, attempt, plan).execute();
        result.n_cfl_restarts = restart;
        if (!fallback.empty()) result.plan.warnings.push_back(fallback);
        return result;
      } catch (const CflViolation& violation) {
        attempt.n_steps_per_period =
            steps_after_cfl_violation(violation, plan.n_steps_per_period, restart < options.max_cfl_restarts);
      }
    } catch (const NotPeriodic&) {
      throw;  // a slow approach to periodicity is no blow-up: a finer grid would only take longer
    } catch (const Error& e) {
      // The wavelength grid is coarse in long vessels, and on some strongly tapered networks the
      // scheme blows up there (the flow turns supercritical at an end) where the uniform grid of
      // points_per_cm runs: the run is made again on that grid, once, and says so.
      if (params.numerics.grid != GridSpacing::kWavelength || !options.grid_fallback) throw;
      fallback = std::string(e.what()) + " on the wavelength grid; ran again on the uniform grid of " +
                 format("%g", params.numerics.points_per_cm) + " points per cm";
      Progress::note("solve: warning: " + fallback);
      params.numerics.grid = GridSpacing::kPointsPerCm;
      attempt = options;
    }
  }
}

}  // namespace hepaflow::solver
