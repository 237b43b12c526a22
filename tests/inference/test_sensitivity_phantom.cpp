// Sobol indices of the solver on the phantom's hepatic artery (its ground-truth network, healthy HLHS
// parameters): what the physics says must come out. The mean pressure of a tree of resistances is set
// by those resistances (here the structured trees' length-to-radius ratio lrr), not by the wall's
// stiffness or the blood's density, which shape the pulse; and first-order indices, being shares of
// one variance, add up to at most 1 within their confidence intervals, for every output.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "inference/model.h"
#include "inference/sensitivity.h"
#include "phantom/phantom.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/parameters.h"

namespace hepaflow::inference {
namespace {

ParameterRange range_of(const std::string& key, double min, double max, Scale scale) {
  ParameterRange range;
  range.key = parse_parameter_key(key, "test", key);
  range.min = min;
  range.max = max;
  range.scale = scale;
  return range;
}

TEST(SensitivityPhantom, MeanPressureIsTheTreesResistanceAndFirstOrderSharesAddUpToAtMostOne) {
  Progress::set_quiet(true);
  const PhantomTrees trees = grow_phantom_trees(PhantomOptions{});
  const Network& network = trees.hepatic_artery;
  const std::string params_file = "sample_data/params/healthy_hlhs/hepatic_artery.toml";
  const std::string inflow_file = "sample_data/inflow/hlhs_hepatic_artery.csv";
  const solver::SolverParameters params = solver::read_parameters(params_file);

  const std::vector<ParameterRange> ranges = {range_of("outlet.lrr", 30.0, 70.0, Scale::kLinear),
                                              range_of("wall.k3_g_per_cm_s2", 2e5, 8e5, Scale::kLog),
                                              range_of("blood.density_g_per_cm3", 1.0, 1.1, Scale::kLinear)};
  std::vector<ParameterKey> keys;
  std::vector<double> centre;
  for (const ParameterRange& range : ranges) {
    keys.push_back(range.key);
    centre.push_back(range.value_at(0.5));
  }
  const std::vector<int> terminals = network.terminal_ids();
  const std::vector<OutputQuantity> outputs = {{0, Location::kMid, Quantity::kPMean},
                                               {0, Location::kMid, Quantity::kPPulse},
                                               {0, Location::kMid, Quantity::kWssMean},
                                               {terminals.front(), Location::kDist, Quantity::kQMean},
                                               {terminals.back(), Location::kDist, Quantity::kQMean}};
  SolverModel model(network, params, params_file, solver::read_inflow_samples(inflow_file), inflow_file, keys,
                    outputs);
  model.settings().min_steps_per_period = steps_for_ranges(model, ranges, centre);
  // Three periods from the steady state: the mean and pulse are then within a few per cent of the
  // periodic ones (the artery's pulse settles by a factor of about 10 a period), the same for every
  // sample, which is what a ranking needs.
  model.settings().fixed_periods = 3;

  SensitivitySettings settings;
  settings.samples = 32;  // N(k + 2) = 160 runs
  settings.threads = 0;
  const SensitivityResult result = run_sensitivity(model, ranges, settings, MpiSession{});

  std::map<std::string, std::map<std::string, IndexRow>> by_output;
  for (const IndexRow& row : result.indices) by_output[row.output][row.parameter] = row;
  for (const auto& [output, rows] : by_output) {
    double s1_sum = 0.0, s1_ci_sum = 0.0;
    for (const auto& [parameter, row] : rows) {
      std::printf("%-32s %-26s S1 %6.3f ± %.3f  ST %6.3f ± %.3f\n", output.c_str(), parameter.c_str(), row.s1,
                  row.s1_ci, row.st, row.st_ci);
      s1_sum += row.s1;
      s1_ci_sum += row.s1_ci;
    }
    EXPECT_LE(s1_sum, 1.0 + s1_ci_sum) << output;
  }
  // The root's mean pressure: lrr first, by a margin wider than both intervals.
  const std::map<std::string, IndexRow>& mean = by_output.at(outputs[0].name());
  const IndexRow& lrr = mean.at("outlet.lrr");
  for (const char* other : {"wall.k3_g_per_cm_s2", "blood.density_g_per_cm3"}) {
    const IndexRow& row = mean.at(other);
    EXPECT_GT(lrr.st - lrr.st_ci, row.st + row.st_ci) << other;
    EXPECT_GT(lrr.s1 - lrr.s1_ci, row.s1 + row.s1_ci) << other;
  }
}

}  // namespace
}  // namespace hepaflow::inference
