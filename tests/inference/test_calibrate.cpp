// Calibration recovers parameters that produced its targets: targets made by the solver itself (run to
// periodicity with its own automatic time step, as `hepaflow solve` does) at known values of an outlet
// parameter (the structured trees' length-to-radius ratio lrr) and a wall stiffness (k3), and a fit
// started 40-60 % away from them. (Not r_min: a tree's depth is a whole number of generations, so every
// output is piecewise constant in r_min and only its plateau can be found.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>

#include "inference/calibrate.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/parameter_writer.h"
#include "solver/simulation.h"
#include "tests/solver/solver_test_util.h"

namespace hepaflow::inference {
namespace {

namespace fs = std::filesystem;
using solver::testing::three_vessel_tree;

constexpr double kTrueLrr = 42.0;  // outlet.lrr
constexpr double kTrueK3 = 4.0e5;  // wall.k3_g_per_cm_s2, g/(cm s^2)

struct Fixture : ::testing::Test {
  void SetUp() override {
    Progress::set_quiet(true);
    dir = fs::temp_directory_path() / ("hepaflow_test_calibrate_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    params = solver::read_parameters("sample_data/params/healthy_hlhs/portal_vein.toml");
    // The default (wavelength) grid keeps each run short; the fit sees the same grid as the measurements.
  }
  void TearDown() override { fs::remove_all(dir); }
  // The "measurements": the solver at the true values, to periodicity, automatic Δt.
  solver::SimulationResult measured_at_truth(const Network& network, const fs::path& inflow_file) const {
    solver::SolverParameters truth = params;
    truth.outlet.tree.lrr = kTrueLrr;
    truth.wall.k3_g_per_cm_s2 = kTrueK3;
    return solver::simulate(network, truth, solver::read_inflow(inflow_file, truth.flow.period_s));
  }
  fs::path dir;
  solver::SolverParameters params;
};

// A calibration of `dir`/targets.toml from a perturbed start (lrr 60 % high, k3 40 % low), into
// `dir`/out.
CalibrateOptions calibration_options(const fs::path& dir, const Network& network,
                                     const solver::SolverParameters& params, const fs::path& inflow_file) {
  solver::SolverParameters start = params;
  start.outlet.tree.lrr = 1.6 * kTrueLrr;
  start.wall.k3_g_per_cm_s2 = 0.6 * kTrueK3;
  solver::write_parameters(dir / "start.toml", start, {"test start"});
  write_network(dir / "network.json", network);
  CalibrateOptions options;
  options.network = dir / "network.json";
  options.params = dir / "start.toml";
  options.inflow = inflow_file;
  options.targets = dir / "targets.toml";
  options.output = dir / "out";
  return options;
}

TEST_F(Fixture, RecoversTwoParametersToOnePercentFromAPerturbedStart) {
  const Network network = three_vessel_tree();
  const fs::path inflow_file = "sample_data/inflow/hlhs_portal_vein.csv";

  const solver::SimulationResult measured = measured_at_truth(network, inflow_file);
  struct Spec {
    int vessel;
    Location location;
    Quantity quantity;
  };
  const std::vector<Spec> specs = {{0, Location::kProx, Quantity::kPMean},
                                   {0, Location::kProx, Quantity::kPPulse},
                                   {1, Location::kDist, Quantity::kPMean},
                                   {2, Location::kDist, Quantity::kPPulse}};
  std::ofstream targets(dir / "targets.toml");
  for (const Spec& s : specs) {
    const OutputQuantity output{s.vessel, s.location, s.quantity};
    const double value = quantity_value(measured, output);
    targets << "[[target]]\nvessel = " << s.vessel << "\nlocation = \""
            << options_detail::enum_name(s.location) << "\"\nquantity = \""
            << options_detail::enum_name(s.quantity) << "\"\nvalue = " << value
            << "\nsd = " << 0.01 * std::abs(value) << "\n\n";
  }
  targets << "[[free]]\nkey = \"outlet.lrr\"\nmin = 20\nmax = 100\nscale = \"log\"\n\n"
          << "[[free]]\nkey = \"wall.k3_g_per_cm_s2\"\nmin = 1e5\nmax = 2e6\nscale = \"log\"\n";
  targets.close();

  const CalibrateOptions options = calibration_options(dir, network, params, inflow_file);
  const CalibrationResult result = calibrate(options);

  // The calibrated file is a parameter file that `solve` reads, holding the recovered values. 1 %: the
  // brief's tolerance; the model of the fit differs from the measurements' only by its fixed period
  // count and Δt (periodicity tolerance 1e-3 of the pulse), far below that.
  const solver::SolverParameters fitted = solver::read_parameters(options.output / "params.toml");
  EXPECT_NEAR(fitted.outlet.tree.lrr / kTrueLrr, 1.0, 0.01);
  EXPECT_NEAR(fitted.wall.k3_g_per_cm_s2 / kTrueK3, 1.0, 0.01);
  EXPECT_EQ(fitted.wall.k1_g_per_cm_s2, params.wall.k1_g_per_cm_s2);  // the rest unchanged
  EXPECT_EQ(fitted.outlet.tree.r_min_cm, params.outlet.tree.r_min_cm);
  EXPECT_LT(result.chi2_fit, 1e-2 * result.chi2_start);
  std::printf("calibrate: lrr %.6g (true %.6g), k3 %.6g (true %.6g), chi2 %.3g -> %.3g in %zu runs\n",
              fitted.outlet.tree.lrr, kTrueLrr, fitted.wall.k3_g_per_cm_s2, kTrueK3, result.chi2_start,
              result.chi2_fit, result.history.size());

  // The files of the stage.
  for (const char* name : {"residuals.csv", "sensitivity.csv", "correlations.csv", "convergence.csv",
                           "convergence.png", "parameters.csv", "manifest.json"}) {
    EXPECT_TRUE(fs::exists(options.output / name)) << name;
  }
  const CsvTable convergence = read_csv(options.output / "convergence.csv");
  EXPECT_EQ(convergence.rows.size(), result.history.size());
  // Both parameters are determined (full rank), and a parameter is perfectly correlated with itself.
  EXPECT_EQ(result.rank, 2);
  EXPECT_NEAR(result.correlation[0][0], 1.0, 1e-12);
  EXPECT_LT(std::abs(result.correlation[0][1]), 1.0);
  // The mean pressure rises with lrr (longer segments, more resistance, Poiseuille): the sign of a
  // physical sensitivity, not one the code chose.
  EXPECT_GT(result.jacobian[0][0], 0.0);
}

// The same recovery from waveforms alone: the root's inlet pressure and a daughter's distal flow over
// the period, as CSV files written from the solver's own series (t = 0 at the start of the inflow
// period), each resampled at 16 points.
TEST_F(Fixture, RecoversTwoParametersFromWaveformsToOnePercent) {
  const Network network = three_vessel_tree();
  const fs::path inflow_file = "sample_data/inflow/hlhs_portal_vein.csv";
  const solver::SimulationResult measured = measured_at_truth(network, inflow_file);
  auto write_waveform = [&](const fs::path& file, const std::vector<double>& y, const char* column,
                            double scale) {
    std::ofstream out(file);
    out << "# from the solver at the true parameters\nt_s," << column << "\n";
    for (std::size_t k = 0; k <= y.size(); ++k) {  // the last row is t = T, the period's end
      out << std::setprecision(17) << static_cast<double>(k) * measured.sample_dt_s << ","
          << y[k % y.size()] * scale << "\n";
    }
  };
  const std::vector<double>& p_inlet = measured.vessels[0].series[0].p;
  write_waveform(dir / "inlet_p.csv", p_inlet, "p_mmHg", 1.0 / solver::kDynPerCm2PerMmHg);
  write_waveform(dir / "daughter_q.csv", measured.vessels[1].series[2].q, "q_ml_s", 1.0);
  const auto [p_lo, p_hi] = std::minmax_element(p_inlet.begin(), p_inlet.end());
  const double pulse_mmHg = (*p_hi - *p_lo) / solver::kDynPerCm2PerMmHg;
  std::ofstream targets(dir / "targets.toml");
  targets << "[[target]]\nvessel = 0\nlocation = \"prox\"\nwaveform = \"inlet_p.csv\"\npoints = 16\nsd = "
          << 0.01 * pulse_mmHg << "\n\n"
          << "[[target]]\nvessel = 1\nlocation = \"dist\"\nwaveform = \"daughter_q.csv\"\npoints = 16\nsd = "
             "0.01\n\n"
          << "[[free]]\nkey = \"outlet.lrr\"\nmin = 20\nmax = 100\n\n"
          << "[[free]]\nkey = \"wall.k3_g_per_cm_s2\"\nmin = 1e5\nmax = 2e6\n";
  targets.close();
  const CalibrateOptions options = calibration_options(dir, network, params, inflow_file);
  const CalibrationResult result = calibrate(options);
  const solver::SolverParameters fitted = solver::read_parameters(options.output / "params.toml");
  // 1 %: the brief's tolerance, as above.
  EXPECT_NEAR(fitted.outlet.tree.lrr / kTrueLrr, 1.0, 0.01);
  EXPECT_NEAR(fitted.wall.k3_g_per_cm_s2 / kTrueK3, 1.0, 0.01);
  EXPECT_LT(result.chi2_fit, 1e-2 * result.chi2_start);
  // Every resampled point is one residual, with its phase.
  std::ifstream residuals(options.output / "residuals.csv");
  std::vector<std::string> rows;
  for (std::string line; std::getline(residuals, line);) {
    if (!line.empty() && line[0] != '#') rows.push_back(line);
  }
  ASSERT_EQ(rows.size(), 1u + 32u);  // the header, then 16 points of each waveform
  EXPECT_EQ(rows[5].substr(rows[5].rfind(',')), ",0.25") << rows[5];  // point 4 of 16
  EXPECT_NE(rows[5].find(",p_waveform_mmHg,"), std::string::npos) << rows[5];
  std::printf(
      "calibrate (waveforms): lrr %.6g, k3 %.6g, chi2 %.3g -> %.3g in %zu runs, %.2f periods per run\n",
      fitted.outlet.tree.lrr, fitted.wall.k3_g_per_cm_s2, result.chi2_start, result.chi2_fit,
      result.history.size(), static_cast<double>(result.total_periods) / result.n_runs);
}

TEST_F(Fixture, BadWaveformFilesNameTheFileAndTheRow) {
  const std::string free = "[[free]]\nkey = \"outlet.lrr\"\nmin = 20\nmax = 100\n";
  const fs::path targets = dir / "targets.toml";
  std::ofstream(targets) << free
                         << "[[target]]\nvessel = 0\nlocation = \"mid\"\nwaveform = \"w.csv\"\nsd = 0.5\n";
  auto expect_error = [&](const std::string& csv, const std::string& item) {
    std::ofstream(dir / "w.csv") << csv;
    try {
      read_targets(targets, 0.6);
      FAIL() << "accepted: " << csv;
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), dir / "w.csv") << e.what();
      EXPECT_EQ(e.item().rfind(item, 0), 0u) << e.what();
    }
  };
  expect_error("t_s,p_mmHg\n0,10\n0.3,12\n0.3,11\n0.6,10\n", "row 3");  // t does not increase
  expect_error("t_s,p_mmHg\n0,10\n0.3,12\n0.5,10\n", "row 3");          // ends before T = 0.6 s
  expect_error("t_s,p_mmHg\n0.1,10\n0.3,12\n0.6,10\n", "row 1");        // starts after t = 0
  expect_error("t_s,pressure\n0,10\n0.6,10\n", "header");               // no p_mmHg or q_ml_s
  expect_error("t_s,p_mmHg\n0,10\n0.3,abc\n0.6,10\n", "line");          // read_csv: not a number
  // A good file: 20 points by default, the targets file's vessel, location and sd.
  std::ofstream(dir / "w.csv") << "t_s,q_ml_s\n0,1\n0.3,3\n0.6,1\n";
  const TargetsFile good = read_targets(targets, 0.6);
  ASSERT_EQ(good.targets.size(), 20u);
  EXPECT_EQ(good.targets[5].waveform->signal, WaveformSignal::kFlow);
  EXPECT_DOUBLE_EQ(good.targets[5].value, 2.0);  // phase 0.25: t = 0.15 s, halfway from 1 to 3
}

TEST_F(Fixture, BadTargetsFilesNameTheFileAndTheEntry) {
  auto expect_error = [&](const std::string& text, const std::string& item) {
    const fs::path file = dir / "bad.toml";
    std::ofstream(file) << text;
    try {
      read_targets(file);
      FAIL() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.item(), item) << e.what();
    }
  };
  const std::string target =
      "[[target]]\nvessel = 0\nlocation = \"mid\"\nquantity = \"p_mean_mmHg\"\nvalue = 10\nsd = 0.5\n";
  const std::string free = "[[free]]\nkey = \"outlet.r_min_cm\"\nmin = 0.002\nmax = 0.05\n";
  expect_error(target + "[[free]]\nkey = \"outlet.r_mn_cm\"\nmin = 0.002\nmax = 0.05\n", "free[0].key");
  expect_error(target + "[[free]]\nkey = \"outlet.r_min_cm\"\nmin = 0.0\nmax = 0.05\n", "free[0].min");
  expect_error(
      free +
          "[[target]]\nvessel = 0\nlocation = \"middle\"\nquantity = \"p_mean_mmHg\"\nvalue = 10\nsd = 1\n",
      "target[0].location");
  expect_error(
      free + "[[target]]\nvessel = 0\nlocation = \"mid\"\nquantity = \"p_mean_mmHg\"\nvalue = 10\nsd = 0\n",
      "target[0].sd");
  expect_error(free, "target");
  // Issue 16 (found by the bad-input sweep): a value of 1e300 made χ² infinite for every run, and
  // calibrate failed drawing an empty convergence plot. A million in any quantity's unit is refused.
  expect_error(
      free +
          "[[target]]\nvessel = 0\nlocation = \"mid\"\nquantity = \"p_mean_mmHg\"\nvalue = 1e300\nsd = 1\n",
      "target[0].value");
  expect_error(
      free + "[[target]]\nvessel = 0\nlocation = \"mid\"\nquantity = \"q_mean_ml_s\"\nvalue = 1\nsd = 2e6\n",
      "target[0].sd");
}

}  // namespace
TEST(CalibrateOptionsCheck, PeriodsBeyondTheLimitAreRefused) {
  // Issue 16 (found by the bad-input sweep): `--periods 1e9` ran past any time limit.
  CalibrateOptions options;
  options.network = "n.json";
  options.params = "p.toml";
  options.inflow = "q.csv";
  options.targets = "t.toml";
  options.output = "out";
  options.periods = kMostPeriods + 1;
  EXPECT_THROW(options.check(), OptionError);
  options.periods = kMostPeriods;
  EXPECT_NO_THROW(options.check());
}

}  // namespace hepaflow::inference
