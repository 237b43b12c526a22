#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "perfusion/command.h"
#include "perfusion/perfuse.h"
#include "perfusion_test_util.h"
#include "pipeline/atomic_file.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/options.h"
#include "tests/option_test_util.h"

namespace hepaflow {
namespace {

// A liver-sized ellipsoid of 2 x 2 x 2.5 mm voxels away from the origin, and two networks whose
// outlets are tissue points.
struct Case {
  test::TempDir dir;
  std::vector<Point3> tissue =
      test::ellipsoid_voxels({10.0, -150.0, 30.0}, {60.0, 40.0, 35.0}, {2.0, 2.0, 2.5});
  TerminalSet portal = test::random_terminals("portal", tissue, 40, 10.0, 31, 5);
  TerminalSet hepatic = test::random_terminals("hepatic", tissue, 25, 85.0, 32, 3);
  PerfuseInputs inputs;
  PerfuseOptions options;

  Case() {
    CsvTable table;
    table.header = {"x", "y", "z"};
    for (const Point3& p : tissue) table.rows.push_back({p[0], p[1], p[2]});
    write_csv(dir.path() / "tissue.csv", table, {"liver voxel centres, LPS mm"});
    write_terminals(dir.path() / "portal" / "terminals.csv", portal);
    write_terminals(dir.path() / "hepatic" / "terminals.csv", hepatic);
    inputs.terminals = {(dir.path() / "portal" / "terminals.csv").string(),
                        (dir.path() / "hepatic" / "terminals.csv").string()};
    inputs.tissue = dir.path() / "tissue.csv";
    inputs.output = dir.path() / "out";
    options.reference_flow_ml_s = 20.0;
    options.render.width_px = 500;
    options.render.height_px = 400;
  }
};

constexpr double kVoxelVolume_mm3 = 2.0 * 2.0 * 2.5;

struct Nearest {
  const Terminal* terminal = nullptr;
  std::size_t network_idx = 0;
  double best_mm = std::numeric_limits<double>::infinity();
  double second_mm = std::numeric_limits<double>::infinity();
};

// Exhaustive nearest outlet over `sets`, in double precision.
Nearest nearest_of(const Point3& p, const std::vector<const TerminalSet*>& sets) {
  Nearest nearest;
  for (std::size_t n = 0; n < sets.size(); ++n) {
    for (const Terminal& t : sets[n]->terminals) {
      const double d = std::hypot(p[0] - t.outlet_mm[0], p[1] - t.outlet_mm[1], p[2] - t.outlet_mm[2]);
      if (d < nearest.best_mm) {
        nearest.second_mm = nearest.best_mm;
        nearest = {&t, n, d, nearest.second_mm};
      } else if (d < nearest.second_mm) {
        nearest.second_mm = d;
      }
    }
  }
  return nearest;
}

TEST(Perfuse, WritesMapsThatConserveFlowAndFollowTheNearestOutlet) {
  Case c;
  const PerfuseSummary summary = run_perfuse(c.inputs, c.options);
  const auto& out = c.inputs.output;
  for (const char* name : {"tissue.vtp", "tissue.ply", "territories.csv", "territories_portal.csv",
                           "territories_hepatic.csv", "anterior_flow.png", "posterior_flow.png",
                           "anterior_pressure.png", "posterior_pressure.png", "manifest.json"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(out / name)) << name;
  }
  // The voxel volume comes from the grid: 2 x 2 x 2.5 mm (the coordinates went through a CSV with 10
  // significant digits, ~1e-8 mm).
  EXPECT_NEAR(summary.voxel_volume_mm3, kVoxelVolume_mm3, 1e-6);
  EXPECT_EQ(summary.n_points, c.tissue.size());
  EXPECT_EQ(summary.n_outlets, 65u);

  double total_flow_ml_s = 0.0;
  for (const TerminalSet* set : {&c.portal, &c.hepatic}) {
    for (const Terminal& t : set->terminals) total_flow_ml_s += t.q_mean_ml_s;
  }
  EXPECT_NEAR(summary.total_flow_ml_s, total_flow_ml_s, 1e-8 * total_flow_ml_s);  // CSV digits

  // territories.csv: the territories partition the tissue and carry every fed terminal's flow once.
  const CsvTable territories = read_csv(out / "territories.csv");
  const auto n_points = territories.column_values("n_points", out / "territories.csv");
  const auto volume_ml = territories.column_values("volume_ml", out / "territories.csv");
  const auto q_ml_s = territories.column_values("q_ml_s", out / "territories.csv");
  EXPECT_EQ(std::accumulate(n_points.begin(), n_points.end(), 0.0), static_cast<double>(c.tissue.size()));
  const double tissue_volume_ml = static_cast<double>(c.tissue.size()) * kVoxelVolume_mm3 * 1e-3;
  // Each value carries 10 significant digits: relative 1e-9 each, 1e-8 for the sums.
  EXPECT_NEAR(std::accumulate(volume_ml.begin(), volume_ml.end(), 0.0), tissue_volume_ml,
              1e-8 * tissue_volume_ml);
  double fed_flow_ml_s = 0.0;
  for (std::size_t k = 0; k < q_ml_s.size(); ++k) fed_flow_ml_s += n_points[k] > 0 ? q_ml_s[k] : 0.0;
  EXPECT_NEAR(fed_flow_ml_s + summary.unmapped_flow_ml_s, total_flow_ml_s, 1e-8 * total_flow_ml_s);

  const TissueValues values = read_tissue_vtp(
      out / "tissue.vtp",
      {"flow_ml_s", "flow_normalised", "pressure_mmHg", "territory", "network", "perfusion_total_ml_s_per_ml",
       "perfusion_portal_ml_s_per_ml", "territory_hepatic", "pressure_hepatic_mmHg"});
  ASSERT_EQ(values.points.size(), c.tissue.size());
  const auto& flow = values.arrays[0].values;
  const auto& normalised = values.arrays[1].values;
  const auto& pressure = values.arrays[2].values;
  const auto& territory = values.arrays[3].values;
  const auto& network = values.arrays[4].values;
  // Values are stored as floats: 6e-8 relative each; sums of ~4e4 of them stay within 1e-6 relative.
  constexpr double kFloat = 1e-6;
  for (std::size_t i = 0; i < flow.size(); ++i) ASSERT_NEAR(normalised[i], flow[i] / 20.0, kFloat * flow[i]);

  // Total perfusion (both networks) integrates to the total flow; the portal perfusion to the portal flow.
  const auto integrated_ml_s = [&](const std::vector<double>& f) {
    return std::accumulate(f.begin(), f.end(), 0.0) * kVoxelVolume_mm3 * 1e-3;
  };
  double portal_flow_ml_s = 0.0;
  for (const Terminal& t : c.portal.terminals) portal_flow_ml_s += t.q_mean_ml_s;
  // Every outlet sits on a tissue point at distance 0, so no territory is empty.
  ASSERT_EQ(summary.n_empty_territories, 0u);
  EXPECT_NEAR(integrated_ml_s(values.arrays[5].values), total_flow_ml_s, kFloat * total_flow_ml_s);
  EXPECT_NEAR(integrated_ml_s(values.arrays[6].values), portal_flow_ml_s, kFloat * portal_flow_ml_s);

  // Spot checks against an exhaustive search over both networks, and over the hepatic one alone.
  std::mt19937 random(9);
  std::uniform_int_distribution<std::size_t> pick(0, c.tissue.size() - 1);
  std::size_t n_checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t i = pick(random);
    const Nearest both = nearest_of(c.tissue[i], {&c.portal, &c.hepatic});
    const Nearest hepatic = nearest_of(c.tissue[i], {&c.hepatic});
    // Grid points can be equidistant from two outlets; either answer is right there.
    if (both.second_mm - both.best_mm < 1e-6 || hepatic.second_mm - hepatic.best_mm < 1e-6) continue;
    ++n_checked;
    EXPECT_EQ(territory[i], both.terminal->vessel_id);
    EXPECT_EQ(network[i], static_cast<double>(both.network_idx));
    EXPECT_NEAR(flow[i], both.terminal->q_mean_ml_s, kFloat * both.terminal->q_mean_ml_s);
    EXPECT_NEAR(pressure[i], both.terminal->p_mean_mmHg, kFloat * both.terminal->p_mean_mmHg);
    EXPECT_EQ(values.arrays[7].values[i], hepatic.terminal->vessel_id);
    EXPECT_NEAR(values.arrays[8].values[i], hepatic.terminal->p_mean_mmHg,
                kFloat * hepatic.terminal->p_mean_mmHg);
  }
  EXPECT_GT(n_checked, 250u);
}

TEST(Perfuse, ClearErrorsForMissingOrMismatchedInputs) {
  Case c;
  // No terminals at all.
  PerfuseInputs no_terminals = c.inputs;
  no_terminals.terminals.clear();
  EXPECT_NE(test::error_of([&] { run_perfuse(no_terminals, c.options); }).find("no terminal files"),
            std::string::npos);

  // A terminal file with a header and no rows.
  write_text_atomically(c.dir.path() / "none.csv", "vessel_id,x_mm,y_mm,z_mm,q_mean_ml_s,p_mean_mmHg\n");
  PerfuseInputs empty_terminals = c.inputs;
  empty_terminals.terminals = {(c.dir.path() / "none.csv").string()};
  EXPECT_NE(test::error_of([&] { run_perfuse(empty_terminals, c.options); }).find("no data rows"),
            std::string::npos);

  // Empty tissue.
  write_text_atomically(c.dir.path() / "empty.ply",
                        "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                        "property float z\nend_header\n");
  PerfuseInputs empty_tissue = c.inputs;
  empty_tissue.tissue = c.dir.path() / "empty.ply";
  EXPECT_NE(test::error_of([&] { run_perfuse(empty_tissue, c.options); }).find("no points"),
            std::string::npos);

  // Terminals in another frame: the network in RAS (x and y negated) while the tissue is LPS.
  TerminalSet ras = c.hepatic;
  for (Terminal& t : ras.terminals) {
    t.outlet_mm[0] = -t.outlet_mm[0];
    t.outlet_mm[1] = -t.outlet_mm[1];
  }
  write_terminals(c.dir.path() / "ras.csv", ras);
  PerfuseInputs other_frame = c.inputs;
  other_frame.terminals = {other_frame.terminals[0], (c.dir.path() / "ras.csv").string()};
  const std::string frame_error = test::error_of([&] { run_perfuse(other_frame, c.options); });
  EXPECT_NE(frame_error.find("ras.csv"), std::string::npos) << frame_error;
  EXPECT_NE(frame_error.find("different frames"), std::string::npos) << frame_error;
  EXPECT_FALSE(std::filesystem::exists(c.inputs.output / "tissue.vtp"));

  // Points off any grid need the voxel volume to be given.
  CsvTable scattered;
  scattered.header = {"x", "y", "z"};
  std::mt19937 random(1);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  for (const Point3& p : c.tissue)
    scattered.rows.push_back({p[0] + jitter(random), p[1] + jitter(random), p[2]});
  write_csv(c.dir.path() / "scattered.csv", scattered);
  PerfuseInputs off_grid = c.inputs;
  off_grid.tissue = c.dir.path() / "scattered.csv";
  EXPECT_NE(test::error_of([&] { run_perfuse(off_grid, c.options); }).find("--voxel-volume-mm3"),
            std::string::npos);
  PerfuseOptions with_volume = c.options;
  with_volume.voxel_volume_mm3 = kVoxelVolume_mm3;
  with_volume.pictures = false;
  EXPECT_EQ(run_perfuse(off_grid, with_volume).voxel_volume_mm3, kVoxelVolume_mm3);

  PerfuseOptions bad = c.options;
  bad.reference_flow_ml_s = -1.0;
  EXPECT_THROW(bad.check(), Error);

  // Flows that add up to nothing cannot be normalised: the error names the terminal file and the sum
  // (issue 16: it named neither).
  TerminalSet still = c.portal;
  for (Terminal& t : still.terminals) t.q_mean_ml_s = 0.0;
  write_terminals(c.dir.path() / "still.csv", still);
  PerfuseInputs no_flow = c.inputs;
  no_flow.terminals = {(c.dir.path() / "still.csv").string()};
  PerfuseOptions from_flows = c.options;
  from_flows.reference_flow_ml_s.reset();
  const std::string flow_error = test::error_of([&] { run_perfuse(no_flow, from_flows); });
  EXPECT_NE(flow_error.find("still.csv"), std::string::npos) << flow_error;
  EXPECT_NE(flow_error.find("add up to 0 mL/s"), std::string::npos) << flow_error;

  // One colour-bar end set past the data's other end left the bar empty, and the error named neither
  // the option nor a readable number ("perfuse: colour bar range for mmHg is empty (min 1000…000"):
  // it names the option that was set (issue 16).
  PerfuseOptions empty_bar = c.options;
  empty_bar.pressure_max_mmHg = -1.0;
  try {
    run_perfuse(c.inputs, empty_bar);
    ADD_FAILURE() << "an empty colour bar was drawn";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.key(), "pressure_max_mmHg");
    EXPECT_NE(e.problem().find("to -1 mmHg"), std::string::npos) << e.what();
  }
}

TEST(Kl, ComparesPerfuseFoldersAsInThePapersTable) {
  Case reference;
  reference.options.pictures = false;
  run_perfuse(reference.inputs, reference.options);
  // A second case on the same tissue: the hepatic flows redistributed, the pressures unchanged.
  PerfuseInputs changed = reference.inputs;
  TerminalSet hepatic = reference.hepatic;
  for (std::size_t i = 0; i < hepatic.terminals.size(); ++i)
    hepatic.terminals[i].q_mean_ml_s *= 0.2 + 0.1 * i;
  write_terminals(reference.dir.path() / "changed" / "terminals.csv", hepatic);
  changed.terminals[1] = "hepatic=" + (reference.dir.path() / "changed" / "terminals.csv").string();
  changed.output = reference.dir.path() / "out_changed";
  run_perfuse(changed, reference.options);

  const KlCase a{"dorv", reference.inputs.output};
  const KlCase b{"hlhs", changed.output};
  const std::vector<KlRow> rows = compare_cases({a}, {a, b}, {"flow_ml_s", "pressure_mmHg"}, KlOptions{});
  ASSERT_EQ(rows.size(), 2u);  // a against itself is skipped
  EXPECT_EQ(rows[0].case_a, "dorv");
  EXPECT_EQ(rows[0].case_b, "hlhs");
  EXPECT_EQ(rows[0].quantity, "flow_ml_s");
  EXPECT_GT(rows[0].kl, 0.01);  // the flow distribution changed a lot
  EXPECT_EQ(rows[1].kl, 0.0);   // pressures are identical point by point

  write_kl_csv(reference.dir.path() / "kl.csv", rows, KlOptions{});
  const std::string csv = read_text_file(reference.dir.path() / "kl.csv");
  EXPECT_NE(csv.find("case_a,case_b,quantity,kl\ndorv,hlhs,flow_ml_s,"), std::string::npos) << csv;
  const std::string table = kl_table(rows);
  EXPECT_NE(table.find("hlhs"), std::string::npos);
  EXPECT_NE(table.find("pressure_mmHg"), std::string::npos);

  EXPECT_NE(
      test::error_of([&] { compare_cases({a}, {b}, {"wss_Pa"}, KlOptions{}); }).find("no such point array"),
      std::string::npos);
}

// Parses `args` as the command line of the command `setup` makes, which runs it.
void run_cli(void (*setup)(CLI::App&), std::vector<std::string> args) {
  CLI::App app("test");
  setup(app);
  args.insert(args.begin(), "hepaflow");
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  app.parse(static_cast<int>(argv.size()), argv.data());
}

TEST(Kl, CommandLinesOfTheIssueBuildTheTable) {
  Case c;
  const std::string tissue = c.inputs.tissue.string();
  const std::string portal = c.inputs.terminals[0];
  const std::string hepatic = c.inputs.terminals[1];
  const std::string dorv = (c.dir.path() / "dorv").string();
  const std::string hlhs = (c.dir.path() / "hlhs").string();
  run_cli(setup_perfuse_command, {"--terminals", portal, "--terminals", hepatic, "--tissue", tissue,
                                  "--output", dorv, "--reference-flow", "20", "--pictures=false"});
  run_cli(setup_perfuse_command, {"--terminals", portal, "--tissue", tissue, "--output", hlhs,
                                  "--reference-flow-ml-s", "20", "--pictures=false"});
  const TissueValues values =
      read_tissue_vtp(std::filesystem::path(dorv) / "tissue.vtp", {"flow_normalised"});
  EXPECT_FALSE(values.arrays.empty());

  // Table 7's layout: every case against the reference, the reference itself skipped.
  const std::string kl_csv = (c.dir.path() / "kl.csv").string();
  run_cli(setup_kl_command, {"--reference", dorv, dorv, hlhs, "--bins", "32", "--output", kl_csv});
  const std::string csv = read_text_file(kl_csv);
  EXPECT_NE(csv.find("\ndorv,hlhs,flow_ml_s,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\ndorv,hlhs,pressure_mmHg,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("dorv,dorv"), std::string::npos) << csv;
  EXPECT_NE(csv.find("32 equal bins"), std::string::npos) << csv;

  // Two folders without --reference: A then B.
  run_cli(setup_kl_command, {hlhs, dorv, "--output", kl_csv});
  EXPECT_NE(read_text_file(kl_csv).find("\nhlhs,dorv,flow_ml_s,"), std::string::npos);
  EXPECT_THROW(run_cli(setup_kl_command, {hlhs, dorv, dorv, "--output", kl_csv}), Error);
}

// A bad value names its option by the declared key: a flag on the command line, `perfuse.key` in a
// case file.
TEST(PerfuseOptions, BadValuesNameTheOption) {
  const auto error_of = [](const auto& options) { return test::option_error_of(options); };
  PerfuseOptions options;
  options.flow_min_ml_s = 2.0;
  options.flow_max_ml_s = 1.0;
  EXPECT_EQ(error_of(options).key(), "flow_min_ml_s");
  EXPECT_STREQ(error_of(options).as_flags().what(), "--flow-min-ml-s: must be below --flow-max-ml-s");
  EXPECT_STREQ(error_of(options).in_file("case.toml", "perfuse").what(),
               "case.toml: perfuse.flow_min_ml_s: must be below perfuse.flow_max_ml_s");
  options = PerfuseOptions();
  options.render.height_px = 10;
  EXPECT_STREQ(error_of(options).as_flags().what(), "--height-px: must be at least 200 pixels");
  KlOptions kl;
  kl.bins = 0;
  EXPECT_STREQ(error_of(kl).as_flags().what(), "--bins: must be between 1 and 1000000, got 0");
  // 1e9 bins ran out of memory (issue 16): refused before any is allocated.
  kl.bins = 1'000'000'000;
  EXPECT_STREQ(error_of(kl).as_flags().what(), "--bins: must be between 1 and 1000000, got 1000000000");
}

}  // namespace
}  // namespace hepaflow
