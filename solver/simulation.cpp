#include "solver/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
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

VesselModel make_vessel(const Vessel& vessel, const SolverParameters& params) {
  const WallParameters& wall = params.wall_of(vessel.id);
  const NumericsParameters& num = params.numerics;
  VesselModel v;
  v.id = vessel.id;
  v.law = wall.law;
  v.length_cm = vessel.length;
  int n = std::max(num.min_points, static_cast<int>(std::lround(vessel.length * num.points_per_cm)) + 1);
  if (n % 2 == 0) ++n;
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
                  &v.flux, &v.source}) {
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
    s.r_outlet[i] = outlet_steady_resistance(outlet, params, vessel.radius_out);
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

// Bytes a run holds: per grid point the 12 point and 7 half-point arrays of VesselModel and the 3
// period means; per vessel the 3 × 4 recorded series; per structured-tree outlet its impulse
// response and the partitioned convolution's kernel and delay-line spectra (about 5 N doubles).
double estimate_memory_bytes(const Network& network, const SolverParameters& params, long n_points,
                             int n_steps, int n_samples) {
  double doubles =
      22.0 * static_cast<double>(n_points) + 12.0 * static_cast<double>(network.vessels.size()) * n_samples;
  for (const Vessel& vessel : network.vessels) {
    if (vessel.is_terminal() && params.outlet_of(vessel.id).kind == OutletKind::kStructuredTree)
      doubles += 5.0 * n_steps;
  }
  return 8.0 * doubles;
}

// The thresholds of the plan's warnings: steady pressures outside [0, 150] mmHg are not those of any
// vessel of the liver (portal venous ~5–20 mmHg, hepatic arterial ~60–120 mmHg), and flows above
// half the wave speed at the inflow's peak come close to where no subcritical solution exists.
constexpr double kHighestPlausiblePressureMmHg = 150.0;
constexpr double kLowestPlausiblePressureMmHg = 0.0;
constexpr double kWarnSpeedRatio = 0.5;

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
  const double rho = params.blood.density_g_per_cm3;
  const std::vector<VesselModel> vessels = build_vessels(network, params);
  SimulationPlan plan;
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

  // The steady state at the mean inflow, and the speeds it implies at the mean and the peak.
  const SteadyState steady = steady_state(network, vessels, params, inflow.mean());
  double peak_factor = 1.0;
  if (std::abs(inflow.mean()) > 0.0)
    peak_factor = std::max(1.0, inflow.peak_magnitude() / std::abs(inflow.mean()));
  double dt_peak = params.flow.period_s;
  plan.steady_inlet_pressure_mmHg = steady.p_prox[0] / kDynPerCm2PerMmHg;
  plan.steady_min_pressure_mmHg = plan.steady_inlet_pressure_mmHg;
  for (std::size_t k = 0; k < vessels.size(); ++k) {
    const VesselModel& v = vessels[k];
    for (int j : {0, v.n_points - 1}) {
      const double p = j == 0 ? steady.p_prox[k] : steady.p_dist[k];
      plan.steady_min_pressure_mmHg = std::min(plan.steady_min_pressure_mmHg, p / kDynPerCm2PerMmHg);
      const double a =
          law_area(v.law, v.f[static_cast<std::size_t>(j)], v.s0[static_cast<std::size_t>(j)], v.p0, p);
      require(
          a > 0.0, "", "vessel " + std::to_string(v.id),
          format("the steady pressure of the mean inflow, %.4g mmHg, has no area under the wall law "
                 "(the vessel would burst or collapse): lower the inflow or raise the outlets' resistance",
                 p / kDynPerCm2PerMmHg));
      const double speed = std::abs(steady.flow[k] / a);
      const double c = v.wave_speed(j, a, rho);
      require(speed < c, "", "vessel " + std::to_string(v.id),
              format("the mean inflow's steady flow of %.4g mL/s moves at |u| = %.4g cm/s, beyond the wave "
                     "speed c = %.4g cm/s of a vessel of radius %.3g cm: no subcritical (stable) solution "
                     "exists; the inflow is too large for it or its outlets too little resistant",
                     steady.flow[k], speed, c, v.r0[static_cast<std::size_t>(j)]));
      if (speed / c > plan.steady_speed_ratio) {
        plan.steady_speed_ratio = speed / c;
        plan.fastest_vessel = v.id;
      }
      // At the peak the area is larger too, but the speed scales with the flow to first order.
      dt_peak = std::min(dt_peak, 0.9 * v.dx_cm / (c + peak_factor * speed));
    }
  }
  plan.peak_speed_ratio = plan.steady_speed_ratio * peak_factor;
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

  // Δt from the reference wave speed c0 = sqrt(f/(2ρ)) and the CFL number, and small enough for the
  // speed estimated at the inflow's peak; rounded so that T/Δt is a whole number of steps (the
  // structured-tree convolution samples one period).
  const double period = params.flow.period_s;
  double dt_max = dt_peak;
  for (const VesselModel& v : vessels) {
    for (int j = 0; j < v.n_points; ++j)
      dt_max = std::min(
          dt_max, params.numerics.cfl * v.dx_cm / std::sqrt(v.f[static_cast<std::size_t>(j)] / (2.0 * rho)));
  }
  int n_steps = static_cast<int>(std::ceil(period / dt_max - 1e-9));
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
  plan.dt_s = period / n_steps;
  const int n_samples = n_steps / plan.sample_stride;
  plan.memory_bytes = estimate_memory_bytes(network, params, plan.n_points, n_steps, n_samples);
  return plan;
}

namespace {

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

// One run at the plan's Δt; a CflViolation escapes it for simulate() to restart.
SimulationResult run(const Network& network, const SolverParameters& params, const InflowWaveform& inflow,
                     const SimulationOptions& options, const SimulationPlan& plan) {
  const auto start = Clock::now();
  const double rho = params.blood.density_g_per_cm3;
  const double period = params.flow.period_s;
  const auto n_vessels = network.vessels.size();
  const int n_steps = plan.n_steps_per_period;
  const double dt = plan.dt_s;
  std::vector<VesselModel> vessels = build_vessels(network, params);

  const bool steady = options.initial_state == InitialState::kSteady;
  const SteadyState initial = steady_state(network, vessels, params, steady ? inflow.mean() : 0.0);
  std::vector<std::unique_ptr<Outlet>> outlets(n_vessels);
  std::vector<double> outlet_resistance(n_vessels, 0.0);
  // The outlets' impulse responses are most of the set-up and independent of each other: built on
  // all cores (OpenMP; OMP_NUM_THREADS limits them). An error inside is carried out of the loop.
  const std::vector<int> terminals = network.terminal_ids();
  std::vector<std::exception_ptr> failures(terminals.size());
#pragma omp parallel for schedule(dynamic)
  for (std::size_t t = 0; t < terminals.size(); ++t) {
    try {
      const auto i = static_cast<std::size_t>(terminals[t]);
      const Vessel& vessel = network.vessels[i];
      outlets[i] = std::make_unique<Outlet>(params.outlet_of(vessel.id), params, vessel.radius_out, dt,
                                            n_steps, initial.flow[i], options.naive_convolution);
      outlet_resistance[i] = outlets[i]->steady_resistance();
    } catch (...) {
      failures[t] = std::current_exception();
    }
  }
  for (const std::exception_ptr& failure : failures) {
    if (failure) std::rethrow_exception(failure);
  }
  for (std::size_t k = 0; k < n_vessels; ++k) {
    VesselModel& v = vessels[k];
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

  std::vector<Junction> junctions;
  std::vector<std::size_t> junction_vessel;
  for (const Vessel& vessel : network.vessels) {
    if (vessel.is_terminal()) continue;
    std::vector<VesselModel*> daughters;
    for (int child : vessel.children) daughters.push_back(&vessels[static_cast<std::size_t>(child)]);
    junctions.emplace_back(&vessels[static_cast<std::size_t>(vessel.id)], std::move(daughters));
    junction_vessel.push_back(static_cast<std::size_t>(vessel.id));
  }

  SimulationResult result;
  result.plan = plan;
  result.dt_s = dt;
  result.n_steps_per_period = n_steps;
  const auto stride = static_cast<std::size_t>(plan.sample_stride);
  result.sample_dt_s = dt * static_cast<double>(stride);
  result.outlet_steady_resistance = outlet_resistance;
  result.max_junction_iterations.assign(n_vessels, 0);
  result.vessels.resize(n_vessels);
  const auto un_steps = static_cast<std::size_t>(n_steps);
  const std::size_t n_samples = (un_steps + stride - 1) / stride;
  for (std::size_t k = 0; k < n_vessels; ++k) {
    VesselResult& r = result.vessels[k];
    r.id = vessels[k].id;
    r.length_cm = vessels[k].length_cm;
    r.n_points = vessels[k].n_points;
    for (PointSeries& s : r.series) {
      for (auto* a : {&s.p, &s.q, &s.a, &s.wss}) a->assign(n_samples, 0.0);
    }
    const auto un = static_cast<std::size_t>(vessels[k].n_points);
    r.mean_p.assign(un, 0.0);
    r.mean_q.assign(un, 0.0);
    r.mean_wss.assign(un, 0.0);
  }
  std::vector<double> previous_inlet_p(n_samples, 0.0);
  std::vector<double> volume_at_start(n_vessels, 0.0);
  // The per-point period means (for results.vtp) are sampled at every `mean_stride`-th step, about 500
  // samples per period: the trapezoidal mean of a smooth periodic signal converges faster than any
  // power of the sample count, and it keeps the cost of the means small against the step itself.
  const std::size_t mean_stride = std::max<std::size_t>(1, un_steps / 500);
  std::size_t n_mean_samples = 0;
  for (std::size_t m = 0; m < un_steps; m += mean_stride) ++n_mean_samples;
  result.timings.setup_s = seconds_since(start);

  const NumericsParameters& num = params.numerics;
  const int max_periods = options.fixed_periods ? *options.fixed_periods : num.max_periods;
  Progress progress("solve (periods)", static_cast<std::size_t>(max_periods));
  long step_idx = 0;
  for (int period_idx = 0; period_idx < max_periods; ++period_idx) {
    for (std::size_t k = 0; k < n_vessels; ++k) {
      VesselResult& r = result.vessels[k];
      std::fill(r.mean_p.begin(), r.mean_p.end(), 0.0);
      std::fill(r.mean_q.begin(), r.mean_q.end(), 0.0);
      std::fill(r.mean_wss.begin(), r.mean_wss.end(), 0.0);
      r.mean_q_in = r.mean_q_out = 0.0;
      volume_at_start[k] = vessel_volume(vessels[k]);
    }
    for (std::size_t m = 0; m < un_steps; ++m, ++step_idx) {
      auto t0 = Clock::now();
      // Record the level at t_m = m·Δt of this period.
      for (std::size_t k = 0; k < n_vessels; ++k) {
        const VesselModel& v = vessels[k];
        VesselResult& r = result.vessels[k];
        if (m % stride == 0) {
          record_point(v, 0, params, r.series[0], m / stride);
          record_point(v, (v.n_points - 1) / 2, params, r.series[1], m / stride);
          record_point(v, v.n_points - 1, params, r.series[2], m / stride);
        }
        if (options.record_point_means && m % mean_stride == 0) {
          for (int j = 0; j < v.n_points; ++j) {
            const auto uj = static_cast<std::size_t>(j);
            r.mean_p[uj] += v.pressure(j, v.area[uj]);
            r.mean_q[uj] += v.flow[uj];
            r.mean_wss[uj] += wall_shear_stress(params, v.area[uj], v.flow[uj]);
          }
        }
      }
      const double t_new = static_cast<double>(step_idx + 1) * dt;
      auto t1 = Clock::now();
      result.timings.other_s += std::chrono::duration<double>(t1 - t0).count();

      for (VesselModel& v : vessels) lax_wendroff_interior(v, dt, rho);
      auto t2 = Clock::now();
      result.timings.interior_s += std::chrono::duration<double>(t2 - t1).count();

      {
        VesselModel& root = vessels[0];
        const double w2 = outgoing_invariant(root, OutletEnd::kInlet, dt, rho, t_new);
        apply_inflow(root, inflow(t_new), w2, rho, t_new);
      }
      auto t3 = Clock::now();
      result.timings.other_s += std::chrono::duration<double>(t3 - t2).count();

      for (std::size_t i = 0; i < junctions.size(); ++i) {
        junctions[i].solve(dt, rho, num.junction_pressure, num.junction_tolerance,
                           num.junction_max_iterations, t_new);
        int& most = result.max_junction_iterations[junction_vessel[i]];
        most = std::max(most, junctions[i].last_iterations());
      }
      auto t4 = Clock::now();
      result.timings.junctions_s += std::chrono::duration<double>(t4 - t3).count();

      for (std::size_t k = 0; k < n_vessels; ++k) {
        if (!outlets[k]) continue;
        VesselModel& v = vessels[k];
        const double w1 = outgoing_invariant(v, OutletEnd::kOutlet, dt, rho, t_new);
        double a = 0.0, b = 0.0;
        outlets[k]->affine(a, b);
        outlets[k]->commit(apply_affine_outlet(v, a, b, w1, rho, t_new));
      }
      auto t5 = Clock::now();
      result.timings.outlets_s += std::chrono::duration<double>(t5 - t4).count();

      // End volumes from the end flows, guards on the new level, then it becomes the current one.
      for (std::size_t k = 0; k < n_vessels; ++k) {
        VesselModel& v = vessels[k];
        conserve_end_volumes(v, dt);
        // The step's flux through each end, (q^n + q^{n+1})/2, as conserve_end_volumes counts it.
        result.vessels[k].mean_q_in += 0.5 * (v.flow.front() + v.flow_next.front());
        result.vessels[k].mean_q_out += 0.5 * (v.flow.back() + v.flow_next.back());
        const double courant_limit = v.dx_cm / dt;
        for (int j = 0; j < v.n_points; ++j) {
          const auto uj = static_cast<std::size_t>(j);
          const double a = v.area_next[uj];
          const double q = v.flow_next[uj];
          if (!(a > 0.0)) fail(v.id, t_new, std::isnan(a) ? "area is NaN" : "area is not positive");
          if (!std::isfinite(q)) fail(v.id, t_new, "flow is not finite");
          // |u| + c ≤ Δx/Δt, as c² ≤ (Δx/Δt − |u|)²: one square root per point instead of two.
          const double room = courant_limit - std::abs(q / a);
          if (!(room > 0.0 && squared_wave_speed(v.law, v.g[uj], rho, a) <= room * room)) {
            throw CflViolation{v.id, t_new, std::abs(q / a) + v.wave_speed(j, a, rho), courant_limit};
          }
        }
        v.area.swap(v.area_next);
        v.flow.swap(v.flow_next);
      }
      result.timings.other_s += seconds_since(t5);
    }
    const double inv_n = 1.0 / static_cast<double>(n_mean_samples);
    for (std::size_t k = 0; k < n_vessels; ++k) {
      VesselResult& r = result.vessels[k];
      for (auto* a : {&r.mean_p, &r.mean_q, &r.mean_wss}) {
        for (double& x : *a) x *= inv_n;
      }
      r.mean_q_in /= static_cast<double>(un_steps);
      r.mean_q_out /= static_cast<double>(un_steps);
      r.volume_change_cm3 = vessel_volume(vessels[k]) - volume_at_start[k];
    }
    result.n_periods = period_idx + 1;
    progress.advance();
    result.mass_balance = network_balance(network, result.vessels, period);
    // Relative to the mean inflow, or to a thousandth of its peak when the mean is near zero (an
    // oscillating flow), so that a periodic state can always be recognised.
    const double stored_fraction =
        std::abs(result.mass_balance.storage) /
        std::max({std::abs(result.mass_balance.inflow), 1e-3 * inflow.peak_magnitude(), 1e-300});

    // Periodicity of the inlet pressure against the previous period.
    const std::vector<double>& inlet_p = result.vessels[0].series[0].p;
    const auto [lo, hi] = std::minmax_element(inlet_p.begin(), inlet_p.end());
    const double pulse = std::max(*hi - *lo, num.pulse_floor_mmHg * kDynPerCm2PerMmHg);
    if (period_idx > 0) {
      double change = 0.0;
      for (std::size_t m = 0; m < n_samples; ++m)
        change = std::max(change, std::abs(inlet_p[m] - previous_inlet_p[m]));
      result.periodicity_error = change / pulse;
      result.periodicity_history.push_back(result.periodicity_error);
      if (!options.fixed_periods && period_idx + 1 >= num.min_periods &&
          result.periodicity_error < num.periodicity_tolerance && stored_fraction < num.storage_tolerance) {
        break;
      }
    }
    previous_inlet_p = inlet_p;
    if (!options.fixed_periods && period_idx + 1 == max_periods) {
      throw Error("", "numerics.max_periods",
                  "the run is not periodic after " + std::to_string(max_periods) +
                      " periods (last change of the inlet pressure " +
                      format("%.3g", result.periodicity_error) + " of the pulse, tolerance " +
                      format("%.3g", num.periodicity_tolerance) + "; volume stored " +
                      format("%.3g", stored_fraction) + " of the inflow, tolerance " +
                      format("%.3g", num.storage_tolerance) + ")");
    }
  }
  progress.finish();

  result.wall_time_s = seconds_since(start);
  return result;
}

}  // namespace

SimulationResult simulate(const Network& network_in, const SolverParameters& params,
                          const InflowWaveform& inflow, const SimulationOptions& options) {
  const Network network = convert_length_unit(network_in, LengthUnit::kCentimetre);
  SimulationOptions attempt = options;
  for (int restart = 0;; ++restart) {
    const SimulationPlan plan = plan_simulation(network, params, inflow, attempt);
    try {
      SimulationResult result = run(network, params, inflow, attempt, plan);
      result.n_cfl_restarts = restart;
      return result;
    } catch (const CflViolation& violation) {
      const std::string what =
          "CFL condition violated (|u| + c = " + format("%.6g", violation.speed_cm_per_s) +
          " cm/s exceeds dx/dt = " + format("%.6g", violation.limit_cm_per_s) + " cm/s)";
      if (restart >= options.max_cfl_restarts) fail(violation.vessel_id, violation.t_s, what);
      // Δt small enough for the speed met, with a tenth to spare for the pulse to come. A speed many
      // times the bound is no CFL problem but a blow-up, which a smaller step would only make slower.
      constexpr double kLargestRestartRatio = 4.0;
      const double ratio = violation.speed_cm_per_s / violation.limit_cm_per_s;
      if (!std::isfinite(ratio) || ratio > kLargestRestartRatio) {
        fail(
            violation.vessel_id, violation.t_s,
            what + ": the solution is unstable there (check the inflow, the wall stiffness and the outlets)");
      }
      attempt.n_steps_per_period = static_cast<int>(std::ceil(plan.n_steps_per_period * ratio * 1.1));
      Progress::note("solve: warning: vessel " + std::to_string(violation.vessel_id) + ": " + what +
                     " at t = " + format("%.4g", violation.t_s) + " s; restarting with " +
                     std::to_string(*attempt.n_steps_per_period) + " steps per period");
    }
  }
}

}  // namespace hepaflow::solver
