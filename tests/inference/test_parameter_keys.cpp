// The parameter-key layer and the parameter writer, against the shipped parameter files: every key
// read by key equals the struct field the reader filled, every key set by key changes exactly that
// field, and a written file reads back to the same values.
#include <gtest/gtest.h>

#include <filesystem>
#include <tuple>

#include "inference/model.h"
#include "inference/parameter_keys.h"
#include "pipeline/error.h"
#include "pipeline/options.h"
#include "solver/parameter_writer.h"
#include "solver/parameters.h"

namespace hepaflow::inference {
namespace {

const std::filesystem::path kTargets = "targets.toml";

ParameterKey key(const std::string& text) { return parse_parameter_key(text, kTargets, "free[0].key"); }

TEST(ParameterKeys, ReadsTheFieldsTheReaderFilled) {
  const auto params = solver::read_parameters("sample_data/benchmarks/olufsen_9_vessel/params.toml");
  EXPECT_EQ(get_parameter(params, key("wall.k1_g_per_cm_s2"), kTargets, ""), 2e8);
  EXPECT_EQ(get_parameter(params, key("blood.viscosity_g_per_cm_s"), kTargets, ""), 0.049);
  EXPECT_EQ(get_parameter(params, key("flow.period_s"), kTargets, ""), 0.7);
  EXPECT_EQ(get_parameter(params, key("terminals.4.r_min_cm"), kTargets, ""), 0.0005);
  EXPECT_EQ(get_parameter(params, key("numerics.max_periods"), kTargets, ""), params.numerics.max_periods);
  // A vessel without an override reads the section default.
  EXPECT_EQ(get_parameter(params, key("vessels.3.k3_g_per_cm_s2"), kTargets, ""), 4e5);
  EXPECT_EQ(get_parameter(params, key("outlet.ks2_per_cm"), kTargets, ""), -35.0);
}

TEST(ParameterKeys, SetsExactlyTheNamedField) {
  solver::SolverParameters params;
  const solver::SolverParameters before = params;
  set_parameter(params, key("outlet.r_min_cm"), 0.02);
  EXPECT_EQ(params.outlet.tree.r_min_cm, 0.02);
  EXPECT_EQ(params.outlet.tree.alpha, before.outlet.tree.alpha);
  set_parameter(params, key("numerics.min_periods"), 3.4);  // integer keys round
  EXPECT_EQ(params.numerics.min_periods, 3);
  set_parameter(params, key("outlet.p_ref_mmHg"), 5.0);
  ASSERT_TRUE(params.outlet.p_ref_mmHg.has_value());
  EXPECT_EQ(*params.outlet.p_ref_mmHg, 5.0);
}

TEST(ParameterKeys, CreatesOverridesFromTheSectionDefaultSetFirst) {
  solver::SolverParameters params;
  // Given in the "wrong" order: the override of vessel 2 must still start from the new wall.k1.
  set_parameters(params,
                 {key("vessels.2.k3_g_per_cm_s2"), key("wall.k1_g_per_cm_s2"), key("terminals.5.lrr")},
                 {7e5, 3e6, 40.0});
  ASSERT_EQ(params.vessel_walls.count(2), 1u);
  EXPECT_EQ(params.vessel_walls.at(2).k3_g_per_cm_s2, 7e5);
  EXPECT_EQ(params.vessel_walls.at(2).k1_g_per_cm_s2, 3e6);
  EXPECT_EQ(params.wall.k3_g_per_cm_s2, solver::WallParameters{}.k3_g_per_cm_s2);
  ASSERT_EQ(params.terminal_outlets.count(5), 1u);
  EXPECT_EQ(params.terminal_outlets.at(5).tree.lrr, 40.0);
  EXPECT_EQ(params.outlet.tree.lrr, solver::StructuredTreeParameters{}.lrr);
}

TEST(ParameterKeys, SectionKeysReachTheOverridesThatInheritThem) {
  auto params = solver::read_parameters("sample_data/benchmarks/olufsen_9_vessel/params.toml");
  // [terminals.2] sets only r_min_cm: it inherits ks1 from [outlet], and keeps its own r_min.
  set_parameters(params, {key("outlet.ks1_g_per_cm_s2"), key("outlet.r_min_cm")}, {3e8, 0.02});
  EXPECT_EQ(params.terminal_outlets.at(2).tree.ks1_g_per_cm_s2, 3e8);
  EXPECT_EQ(params.terminal_outlets.at(2).tree.r_min_cm, 0.08);
  EXPECT_EQ(params.outlet.tree.r_min_cm, 0.02);
}

TEST(ParameterKeys, UnknownOrNonNumericKeysNameTheFileAndTheKey) {
  for (const std::string bad : {"outlet.r_mn_cm", "bloodx.density_g_per_cm3", "wall.law",
                                "vessels.x.k1_g_per_cm_s2", "terminals.3", "outlet", "vessels.2.r_min_cm"}) {
    try {
      key(bad);
      FAIL() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), kTargets) << bad;
      EXPECT_EQ(e.item(), "free[0].key") << bad;
      EXPECT_NE(e.problem().find(bad), std::string::npos) << e.what();
    }
  }
  // The message lists what is there.
  try {
    key("outlet.r_mn_cm");
  } catch (const Error& e) {
    EXPECT_NE(e.problem().find("r_min_cm"), std::string::npos) << e.what();
  }
  // An unset optional has no value to read.
  EXPECT_THROW(get_parameter(solver::SolverParameters{}, key("outlet.p_ref_mmHg"), kTargets, "x"), Error);
}

// Issue 16: a range up to 1e300 was read, and its samples failed each on its own, naming the parameter
// file's key ("params.toml: outlet.lrr: must lie within [0, 1e+04]"). A bound no parameter file could
// hold is refused where it was written; a constraint between keys is left to the samples.
TEST(ParameterRanges, BoundsBeyondThoseOfTheParameterAreRefusedNamingTheRangesFile) {
  const std::filesystem::path ranges_file = "ranges.toml";
  const auto range_of = [](const std::string& text, double min, double max) {
    ParameterRange range;
    range.key = key(text);
    range.min = min;
    range.max = max;
    return range;
  };
  const solver::SolverParameters base;
  EXPECT_NO_THROW(check_ranges_within_bounds(base, {range_of("outlet.lrr", 20, 80)}, ranges_file));
  EXPECT_NO_THROW(check_ranges_within_bounds(base, {range_of("numerics.min_periods", 1, 100)}, ranges_file));
  for (const auto& [text, min, max, item] :
       {std::tuple{"outlet.lrr", 20.0, 1e300, "outlet.lrr max"},
        std::tuple{"terminals.3.r_min_cm", -1.0, 0.01, "terminals.3.r_min_cm min"},
        std::tuple{"blood.density_g_per_cm3", 1.0, 50.0, "blood.density_g_per_cm3 max"}}) {
    try {
      check_ranges_within_bounds(base, {range_of(text, min, max)}, ranges_file);
      ADD_FAILURE() << text << " [" << min << ", " << max << "] was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), ranges_file) << e.what();
      EXPECT_EQ(e.item(), item) << e.what();
    }
  }
}

// Every field of every section, compared through the JSON form of the options (pipeline/options.h).
void expect_same(const solver::SolverParameters& a, const solver::SolverParameters& b) {
  EXPECT_EQ(options_to_json(a.blood), options_to_json(b.blood));
  EXPECT_EQ(options_to_json(a.wall), options_to_json(b.wall));
  EXPECT_EQ(options_to_json(a.flow), options_to_json(b.flow));
  EXPECT_EQ(options_to_json(a.outlet), options_to_json(b.outlet));
  EXPECT_EQ(options_to_json(a.numerics), options_to_json(b.numerics));
  ASSERT_EQ(a.vessel_walls.size(), b.vessel_walls.size());
  for (const auto& [id, wall] : a.vessel_walls)
    EXPECT_EQ(options_to_json(wall), options_to_json(b.vessel_walls.at(id)));
  ASSERT_EQ(a.terminal_outlets.size(), b.terminal_outlets.size());
  for (const auto& [id, outlet] : a.terminal_outlets)
    EXPECT_EQ(options_to_json(outlet), options_to_json(b.terminal_outlets.at(id)));
}

TEST(ParameterWriter, WrittenFilesReadBackToTheSameBits) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "hepaflow_test_parameter_writer";
  std::filesystem::create_directories(dir);
  for (const std::string file : {"sample_data/benchmarks/olufsen_9_vessel/params.toml",
                                 "sample_data/benchmarks/aortic_bifurcation/params.toml",
                                 "sample_data/params/healthy_hlhs/portal_vein.toml"}) {
    solver::SolverParameters params = solver::read_parameters(file);
    // Values that have no short decimal form and a set optional must survive too.
    // (The section first: an override made before would lack p_ref, which a file cannot say.)
    set_parameter(params, key("outlet.p_ref_mmHg"), 1e-300);
    set_parameter(params, key("terminals.0.r_min_cm"), 0.1 / 3.0);
    set_parameter(params, key("wall.p0_mmHg"), 7.0);
    const std::filesystem::path written = dir / "params.toml";
    solver::write_parameters(written, params, {"written by test_parameter_keys"});
    expect_same(params, solver::read_parameters(written));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hepaflow::inference
