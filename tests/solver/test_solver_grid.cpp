// The solver's default grid (numerics.grid = "wavelength", solver/simulation.h grid_points): its
// spacing follows each vessel's wave speed, its periodic solution agrees with a refined grid's to the
// accuracy the issue asks for (0.5% RMS), and a parameter file's own points_per_cm keeps that grid.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/atomic_file.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/parameters.h"
#include "solver/simulation.h"
#include "tests/solver/solver_test_util.h"

namespace hepaflow::solver {
namespace {

namespace fs = std::filesystem;
using testing::murray_tree;

class SolverGrid : public ::testing::Test {
 protected:
  void SetUp() override { Progress::set_quiet(true); }
};

// A systemic-like inflow: a systolic pulse on a steady flow, with harmonics up to about the 20th.
InflowWaveform systolic_inflow(double period_s) {
  std::vector<double> t, q;
  for (int i = 0; i <= 1000; ++i) {
    const double ti = period_s * i / 1000.0;
    const double phase = ti / (0.35 * period_s);
    const double pulse = phase < 1.0 ? std::pow(std::sin(std::numbers::pi * phase), 2) : 0.0;
    t.push_back(ti);
    q.push_back(2.0 + 12.0 * pulse);
  }
  return InflowWaveform(t, q, period_s);
}

double reference_wave_speed(const SolverParameters& p, double r_cm) {
  return std::sqrt(p.wall.stiffness(r_cm) / (2.0 * p.blood.density_g_per_cm3));
}

TEST_F(SolverGrid, WavelengthSpacingFollowsTheWaveSpeed) {
  SolverParameters p;
  // Uniform vessels of 22–30 cm, long enough that min_points does not decide, radii 1, 0.84 and 0.74 cm.
  Network network = murray_tree("grid", 1.0, 1, 30.0, 1.0);
  for (const Vessel& v : network.vessels) {
    const double c0 = reference_wave_speed(p, std::max(v.radius_in, v.radius_out));
    const double dx_max = c0 * p.flow.period_s / (p.numerics.harmonics * p.numerics.points_per_wavelength);
    const double n = grid_points(v, p);
    const double dx = v.length / (n - 1.0);
    // At most the wavelength rule's spacing, and less than one interval (plus the odd count) finer.
    EXPECT_LE(dx, dx_max * (1.0 + 1e-12)) << "vessel " << v.id;
    EXPECT_LT(n - 1.0, v.length / dx_max + 2.0) << "vessel " << v.id;
    EXPECT_EQ(std::fmod(n, 2.0), 1.0) << "vessel " << v.id;
  }
  p.numerics.grid = GridSpacing::kPointsPerCm;
  EXPECT_EQ(grid_points(network.vessels[0], p), std::round(30.0 * p.numerics.points_per_cm) + 1.0);
}

TEST_F(SolverGrid, ATaperedVesselGetsIntervalsEnoughForItsTaper) {
  // A real hepatic vein widened 1.7 -> 3.4 mm over 35 mm (a taper of 100% of its narrow radius): the
  // wavelength rule alone gives it min_points, and it went supercritical at its inlet; the taper rule
  // gives it intervals of at most max_taper_per_interval (5%) radius change, 20 of them.
  SolverParameters p;
  Network network = testing::single_vessel(3.5, 0.17, 0.34);
  const double n = grid_points(network.vessels[0], p);
  EXPECT_GE(n - 1.0, 1.0 / p.numerics.max_taper_per_interval - 1e-9);
  p.numerics.max_taper_per_interval = 0.0;
  EXPECT_EQ(grid_points(network.vessels[0], p), static_cast<double>(p.numerics.min_points));
}

// RMS of the run's series minus the reference's (interpolated at the run's sample times, periodic)
// over the range of the reference's, the largest of p and q at the three points of every vessel.
double worst_rms_of_range(const SimulationResult& run, const SimulationResult& reference) {
  double worst = 0.0;
  for (std::size_t k = 0; k < run.vessels.size(); ++k) {
    for (std::size_t point = 0; point < 3; ++point) {
      const PointSeries& s = run.vessels[k].series[point];
      const PointSeries& r = reference.vessels[k].series[point];
      for (auto member : {&PointSeries::p, &PointSeries::q}) {
        const std::vector<double>& x = s.*member;
        const std::vector<double>& x_ref = r.*member;
        double sum = 0.0;
        for (std::size_t m = 0; m < x.size(); ++m) {
          const double at = run.sample_dt_s * static_cast<double>(m) / reference.sample_dt_s;
          const auto j = static_cast<std::size_t>(at);
          const double w = at - static_cast<double>(j);
          const double ref = (1.0 - w) * x_ref[j % x_ref.size()] + w * x_ref[(j + 1) % x_ref.size()];
          sum += (x[m] - ref) * (x[m] - ref);
        }
        const auto [lo, hi] = std::minmax_element(x_ref.begin(), x_ref.end());
        worst = std::max(worst, std::sqrt(sum / static_cast<double>(x.size())) / (*hi - *lo));
      }
    }
  }
  return worst;
}

TEST_F(SolverGrid, DefaultGridAgreesWithRefinedGrid) {
  // Seven tapering vessels of 8–20 cm with structured-tree outlets, the paper's stiffness law and a
  // pulse of ~20 harmonics. Both runs take the same four periods from the same steady start, so the
  // difference is the discretisation's alone, not a periodicity residual.
  const Network network = murray_tree("grid", 0.5, 3, 40.0);
  SolverParameters p;
  p.wall.p0_mmHg = 40.0;
  const InflowWaveform inflow = systolic_inflow(p.flow.period_s);
  SimulationOptions options;
  options.fixed_periods = 4;
  const SimulationResult run = simulate(network, p, inflow, options);
  // The reference: 20 points per cm, Δt by the same CFL rule, the impedance at every harmonic.
  // Lax–Wendroff is second order (SecondOrderConvergenceOnSmoothProblem): on the 9-vessel benchmark
  // 10 and 20 points per cm differ by 1e-4 of the range (bench_solver_accuracy), so the reference's own
  // error is far below the tolerance.
  SolverParameters refined = p;
  refined.numerics.grid = GridSpacing::kPointsPerCm;
  refined.numerics.points_per_cm = 20.0;
  refined.numerics.impedance_harmonics = 0;
  const SimulationResult reference = simulate(network, refined, inflow, options);
  ASSERT_LT(run.plan.n_points * 4, reference.plan.n_points);
  const double difference = worst_rms_of_range(run, reference);
  std::printf(
      "default grid: %ld points, %d steps/period; 20/cm: %ld points, %d steps/period; worst RMS "
      "difference %.3f%% of the range\n",
      run.plan.n_points, run.n_steps_per_period, reference.plan.n_points, reference.n_steps_per_period,
      100.0 * difference);
  // The accuracy requirement for the default grid: 0.5% RMS of the range of p and q at every
  // vessel's three points (measured here: about a third of that).
  EXPECT_LT(difference, 5e-3);
}

// A tapered vessel in steady flow into a resistance, on the default grid (a dozen intervals, set by the
// taper rule) against 80 points per cm: narrowing and widening, both wall laws. At the outlet the
// pressure is R·q, the outlet's own relation, and along the vessel the coarse grid's pressures are
// the fine grid's. The characteristic in A (before this was measured on real portal trees) put the
// narrowing vessel's outlet 0.16 mmHg (2.2%) below R·q and its whole pressure 0.065-0.11 mmHg low;
// in pressure and velocity it is off by 0.0015 mmHg (2e-4). Tolerance 1e-3 of R·q (7.5 mmHg): five
// times that, and twenty times below the old error.
TEST_F(SolverGrid, TaperedVesselsKeepTheirSteadyPressureOnTheDefaultGrid) {
  for (const WallLaw law : {WallLaw::kOlufsen, WallLaw::kSqrtArea}) {
    for (const auto& [r_in, r_out] : {std::pair{0.404, 0.265}, std::pair{0.265, 0.404}}) {
      SolverParameters p;
      p.wall.law = law;
      p.outlet.kind = OutletKind::kResistance;
      p.outlet.resistance_dyn_s_per_cm5 = 20000.0;
      const double q = 0.5;  // mL/s
      const Network network = testing::single_vessel(3.46, r_in, r_out);
      const InflowWaveform inflow = InflowWaveform::constant(q, p.flow.period_s);
      const SimulationResult coarse = simulate(network, p, inflow);
      SolverParameters refined = p;
      refined.numerics.grid = GridSpacing::kPointsPerCm;
      refined.numerics.points_per_cm = 80.0;
      const SimulationResult fine = simulate(network, refined, inflow);
      ASSERT_LE(coarse.plan.n_points, 15);
      const double outlet_p = p.outlet.resistance_dyn_s_per_cm5 * q;
      const std::string what = std::string(law == WallLaw::kOlufsen ? "olufsen" : "sqrt_area") + ", r " +
                               std::to_string(r_in) + " -> " + std::to_string(r_out);
      const auto mean_p = [](const SimulationResult& r, int where) {
        const std::vector<double>& series = r.vessels[0].series[static_cast<std::size_t>(where)].p;
        double sum = 0.0;
        for (double x : series) sum += x;
        return sum / static_cast<double>(series.size());
      };
      EXPECT_NEAR(mean_p(coarse, 2), outlet_p, 1e-3 * outlet_p) << what;
      for (int where = 0; where < 3; ++where)
        EXPECT_NEAR(mean_p(coarse, where), mean_p(fine, where), 1e-3 * outlet_p)
            << what << ", point " << where;
    }
  }
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("hepaflow-solver-grid-" + std::to_string(::getpid()) + "-" + name);
}

TEST_F(SolverGrid, ParameterFileWithItsOwnPointsPerCmKeepsThatGrid) {
  const fs::path own = temp_file("own.toml");
  write_text_atomically(own, "[numerics]\npoints_per_cm = 7.0\n");
  EXPECT_EQ(read_parameters(own).numerics.grid, GridSpacing::kPointsPerCm);
  EXPECT_EQ(read_parameters(own).numerics.points_per_cm, 7.0);
  const fs::path both = temp_file("both.toml");
  write_text_atomically(both, "[numerics]\ngrid = \"wavelength\"\npoints_per_cm = 7.0\n");
  EXPECT_EQ(read_parameters(both).numerics.grid, GridSpacing::kWavelength);
  const fs::path none = temp_file("none.toml");
  write_text_atomically(none, "[numerics]\ncfl = 0.4\n");
  EXPECT_EQ(read_parameters(none).numerics.grid, GridSpacing::kWavelength);
  for (const fs::path& f : {own, both, none}) fs::remove(f);
}

}  // namespace
}  // namespace hepaflow::solver
