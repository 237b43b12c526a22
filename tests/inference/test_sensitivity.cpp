// Global sensitivity through the inference machinery, against closed forms: the Ishigami function's
// Sobol indices, the elementary effects of a linear model, mass conservation of the solver model, the
// solver model's outputs in any evaluation order, and the same files from 1 and 2 MPI ranks.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "inference/evaluate.h"
#include "inference/model.h"
#include "inference/sensitivity.h"
#include "pipeline/atomic_file.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/parameters.h"
#include "tests/inference/ishigami.h"
#include "tests/solver/solver_test_util.h"

namespace hepaflow::inference {
namespace {

namespace fs = std::filesystem;
using testing::IshigamiModel;

struct Sensitivity : ::testing::Test {
  void SetUp() override {
    Progress::set_quiet(true);
    dir = fs::temp_directory_path() / ("hepaflow_test_sensitivity_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

TEST_F(Sensitivity, IshigamiSobolIndicesMatchTheClosedForm) {
  // N = 2^14 base points (81920 runs). The Saltelli/Jansen estimators on a Sobol sequence are within
  // about 0.005 of the exact values at this N; 0.02 is the brief's tolerance.
  SensitivitySettings settings;
  settings.samples = 1 << 14;
  settings.bootstrap = 100;
  const MpiSession session;  // not under mpirun: local threads
  const SensitivityResult result =
      run_sensitivity(IshigamiModel{}, IshigamiModel::ranges(), settings, session);
  const auto exact = IshigamiModel::exact();
  ASSERT_EQ(result.indices.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const IndexRow& row = result.indices[i];
    std::printf("x%zu: S1 %.4f (exact %.4f) +- %.4f, ST %.4f (exact %.4f) +- %.4f\n", i + 1, row.s1,
                exact.s1[i], row.s1_ci, row.st, exact.st[i], row.st_ci);
    EXPECT_NEAR(row.s1, exact.s1[i], 0.02) << row.parameter;
    EXPECT_NEAR(row.st, exact.st[i], 0.02) << row.parameter;
    // The confidence intervals are real (positive) and cover the exact value at 3 half-widths.
    EXPECT_GT(row.s1_ci, 0.0);
    EXPECT_LT(std::abs(row.s1 - exact.s1[i]), 3.0 * row.s1_ci + 1e-3) << row.parameter;
  }
  // The output distribution: the mean of f over the cube is a/2 = 3.5 exactly.
  ASSERT_EQ(result.distributions.size(), 1u);
  EXPECT_NEAR(result.distributions[0].mean, IshigamiModel::kA / 2.0, 0.01);
  // The documented columns, one row per output and parameter.
  write_sensitivity(dir, result);
  const std::string sobol = read_text_file(dir / "sobol.csv");
  EXPECT_NE(sobol.find("\noutput,parameter,S1,S1_ci,ST,ST_ci\n"), std::string::npos) << sobol;
  EXPECT_NE(sobol.find("\nf,x3,"), std::string::npos) << sobol;
  EXPECT_TRUE(fs::exists(dir / "plots" / "f.png"));
}

// f = Σ c_j x_j: every elementary effect of x_j is c_j·(max_j − min_j) per unit of the scaled range.
class LinearModel : public Model {
 public:
  std::vector<std::string> parameter_names() const override { return {"a", "b", "c"}; }
  std::vector<std::string> output_names() const override { return {"f"}; }
  std::vector<double> evaluate(const std::vector<double>& x) const override {
    return {2.0 * x[0] - 3.0 * x[1] + 0.5 * x[2]};
  }
};

TEST_F(Sensitivity, MorrisEffectsOfALinearModelAreItsSlopes) {
  std::vector<ParameterRange> ranges(3);
  const double widths[3] = {1.0, 4.0, 10.0};
  for (std::size_t j = 0; j < 3; ++j) {
    ranges[j].key.text = std::string(1, static_cast<char>('a' + j));
    ranges[j].min = 1.0;
    ranges[j].max = 1.0 + widths[j];
    ranges[j].scale = Scale::kLinear;
  }
  SensitivitySettings settings;
  settings.method = SensitivityMethod::kMorris;
  settings.samples = 20;
  const SensitivityResult result = run_sensitivity(LinearModel{}, ranges, settings, MpiSession{});
  const double slopes[3] = {2.0, -3.0, 0.5};
  for (std::size_t j = 0; j < 3; ++j) {
    const double ee = slopes[j] * widths[j];
    // Round-off only: f is linear, Δ = 2/3 of the unit range.
    EXPECT_NEAR(result.indices[j].mu, ee, 1e-9 * std::abs(ee));
    EXPECT_NEAR(result.indices[j].mu_star, std::abs(ee), 1e-9 * std::abs(ee));
    EXPECT_NEAR(result.indices[j].sigma, 0.0, 1e-9 * std::abs(ee));
  }
  EXPECT_EQ(result.outputs.size(), 20u * 4u);
}

TEST_F(Sensitivity, LogRangesAreSampledUniformlyInTheLogarithm) {
  std::vector<ParameterRange> ranges(1);
  ranges[0].key.text = "r";
  ranges[0].min = 1e-3;
  ranges[0].max = 1e1;
  ranges[0].scale = Scale::kLog;
  const SensitivityDesign design = sobol_design(ranges, 4096);
  double mean_log = 0.0;
  for (std::size_t idx = 0; idx < 2 * design.n_base; ++idx) {
    const double x = design.points[idx][0];
    ASSERT_GE(x, 1e-3);
    ASSERT_LE(x, 1e1);
    mean_log += std::log10(x);
  }
  mean_log /= static_cast<double>(2 * design.n_base);
  // Uniform in log10 on [−3, 1]: mean −1; a Sobol sequence's error at 8192 points is ~1e-3.
  EXPECT_NEAR(mean_log, -1.0, 5e-3);
}

TEST_F(Sensitivity, ResultsDoNotDependOnTheNumberOfThreads) {
  SensitivitySettings settings;
  settings.samples = 512;
  settings.threads = 1;
  const SensitivityResult one =
      run_sensitivity(IshigamiModel{}, IshigamiModel::ranges(), settings, MpiSession{});
  settings.threads = 3;
  const SensitivityResult three =
      run_sensitivity(IshigamiModel{}, IshigamiModel::ranges(), settings, MpiSession{});
  EXPECT_EQ(one.outputs, three.outputs);
  for (std::size_t i = 0; i < one.indices.size(); ++i) {
    EXPECT_EQ(one.indices[i].s1, three.indices[i].s1);
    EXPECT_EQ(one.indices[i].st_ci, three.indices[i].st_ci);
  }
}

TEST_F(Sensitivity, OneAndTwoMpiRanksWriteIdenticalFiles) {
  if (std::system("command -v mpirun > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "mpirun not found: the 2-rank comparison is not run (install openmpi-bin)";
  }
  const std::string exe = ISHIGAMI_EXE;
  const fs::path one = dir / "one", two = dir / "two";
  ASSERT_EQ(std::system((exe + " " + one.string() + " sobol 1000 > /dev/null").c_str()), 0);
  std::string mpirun = "mpirun -n 2 --oversubscribe";
  if (::geteuid() == 0) mpirun += " --allow-run-as-root";
  const std::string command =
      mpirun + " " + exe + " " + two.string() + " sobol 1000 > " + (dir / "mpi.log").string() + " 2>&1";
  const int status = std::system(command.c_str());
  ASSERT_EQ(status, 0) << command << "\n" << read_text_file(dir / "mpi.log");
  // Both ranks ran: each prints its line.
  const std::string log = read_text_file(dir / "mpi.log");
  EXPECT_NE(log.find("rank 0 of 2"), std::string::npos) << log;
  EXPECT_NE(log.find("rank 1 of 2"), std::string::npos) << log;
  for (const char* name : {"samples.csv", "sobol.csv", "distributions.csv"}) {
    EXPECT_EQ(read_text_file(one / name), read_text_file(two / name)) << name;
  }
}

// The solver model of the 3-vessel portal-like tree (healthy HLHS parameters and inflow) over `keys`,
// each run `periods` fixed periods of 2048 steps.
std::unique_ptr<SolverModel> three_vessel_model(const std::vector<ParameterKey>& keys,
                                                const std::vector<OutputQuantity>& outputs, int periods) {
  const fs::path inflow_file = "sample_data/inflow/hlhs_portal_vein.csv";
  auto model = std::make_unique<SolverModel>(
      solver::testing::three_vessel_tree(),
      solver::read_parameters("sample_data/params/healthy_hlhs/portal_vein.toml"), "portal_vein.toml",
      solver::read_inflow_samples(inflow_file), inflow_file, keys, outputs);
  model->settings().min_steps_per_period = 2048;
  model->settings().fixed_periods = periods;
  return model;
}

// A sample's outputs depend on the sample only (inference/evaluate.h), so the order in which points are
// evaluated, and which points one model instance has run before, cannot change them: the solver model's
// outputs at four points, evaluated forwards on one instance and in a shuffled order on another (on 2
// threads, so that runs overlap), are the same bits.
TEST_F(Sensitivity, SolverOutputsDoNotDependOnTheEvaluationOrder) {
  const std::vector<ParameterKey> keys = {parse_parameter_key("outlet.lrr", "test", "key 0"),
                                          parse_parameter_key("wall.k3_g_per_cm_s2", "test", "key 1")};
  const std::vector<OutputQuantity> outputs = {{0, Location::kMid, Quantity::kPMean},
                                               {0, Location::kMid, Quantity::kPPulse},
                                               {1, Location::kDist, Quantity::kQMean}};
  const auto make_model = [&] { return three_vessel_model(keys, outputs, 3); };
  const std::vector<std::vector<double>> points = {{30.0, 2e5}, {60.0, 8e5}, {45.0, 4e5}, {30.0, 8e5}};
  const std::unique_ptr<SolverModel> forwards_model = make_model();
  std::vector<std::vector<double>> forwards;
  for (const std::vector<double>& x : points) forwards.push_back(forwards_model->evaluate(x));

  const std::vector<std::size_t> shuffled = {2, 0, 3, 1};
  std::vector<std::vector<double>> shuffled_points;
  for (std::size_t i : shuffled) shuffled_points.push_back(points[i]);
  const std::unique_ptr<SolverModel> shuffled_model = make_model();
  const std::vector<Evaluation> evaluations =
      evaluate_points(*shuffled_model, shuffled_points, 0, shuffled_points.size(), 2, "");
  for (std::size_t j = 0; j < shuffled.size(); ++j) {
    ASSERT_TRUE(evaluations[j].error.empty()) << evaluations[j].error;
    EXPECT_EQ(evaluations[j].outputs, forwards[shuffled[j]]) << "point " << shuffled[j];
  }
}

// Runs whose trees do not change share their impulse responses (solver/impulse_cache.h): over a
// vessel stiffness, every run after the first builds none, and a run from the cache gives the same
// bits as one that computed its own.
TEST_F(Sensitivity, RunsWithTheSameTreesShareTheirImpulseResponses) {
  const std::vector<ParameterKey> keys = {parse_parameter_key("wall.k3_g_per_cm_s2", "test", "key 0")};
  const std::vector<OutputQuantity> outputs = {{0, Location::kMid, Quantity::kPMean},
                                               {0, Location::kMid, Quantity::kPPulse}};
  const auto make_model = [&] { return three_vessel_model(keys, outputs, 2); };
  const std::unique_ptr<SolverModel> ensemble = make_model();
  std::vector<double> last;
  for (const double k3 : {2e5, 4e5, 8e5}) last = ensemble->evaluate({k3});
  const std::size_t n_terminals = solver::testing::three_vessel_tree().terminal_ids().size();
  // One response per distinct tree (terminals of equal radius share one), and the second and third
  // runs take every outlet's from the cache (the first may find some too: its outlets are built on
  // several threads).
  EXPECT_LE(ensemble->impulse_cache().size(), n_terminals);
  EXPECT_GE(ensemble->impulse_cache().hits(), 2 * n_terminals);
  EXPECT_EQ(make_model()->evaluate({8e5}), last);
}

// The solver as the model, through the `hepaflow sensitivity` driver: on every sample the terminal
// outflows add up to the inflow's mean (mass conservation of the periodic state), whatever the
// parameters.
TEST_F(Sensitivity, SolverDriverConservesMassOnEverySample) {
  Network n;
  n.name = "tree";
  n.length_unit = LengthUnit::kCentimetre;
  using solver::testing::make_vessel;
  n.vessels = {make_vessel(0, std::nullopt, {1, 2}, 4.0, 0.40, 0.38),
               make_vessel(1, 0, {}, 3.0, 0.32, 0.30, 4.0), make_vessel(2, 0, {}, 2.5, 0.27, 0.25, 4.0)};
  write_network(dir / "network.json", n);
  std::ofstream(dir / "ranges.toml")
      << "[[parameter]]\nkey = \"outlet.lrr\"\nmin = 30\nmax = 60\n\n"
         "[[parameter]]\nkey = \"wall.k3_g_per_cm_s2\"\nmin = 2e5\nmax = 8e5\n";
  std::ofstream(dir / "params.toml") << read_text_file("sample_data/params/healthy_hlhs/portal_vein.toml")
                                     << "\n";
  SensitivityOptions options;
  options.network = dir / "network.json";
  options.params = dir / "params.toml";
  options.inflow = "sample_data/inflow/hlhs_portal_vein.csv";
  options.ranges = dir / "ranges.toml";
  options.output = dir / "out";
  options.method = SensitivityMethod::kMorris;
  options.samples = 2;
  sensitivity(options);
  for (const char* name : {"samples.csv", "morris.csv", "distributions.csv", "manifest.json"}) {
    EXPECT_TRUE(fs::exists(options.output / name)) << name;
  }
  const double inflow_mean = solver::read_inflow("sample_data/inflow/hlhs_portal_vein.csv", 0.615).mean();
  // samples.csv: sample, block, 2 parameters, then root p_mean, p_pulse, wss, q of terminals 1 and 2.
  std::ifstream in(options.output / "samples.csv");
  std::string line;
  int n_rows = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("sample", 0) == 0) continue;
    std::vector<double> values;
    std::stringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) values.push_back(std::atof(field.c_str()));
    ASSERT_EQ(values.size(), 9u) << line;
    // The recorded distal-point means, 2048 samples per period, against the exact inflow mean: 0.5 %.
    EXPECT_NEAR((values[7] + values[8]) / inflow_mean, 1.0, 5e-3) << line;
    EXPECT_GT(values[4], 0.0);  // a pulse
    ++n_rows;
  }
  EXPECT_EQ(n_rows, 2 * 3);
}

}  // namespace
}  // namespace hepaflow::inference
