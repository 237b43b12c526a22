// The solver on whole problems: the published common-carotid benchmark (RCR identity at periodicity),
// structured-tree outlets (mean pressure from Z(0), fast = naive convolution), the parameter and
// Olufsen-format readers and the solve driver's files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <numbers>
#include <numeric>
#include <string>

#include "graph/network.h"
#include "pipeline/atomic_file.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "solver/impedance_command.h"
#include "solver/inflow.h"
#include "solver/model.h"
#include "solver/olufsen_format.h"
#include "solver/parameters.h"
#include "solver/results.h"
#include "solver/simulation.h"
#include "solver/solve.h"
#include "solver/structured_tree.h"
#include "tests/option_test_util.h"
#include "tests/solver/solver_test_util.h"

namespace hepaflow::solver {
namespace {

namespace fs = std::filesystem;
using testing::single_vessel;

class SolverNetworks : public ::testing::Test {
 protected:
  void SetUp() override { Progress::set_quiet(true); }
};

double mean_of(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

fs::path temp_folder(const std::string& name) {
  const fs::path folder =
      fs::temp_directory_path() / ("hepaflow-solver-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(folder);
  fs::create_directories(folder);
  return folder;
}

const fs::path kBenchmarks = "sample_data/benchmarks";

TEST_F(SolverNetworks, CommonCarotidMeanPressureIsFlowTimesTotalResistance) {
  const fs::path dir = kBenchmarks / "common_carotid";
  const SolverParameters p = read_parameters(dir / "params.toml");
  const InflowWaveform inflow = read_inflow(dir / "inflow.csv", p.flow.period_s);
  const SimulationResult r = simulate(read_network(dir / "network.json"), p, inflow);
  const PointSeries& dist = r.vessels[0].series[2];
  const double q_mean = mean_of(dist.q);
  const double p_mean = mean_of(dist.p);
  const double expected = p.outlet.p_venous_mmHg * kDynPerCm2PerMmHg +
                          q_mean * (p.outlet.r1_dyn_s_per_cm5 + p.outlet.r2_dyn_s_per_cm5);
  std::printf("common carotid: %d periods, mean q %.4f mL/s, mean p %.3f mmHg, q (R1+R2) %.3f mmHg\n",
              r.n_periods, q_mean, p_mean / kDynPerCm2PerMmHg, expected / kDynPerCm2PerMmHg);
  // Over a periodic cycle C·dp_c/dt averages to zero, so mean(p) = p_v + (R1+R2)·mean(q); the residual
  // drift of one period is below the periodicity tolerance (1e-3 of the pulse, ~0.04 mmHg of ~95).
  EXPECT_NEAR(p_mean, expected, 2e-3 * expected);
  // And the outflow equals the inflow over the cycle (volume stored in the tube returns to its start).
  EXPECT_NEAR(q_mean, inflow.mean(), 5e-3 * inflow.mean());
}

TEST_F(SolverNetworks, UpperThoracicAortaReachesPeriodicityWithTheRcrIdentity) {
  const fs::path dir = kBenchmarks / "upper_thoracic_aorta";
  const SolverParameters p = read_parameters(dir / "params.toml");
  const InflowWaveform inflow = read_inflow(dir / "inflow.csv", p.flow.period_s);
  const SimulationResult r = simulate(read_network(dir / "network.json"), p, inflow);
  EXPECT_LT(r.periodicity_error, p.numerics.periodicity_tolerance);
  const PointSeries& dist = r.vessels[0].series[2];
  const double expected = mean_of(dist.q) * (p.outlet.r1_dyn_s_per_cm5 + p.outlet.r2_dyn_s_per_cm5);
  // As for the carotid: exact at periodicity up to the periodicity tolerance.
  EXPECT_NEAR(mean_of(dist.p), expected, 2e-3 * expected);
}

TEST_F(SolverNetworks, ImpossibleFlowIsRefusedBeforeTimeStepping) {
  // 3 L/s into a 2 mm artery: its steady flow would be supercritical, which no time step can fix.
  SolverParameters p;
  p.outlet.kind = OutletKind::kResistance;
  p.outlet.resistance_dyn_s_per_cm5 = 100.0;
  SimulationOptions options;
  options.initial_state = InitialState::kRest;
  try {
    simulate(single_vessel(5.0, 0.2, 0.2), p, InflowWaveform::constant(3000.0, p.flow.period_s), options);
    FAIL() << "an impossible flow must stop the solver";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "vessel 0");
    // Refused by the plan, before any step: the steady state of that flow has no solution.
    EXPECT_NE(e.problem().find("the mean inflow"), std::string::npos) << e.problem();
  }
}

// Issue 16: a vessel 1000 times too long (5.5 m) ran 40 periods and was refused as "not periodic",
// naming the parameter file's numerics.max_periods. A wave crossing such a network takes longer than
// a period, which is the network's doing: the error names the far vessel and the round trip.
TEST_F(SolverNetworks, NotPeriodicBecauseWavesCannotCrossTheNetworkInAPeriodNamesTheNetwork) {
  SolverParameters p;
  p.outlet.kind = OutletKind::kResistance;
  p.outlet.resistance_dyn_s_per_cm5 = 1000.0;
  p.numerics.max_periods = 3;
  p.numerics.min_periods = 1;
  const InflowWaveform inflow({0.0, 0.2, p.flow.period_s}, {5.0, 15.0, 5.0}, p.flow.period_s);
  const auto item_and_problem = [&](double length_cm) -> std::pair<std::string, std::string> {
    try {
      simulate(single_vessel(length_cm, 0.3, 0.3), p, inflow);
    } catch (const NotPeriodic& e) {
      return {e.item(), e.problem()};
    }
    return {"periodic", ""};
  };
  const auto [item, problem] = item_and_problem(550.0);
  EXPECT_EQ(item, "vessel 0") << problem;
  EXPECT_NE(problem.find("periods from the root to here and back"), std::string::npos) << problem;
}

TEST_F(SolverNetworks, CflViolationDuringTheRunRestartsWithSmallerStepOrNamesVesselAndTime) {
  // A soft olufsen wall (c0 = 200 cm/s) at a Courant number of 0.98, a reflecting outlet and a flow
  // swinging ±20 mL/s about 1 mL/s: the backflow narrows the tube, which stiffens it (c ∝ A^{-1/4}),
  // beyond what the plan's steady state foresees, and the CFL bound breaks mid-run (found by a sweep
  // over wall speed, outlet reflection and swing).
  SolverParameters p = testing::sqrt_area_parameters(200.0, 0.3, 0.8);
  p.wall.law = WallLaw::kOlufsen;
  p.wall.k1_g_per_cm_s2 = 0.0;
  p.wall.k3_g_per_cm_s2 = 1.5 * p.blood.density_g_per_cm3 * 200.0 * 200.0;
  p.numerics.cfl = 0.98;
  p.outlet.kind = OutletKind::kResistance;
  p.outlet.resistance_dyn_s_per_cm5 = 10.0 * p.blood.density_g_per_cm3 * 200.0 / (std::numbers::pi * 0.09);
  std::vector<double> t, q;
  for (int i = 0; i <= 200; ++i) {
    t.push_back(0.8 * i / 200.0);
    q.push_back(1.0 + 20.0 * std::sin(2.0 * std::numbers::pi * i / 200.0));
  }
  const InflowWaveform pulse(t, q, 0.8);
  SimulationOptions options;
  options.fixed_periods = 2;
  const SimulationResult r = simulate(single_vessel(10.0, 0.3, 0.3), p, pulse, options);
  EXPECT_GE(r.n_cfl_restarts, 1);
  EXPECT_GT(r.n_steps_per_period,
            plan_simulation(single_vessel(10.0, 0.3, 0.3), p, pulse).n_steps_per_period);
  options.max_cfl_restarts = 0;
  try {
    simulate(single_vessel(10.0, 0.3, 0.3), p, pulse, options);
    FAIL() << "a CFL violation with no restart left must stop the solver";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "vessel 0");
    EXPECT_NE(e.problem().find("CFL"), std::string::npos) << e.problem();
    EXPECT_NE(e.problem().find("at t = "), std::string::npos) << e.problem();
  }
}

TEST_F(SolverNetworks, StructuredTreeOutletMeanPressureAndFastEqualsNaive) {
  SolverParameters p;  // the paper's defaults: olufsen wall, Stokes profile, structured-tree outlets
  p.wall.p0_mmHg = 75.0;
  p.outlet.tree.r_min_cm = 0.02;
  p.numerics.grid = GridSpacing::kPointsPerCm;
  p.numerics.points_per_cm = 5.0;
  const Network network = single_vessel(4.0, 0.2, 0.18);
  std::vector<double> t, q;
  for (int i = 0; i <= 200; ++i) {
    const double w = 2.0 * std::numbers::pi * i / 200.0;
    t.push_back(p.flow.period_s * i / 200.0);
    q.push_back(4.0 + 2.0 * std::sin(w) + std::sin(2.0 * w));
  }
  const InflowWaveform inflow(t, q, p.flow.period_s);
  SimulationOptions fast_options;
  fast_options.fixed_periods = 4;
  SimulationOptions naive_options = fast_options;
  naive_options.naive_convolution = true;
  const SimulationResult fast = simulate(network, p, inflow, fast_options);
  const SimulationResult naive = simulate(network, p, inflow, naive_options);
  double max_difference = 0.0, max_pressure = 0.0;
  for (std::size_t m = 0; m < fast.vessels[0].series[2].p.size(); ++m) {
    max_difference =
        std::max(max_difference, std::abs(fast.vessels[0].series[2].p[m] - naive.vessels[0].series[2].p[m]));
    max_pressure = std::max(max_pressure, std::abs(naive.vessels[0].series[2].p[m]));
  }
  // The two convolutions differ by rounding only (FFT vs direct sums, ~1e-13 relative per step); after
  // thousands of steps of a stable scheme the difference stays far below 1e-9 of the pressure.
  EXPECT_LT(max_difference, 1e-9 * max_pressure);

  // Run to periodicity: the mean outlet pressure is p0 + Z(0)·mean(q), Z(0) the tree's resistance.
  const SimulationResult r = simulate(network, p, inflow);
  StructuredTreeParameters tree;
  tree.root_radius_cm = 0.18;
  tree.r_min_cm = p.outlet.tree.r_min_cm;
  tree.period_s = p.flow.period_s;
  const double z0 = structured_tree_impedance(tree, {0.0}).front().real();
  const PointSeries& dist = r.vessels[0].series[2];
  const double expected = 75.0 * kDynPerCm2PerMmHg + z0 * mean_of(dist.q);
  // Δt·Σz_j equals Z(0) exactly (impulse_response_from_spectrum), so the discrete convolution of a
  // periodic flow has this mean up to the periodicity tolerance (1e-3 of the pulse pressure).
  EXPECT_NEAR(mean_of(dist.p), expected, 2e-3 * (expected - 75.0 * kDynPerCm2PerMmHg));
}

TEST_F(SolverNetworks, ReadsEveryShippedParameterFile) {
  for (const char* scenario : {"healthy_hlhs", "early_fald", "late_fald", "dorv"}) {
    for (const char* network : {"portal_vein", "hepatic_artery"}) {
      EXPECT_NO_THROW(
          read_parameters(fs::path("sample_data/params") / scenario / (std::string(network) + ".toml")));
    }
  }
  const SolverParameters bifurcation = read_parameters(kBenchmarks / "aortic_bifurcation" / "params.toml");
  EXPECT_EQ(bifurcation.wall_of(1).young_modulus_g_per_cm_s2, 7e6);
  EXPECT_EQ(bifurcation.wall_of(0).young_modulus_g_per_cm_s2, 5e6);
  const fs::path folder = temp_folder("params");
  write_text_atomically(folder / "bad.toml", "[wall]\nk4 = 1.0\n");
  try {
    read_parameters(folder / "bad.toml");
    FAIL() << "an unknown key must be an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "wall.k4");
  }
  write_text_atomically(folder / "bad2.toml", "[terminals.x]\nkind = \"rcr\"\n");
  EXPECT_THROW(read_parameters(folder / "bad2.toml"), Error);
  fs::remove_all(folder);
}

TEST_F(SolverNetworks, ReadsOlufsenTextNetworks) {
  const fs::path folder = temp_folder("olufsen");
  write_text_atomically(
      folder / "dimensions.txt",
      "% L r_in r_out (cm)\n4.0 0.5 0.45\n3.0, 0.35, 0.3\n2.5 0.3 0.28\n1.0 0.2 0.2\n1.2 0.18 0.17\n");
  write_text_atomically(folder / "connectivity.txt", "# parent daughters\n0 1 2\n2 3 4 0\n");
  const Network n = read_olufsen_network(folder / "connectivity.txt", folder / "dimensions.txt");
  ASSERT_EQ(n.vessels.size(), 5u);
  EXPECT_EQ(n.vessels[0].children, (std::vector<int>{1, 2}));
  EXPECT_EQ(n.vessels[2].children, (std::vector<int>{3, 4}));
  EXPECT_EQ(n.vessels[4].parent, 2);
  EXPECT_DOUBLE_EQ(n.vessels[1].radius_out, 0.3);
  EXPECT_EQ(n.length_unit, LengthUnit::kCentimetre);
  write_text_atomically(folder / "bad.txt", "0 1 2\n1 2\n");
  try {
    read_olufsen_network(folder / "bad.txt", folder / "dimensions.txt");
    FAIL() << "a vessel with two parents must be an Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "line 2");
  }
  write_text_atomically(folder / "dimensions_bad.txt", "4.0 0.5\n");
  EXPECT_THROW(read_olufsen_network(folder / "connectivity.txt", folder / "dimensions_bad.txt"), Error);
  fs::remove_all(folder);
}

TEST_F(SolverNetworks, SolveDriverWritesTheDocumentedFiles) {
  const fs::path dir = kBenchmarks / "aortic_bifurcation";
  const fs::path output = temp_folder("solve");
  SolveOptions options;
  options.network = dir / "network.json";
  options.params = dir / "params.toml";
  options.inflow = dir / "inflow.csv";
  options.output = output;
  const SimulationResult r = solve(options);
  const CsvTable summary = read_csv(output / "summary.csv");
  EXPECT_EQ(summary.header, (std::vector<std::string>{"vessel_id", "p_sys_mmHg", "p_dia_mmHg", "p_mean_mmHg",
                                                      "p_pulse_mmHg", "q_mean_ml_s", "wss_mean_Pa"}));
  ASSERT_EQ(summary.rows.size(), 3u);
  const CsvTable terminals = read_csv(output / "terminals.csv");
  ASSERT_EQ(terminals.rows.size(), 2u);
  // The outlet point of daughter 1 is 8.6 cm + 8.5 cm·(cos 30°, sin 30°) from the root's inlet, in mm.
  EXPECT_NEAR(terminals.rows[0][1], 86.0 + 85.0 * std::cos(std::numbers::pi / 6.0), 1e-6);
  EXPECT_NEAR(terminals.rows[0][2], 85.0 * 0.5, 1e-6);
  // Two identical daughters share the flow equally, and together carry the inflow.
  EXPECT_NEAR(terminals.rows[0][4], terminals.rows[1][4], 1e-6 * std::abs(terminals.rows[0][4]) + 1e-9);
  const CsvTable vessel = read_csv(output / "vessels" / "1.csv");
  EXPECT_EQ(vessel.header.size(), 13u);
  EXPECT_EQ(vessel.header[1], "p_prox_mmHg");
  EXPECT_EQ(vessel.header[12], "wss_dist_Pa");
  EXPECT_TRUE(fs::exists(output / "results.vtp"));
  EXPECT_TRUE(fs::exists(output / "plots" / "vessel_0_pressure.png"));
  EXPECT_TRUE(fs::exists(output / "manifest.json"));
  EXPECT_GT(r.n_periods, 1);
  fs::remove_all(output);
}

// A bad value names its option by the declared key: a flag on the command line, `solve.key` in a
// case file.
TEST(SolveOptions, BadValuesNameTheOption) {
  const auto error_of = [](const auto& options) { return test::option_error_of(options); };
  SolveOptions options;
  EXPECT_STREQ(error_of(options).as_flags().what(), "--network: is required");
  options.network = "net.json";
  options.params = "params.toml";
  options.inflow = "inflow.csv";
  options.output = "out";
  options.max_rows = 1;
  EXPECT_EQ(error_of(options).key(), "max_rows");
  EXPECT_STREQ(error_of(options).as_flags().what(), "--max-rows: must be at least 2");
  EXPECT_STREQ(error_of(options).in_file("case.toml", "solve").what(),
               "case.toml: solve.max_rows: must be at least 2");
  ImpedanceOptions impedance;
  impedance.harmonics = -1;
  EXPECT_STREQ(error_of(impedance).as_flags().what(), "--harmonics: must be >= 0, got -1");
  // A root of 1e300 cm was refused for its tree's "too many distinct segment sizes", naming no option.
  impedance.harmonics = 4;
  impedance.tree.root_radius_cm = 1e300;
  EXPECT_EQ(error_of(impedance).key(), "root_radius_cm");
  // A density, viscosity, period or lrr of 1e300 printed Z = NaN with exit 0: the flags are held to
  // the bounds of the parameter file's keys of the same names.
  using Setter = std::function<void(ImpedanceOptions&)>;
  const std::vector<std::pair<std::string, Setter>> huge = {
      {"density_g_per_cm3", [](ImpedanceOptions& o) { o.tree.density_g_per_cm3 = 1e300; }},
      {"viscosity_g_per_cm_s", [](ImpedanceOptions& o) { o.tree.viscosity_g_per_cm_s = 1e300; }},
      {"period_s", [](ImpedanceOptions& o) { o.tree.period_s = 1e300; }},
      {"lrr", [](ImpedanceOptions& o) { o.tree.lrr = 1e300; }}};
  for (const auto& [key, set] : huge) {
    ImpedanceOptions bad;
    bad.harmonics = 4;
    set(bad);
    EXPECT_EQ(error_of(bad).key(), key);
  }
}

// Issue 16, messages: an inflow reaching past the period was blamed on "the period of the parameter
// file" when that file set none (empty or cut short: the default 0.615 s is no patient's). The
// message says where T came from, so that the file at fault is named.
TEST(InflowFiles, ASampleBeyondThePeriodSaysWhereThePeriodCameFrom) {
  const fs::path file =
      fs::temp_directory_path() / ("hepaflow_long_inflow_" + std::to_string(::getpid()) + ".csv");
  write_text_atomically(file, "t_s,q_ml_per_s\n0,10\n0.3,12\n0.658,10\n");
  try {
    read_inflow(file, 0.615, "flow.period_s of p.toml, or its default");
    ADD_FAILURE() << "an inflow longer than the period was read";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(e.problem().find("T = 0.615000 s (flow.period_s of p.toml, or its default)"), std::string::npos)
        << e.what();
  }
  fs::remove(file);
}

// Issue 16, silent wrong results: a vessel whose length was multiplied by 1000 (a unit mistake, a hand
// edit) ran for 40 periods and failed on periodicity, naming the parameter file. Its centerline points
// say how long it is; a length unlike theirs is said, naming the file and the vessel.
TEST(SolverNetworkFiles, ALengthUnlikeItsPointsIsSaid) {
  Network network;
  network.name = "two";
  for (int i = 0; i < 2; ++i) {
    Vessel v;
    v.id = i;
    if (i == 0) v.children = {1};
    if (i == 1) v.parent = 0;
    v.length = 10.0;
    v.radius_in = v.radius_out = 1.0;
    v.points = {{{0.0, 0.0, 10.0 * i}, 1.0}, {{0.0, 0.0, 10.0 * i + 10.0}, 1.0}};
    network.vessels.push_back(v);
  }
  const fs::path file =
      fs::temp_directory_path() / ("hepaflow_lengths_" + std::to_string(::getpid()) + ".json");
  const auto said_reading = [&](const Network& n) {
    write_network(file, n);
    Progress::set_quiet(false);
    ::testing::internal::CaptureStderr();
    read_solver_network(file);
    Progress::set_quiet(true);
    return ::testing::internal::GetCapturedStderr();
  };
  EXPECT_EQ(said_reading(network), "");
  // graph's lengths lie between the points' length minus 4 radii (junction trimming) and plus 2.
  network.vessels[1].length = 7.0;
  EXPECT_EQ(said_reading(network), "");
  network.vessels[1].length = 10000.0;
  EXPECT_NE(said_reading(network).find(file.string() +
                                       ": warning: vessel 1 is 1e+04 mm long but its points trace 10 mm"),
            std::string::npos);
  fs::remove(file);
}

// Issue 16: inflow files that hold no blood flow are refused naming the file and the sample: flows of
// 1e300 mL/s (the solver's steady state then overflowed the wall law, and `check` called the file
// valid) and a flow that is zero at every sample (solved, its mass balance NaN). Retrograde flow is
// read: hepatofugal portal flow is real.
TEST(InflowFiles, FlowsThatAreNoBloodFlowAreRefusedNamingTheSample) {
  const fs::path folder = fs::temp_directory_path() / ("hepaflow_inflow_" + std::to_string(::getpid()));
  fs::create_directories(folder);
  const auto inflow_file = [&](const std::string& name, const std::string& rows) {
    const fs::path file = folder / name;
    write_text_atomically(file, "t_s,q_ml_per_s\n" + rows);
    return file;
  };
  const auto expect_refused = [&](const fs::path& file, const std::string& item, const std::string& text) {
    try {
      read_inflow(file, 1.0);
      ADD_FAILURE() << file << " was read";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.item(), item) << e.what();
      EXPECT_NE(e.problem().find(text), std::string::npos) << e.what();
    }
  };
  expect_refused(inflow_file("huge.csv", "0,10\n0.5,1e300\n1,10\n"), "sample 2", "no blood flow");
  expect_refused(inflow_file("zero.csv", "0,0\n0.5,0\n1,0\n"), "q_ml_per_s", "zero at every sample");
  const InflowWaveform retrograde = read_inflow(inflow_file("retrograde.csv", "0,-3\n0.5,-5\n1,-3\n"), 1.0);
  EXPECT_LT(retrograde.mean(), 0.0);
  fs::remove_all(folder);
}

// Issue 16: a parameter file cut short after its first section ran on the defaults for the rest, saying
// nothing. The sections it lacks are now named in a warning (and the values are still the defaults).
TEST(ParameterFiles, AFileWithoutAPhysicalSectionIsSaidToUseDefaults) {
  const fs::path folder = fs::temp_directory_path() / ("hepaflow_params_" + std::to_string(::getpid()));
  fs::create_directories(folder);
  const fs::path file = folder / "cut.toml";
  write_text_atomically(file, "[blood]\ndensity_g_per_cm3 = 1.055\n");
  Progress::set_quiet(false);
  ::testing::internal::CaptureStderr();
  const SolverParameters p = read_parameters(file);
  const std::string said = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(said.find(file.string() + ": warning: no [wall], [flow], [outlet] section"), std::string::npos)
      << said;
  EXPECT_EQ(p.flow.period_s, SolverParameters{}.flow.period_s);
  fs::remove_all(folder);
}

// Issue 16: a parameter of 1e300 (a density, a p0, a tree's lrr) reached the solver and failed there,
// naming the network: a NaN steady pressure, a junction's Newton, "too many distinct segment sizes".
// Each physical parameter has bounds far beyond any vessel's, checked with the file and key named.
TEST(ParameterFiles, ValuesNoVesselHasAreRefusedNamingTheKey) {
  const fs::path folder = fs::temp_directory_path() / ("hepaflow_bounds_" + std::to_string(::getpid()));
  fs::create_directories(folder);
  const fs::path file = folder / "params.toml";
  const auto refused_key = [&](const std::string& text) -> std::string {
    write_text_atomically(file, text);
    try {
      read_parameters(file);
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_NE(e.problem().find("must lie within"), std::string::npos) << e.what();
      return e.item();
    }
    return "accepted";
  };
  Progress::set_quiet(true);
  EXPECT_EQ(refused_key("[blood]\ndensity_g_per_cm3 = 1e300\n"), "blood.density_g_per_cm3");
  EXPECT_EQ(refused_key("[wall]\np0_mmHg = 1e300\n"), "wall.p0_mmHg");
  EXPECT_EQ(refused_key("[flow]\nperiod_s = 1e9\n"), "flow.period_s");
  EXPECT_EQ(refused_key("[outlet]\nlrr = 1e300\n"), "outlet.lrr");
  EXPECT_EQ(refused_key("[outlet]\nks2_per_cm = 1e6\n"), "outlet.ks2_per_cm");
  // svOneDSolver's published cases make a wall nearly rigid with k1 = 1e15: within the bounds.
  EXPECT_EQ(refused_key("[wall]\nk1_g_per_cm_s2 = 1e15\n"), "accepted");
  fs::remove_all(folder);
}

}  // namespace
}  // namespace hepaflow::solver
