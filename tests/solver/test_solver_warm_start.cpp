// Warm start (SimulationOptions::warm_start): a run that continues from another run's final state.
// - Continuing is exact: K periods and then M more from the state equal K + M periods in one run.
// - From the state of other parameter values the run reaches the same periodic solution as a cold
//   run, in fewer periods, and keeps the network's mass balance.
// - A state of another grid is ignored, with the reason, and the run is the cold one.
// - The outlet convolution's history (past_flows) round-trips in both of its forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/outlet_convolution.h"
#include "solver/parameters.h"
#include "solver/simulation.h"
#include "tests/solver/solver_test_util.h"

namespace hepaflow::solver {
namespace {

using testing::three_vessel_tree;

class SolverWarmStart : public ::testing::Test {
 protected:
  void SetUp() override {
    Progress::set_quiet(true);
    params = read_parameters("sample_data/params/healthy_hlhs/portal_vein.toml");
    inflow = read_inflow("sample_data/inflow/hlhs_portal_vein.csv", params.flow.period_s);
  }
  SolverParameters params;
  InflowWaveform inflow = InflowWaveform::constant(1.0, 1.0);
};

// max_m |a_m − b_m| over max(b) − min(b): a difference of two series in units of b's pulse.
double difference_over_pulse(const std::vector<double>& a, const std::vector<double>& b) {
  const auto [lo, hi] = std::minmax_element(b.begin(), b.end());
  double change = 0.0;
  for (std::size_t m = 0; m < a.size(); ++m) change = std::max(change, std::abs(a[m] - b[m]));
  return change / (*hi - *lo);
}

TEST_F(SolverWarmStart, ContinuingFromAStateEqualsOneLongRun) {
  const Network network = three_vessel_tree();
  SimulationOptions first;
  first.fixed_periods = 2;
  first.keep_final_state = true;
  const SimulationResult head = simulate(network, params, inflow, first);
  ASSERT_TRUE(head.final_state.has_value());
  SimulationOptions rest;
  rest.fixed_periods = 2;
  rest.warm_start = &*head.final_state;
  const SimulationResult tail = simulate(network, params, inflow, rest);
  EXPECT_EQ(tail.warm_start, "warm");
  SimulationOptions whole;
  whole.fixed_periods = 4;
  const SimulationResult once = simulate(network, params, inflow, whole);
  // Rounding only: the structured trees' fast convolution restarts its blocks at the state, so its
  // sums are grouped differently (~1e-16 relative per step), and nothing else differs.
  for (std::size_t k = 0; k < once.vessels.size(); ++k) {
    for (int where = 0; where < 3; ++where) {
      EXPECT_LT(difference_over_pulse(tail.vessels[k].series[where].p, once.vessels[k].series[where].p), 1e-9)
          << "vessel " << k << " point " << where;
      EXPECT_LT(difference_over_pulse(tail.vessels[k].series[where].q, once.vessels[k].series[where].q), 1e-9)
          << "vessel " << k << " point " << where;
    }
  }
}

TEST_F(SolverWarmStart, FromOtherParametersReachesTheColdPeriodicSolutionInFewerPeriods) {
  const Network network = three_vessel_tree();
  // The same grid in time for all three runs, as calibrate fixes it (the wall stiffness changes the
  // automatic Δt): the steps of the stiffer case.
  SolverParameters other = params;
  other.outlet.tree.lrr *= 1.3;
  other.wall.k3_g_per_cm_s2 *= 0.7;
  other.numerics.grid = params.numerics.grid = GridSpacing::kPointsPerCm;  // same points whatever k3
  const int n_steps = std::max(plan_simulation(network, params, inflow).n_steps_per_period,
                               plan_simulation(network, other, inflow).n_steps_per_period);
  SimulationOptions options;
  options.n_steps_per_period = n_steps;
  options.keep_final_state = true;
  const SimulationResult previous = simulate(network, other, inflow, options);
  const SimulationResult cold = simulate(network, params, inflow, options);
  SimulationOptions warm_options = options;
  warm_options.warm_start = &*previous.final_state;
  const SimulationResult warm = simulate(network, params, inflow, warm_options);
  ASSERT_EQ(warm.warm_start, "warm");
  std::printf("periods: cold %d, warm %d (other parameters' cold run %d); last changes %.3g, %.3g\n",
              cold.n_periods, warm.n_periods, previous.n_periods, cold.periodicity_error,
              warm.periodicity_error);
  EXPECT_LT(warm.n_periods, cold.n_periods);

  // Each run stops at the first period whose inlet pressure differs from the previous one's by less
  // than tol = numerics.periodicity_tolerance of the pulse. Approaching its periodic solution
  // geometrically with a factor ρ < 1 per period, a run whose last change is e is within e·ρ/(1 − ρ) of
  // it; ρ is measured from the cold run's history (the largest ratio of successive changes). The two
  // runs then differ by at most the sum of their bounds, which the test allows twice over.
  const std::vector<double>& history = cold.periodicity_history;
  double rho = 0.0;
  for (std::size_t i = 1; i < history.size(); ++i) rho = std::max(rho, history[i] / history[i - 1]);
  ASSERT_LT(rho, 0.9);
  const double bound = 2.0 * (cold.periodicity_error + warm.periodicity_error) * rho / (1.0 - rho);
  const double inlet_difference =
      difference_over_pulse(warm.vessels[0].series[0].p, cold.vessels[0].series[0].p);
  std::printf("contraction per period %.3g; inlet pressures differ by %.3g of the pulse (bound %.3g)\n", rho,
              inlet_difference, bound);
  EXPECT_LT(inlet_difference, bound);
  // Elsewhere the test measures no per-period change, so it cannot bound the distance the same way: the
  // same decaying mode seen through the network can be larger there than at the inlet. Both runs
  // passed the periodicity test, so the allowance is its tolerance, in the unit it is stated in (the
  // inlet pulse): 7 times the inlet's bound at ρ = 1/8.
  const std::vector<double>& inlet = cold.vessels[0].series[0].p;
  const double inlet_pulse =
      *std::max_element(inlet.begin(), inlet.end()) - *std::min_element(inlet.begin(), inlet.end());
  const double tolerance = params.numerics.periodicity_tolerance;
  for (std::size_t k = 0; k < cold.vessels.size(); ++k) {
    const std::vector<double>& a = warm.vessels[k].series[2].p;
    const std::vector<double>& b = cold.vessels[k].series[2].p;
    double change = 0.0;
    for (std::size_t m = 0; m < a.size(); ++m) change = std::max(change, std::abs(a[m] - b[m]));
    EXPECT_LT(change / inlet_pulse, tolerance) << "vessel " << k;
  }
  // The mass balance of a periodic state, as for a cold run (test_solver_mass_balance).
  EXPECT_LT(warm.mass_balance.relative_imbalance(), 1e-6);
  EXPECT_LT(cold.mass_balance.relative_imbalance(), 1e-6);
}

TEST_F(SolverWarmStart, AStateOfAnotherGridIsIgnoredWithTheReason) {
  const Network network = three_vessel_tree();
  SimulationOptions options;
  options.fixed_periods = 2;
  options.keep_final_state = true;
  const SimulationResult previous = simulate(network, params, inflow, options);
  const SimulationResult cold = simulate(network, params, inflow, options);

  SimulationOptions finer = options;
  finer.n_steps_per_period = previous.n_steps_per_period * 2;
  finer.warm_start = &*previous.final_state;
  const SimulationResult other_dt = simulate(network, params, inflow, finer);
  EXPECT_NE(other_dt.warm_start.find("ignored: the state has"), std::string::npos) << other_dt.warm_start;
  EXPECT_NE(other_dt.warm_start.find("steps per period"), std::string::npos) << other_dt.warm_start;

  SimulationState fewer_points = *previous.final_state;
  fewer_points.n_points[1] -= 2;
  fewer_points.pressure[1].resize(fewer_points.pressure[1].size() - 2);
  SimulationOptions wrong_grid = options;
  wrong_grid.warm_start = &fewer_points;
  const SimulationResult ignored = simulate(network, params, inflow, wrong_grid);
  EXPECT_NE(ignored.warm_start.find("vessel 1 has"), std::string::npos) << ignored.warm_start;
  // Ignored means the cold run, to the bit: the state is not read at all.
  EXPECT_EQ(ignored.vessels[0].series[0].p, cold.vessels[0].series[0].p);
  EXPECT_EQ(cold.warm_start, "");
}

TEST(OutletConvolutionHistory, PastFlowsRoundTripInBothForms) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const std::size_t n = 300;
  std::vector<double> z(n), flows(3 * n);
  for (std::size_t j = 0; j < n; ++j)
    z[j] = std::exp(-0.01 * static_cast<double>(j)) * (1.0 + 0.1 * uniform(random));
  for (double& q : flows) q = uniform(random);
  const double dt = 1e-3;
  for (bool naive : {true, false}) {
    auto make = [&](const std::vector<double>& past) {
      return naive ? make_naive_convolution(z, dt, past) : make_fast_convolution(z, dt, past, 16);
    };
    auto reference = naive ? make_naive_convolution(z, dt, 0.5) : make_fast_convolution(z, dt, 0.5, 16);
    // Stop part-way through a block (1.3 N steps), so that the history straddles blocks.
    const std::size_t n_head = n + n / 3;
    for (std::size_t i = 0; i < n_head; ++i) reference->push(flows[i]);
    const std::vector<double> past = reference->past_flows();
    ASSERT_EQ(past.size(), n - 1);
    EXPECT_EQ(past.back(), flows[n_head - 1]);
    EXPECT_EQ(past.front(), flows[n_head - n + 1]);
    auto continued = make(past);
    // The same sums of the same flows, grouped differently: rounding of ~N terms of size 1.
    for (std::size_t i = n_head; i < flows.size(); ++i) {
      EXPECT_NEAR(continued->history_pressure(), reference->history_pressure(), 1e-12) << i;
      reference->push(flows[i]);
      continued->push(flows[i]);
    }
    EXPECT_EQ(continued->past_flows(), reference->past_flows());
  }
}

}  // namespace
}  // namespace hepaflow::solver
