// The formats of `hepaflow convert`: reading the Olufsen group's full listings and a hand-written
// svOneDSolver deck (tests/interop/data, written by hand after the formats' public descriptions),
// export -> import round trips for every format, a converted deck solved by hepaflow, and errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "interop/convert.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/progress.h"
#include "solver/olufsen_format.h"
#include "solver/outlets.h"
#include "solver/simulation.h"
#include "solver/solve.h"
#include "tests/interop/compare.h"

namespace hepaflow::interop {
namespace {

namespace fs = std::filesystem;

const fs::path kData = "tests/interop/data";
const fs::path kBenchmark = "sample_data/benchmarks/olufsen_9_vessel";

class Interop : public ::testing::Test {
 protected:
  void SetUp() override { Progress::set_quiet(true); }
  fs::path temp(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("hepaflow_interop_test_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
  }
};

Model benchmark_model() { return find_format("hepaflow").read(kBenchmark); }

Model round_trip(const std::string& format, const Model& model, const fs::path& dir) {
  std::vector<std::string> notes;
  const std::vector<fs::path> written = find_format(format).write(model, dir, notes);
  return find_format(format).read(format == "svonedsolver" ? written.front() : dir);
}

void expect_same_params(const solver::SolverParameters& e, const solver::SolverParameters& a) {
  expect_same_options(e.blood, a.blood, "blood");
  expect_same_options(e.wall, a.wall, "wall");
  expect_same_options(e.flow, a.flow, "flow");
  expect_same_options(e.outlet, a.outlet, "outlet");
  expect_same_options(e.numerics, a.numerics, "numerics");
  ASSERT_EQ(e.vessel_walls.size(), a.vessel_walls.size());
  ASSERT_EQ(e.terminal_outlets.size(), a.terminal_outlets.size());
  for (const auto& [id, wall] : e.vessel_walls) {
    expect_same_options(wall, a.vessel_walls.at(id), "vessels." + std::to_string(id));
  }
  for (const auto& [id, outlet] : e.terminal_outlets) {
    expect_same_options(outlet, a.terminal_outlets.at(id), "terminals." + std::to_string(id));
  }
}

// --- Olufsen ---------------------------------------------------------------------------------------

TEST_F(Interop, OlufsenFullListingOfThe9VesselBenchmark) {
  // The group's form: every vessel listed, terminals as zero rows, r_min in the issue's order.
  const Model model = find_format("olufsen").read(kData / "olufsen_9_vessel");
  const Model reference = benchmark_model();
  expect_same_network(reference.network, model.network);
  for (int id : reference.network.terminal_ids()) {
    EXPECT_EQ(model.params.outlet_of(id).tree.r_min_cm, reference.params.outlet_of(id).tree.r_min_cm)
        << "terminal " << id;
  }
  EXPECT_EQ(model.params.terminal_outlets.size(), 5u);
  // `solve --network DIR` reads the same folder.
  expect_same_network(reference.network, solver::read_solver_network(kData / "olufsen_9_vessel"));
}

TEST_F(Interop, OlufsenIdsAreRenumberedWithTheirRMin) {
  const fs::path dir = temp("olufsen_ids");
  write_text_atomically(dir / "dimensions.txt", "5 0.5 0.5\n4 0.2 0.2\n3 0.3 0.3\n2 0.21 0.2\n1 0.19 0.18\n");
  // Line 2 is the first daughter of the root: it becomes vessel 1, line 1 vessel 2.
  write_text_atomically(dir / "connectivity.txt", "0 2 1 0\n1 0 0 0\n2 3 4 0\n3 0 0 0\n4 0 0 0\n");
  write_text_atomically(dir / "rmin.txt", "1 0.02\n3 0.03\n4 0.04\n");  // "id r_min" pairs, the group's ids
  const Model model = find_format("olufsen").read(dir);
  EXPECT_EQ(model.network.vessels[0].children, (std::vector<int>{1, 2}));
  EXPECT_EQ(model.network.vessels[1].length, 3.0);
  EXPECT_EQ(model.network.vessels[2].length, 4.0);
  EXPECT_EQ(model.params.outlet_of(2).tree.r_min_cm, 0.02);
  EXPECT_EQ(model.params.outlet_of(3).tree.r_min_cm, 0.03);
  EXPECT_EQ(model.params.outlet_of(4).tree.r_min_cm, 0.04);
}

// --- round trips -----------------------------------------------------------------------------------

TEST_F(Interop, HepaflowRoundTrip) {
  const Model model = benchmark_model();
  const Model back = round_trip("hepaflow", model, temp("rt_hepaflow"));
  expect_same_network(model.network, back.network);
  expect_same_params(model.params, back.params);
  ASSERT_TRUE(back.inflow.has_value());
  EXPECT_EQ(model.inflow->t_s, back.inflow->t_s);
  EXPECT_EQ(model.inflow->q_ml_per_s, back.inflow->q_ml_per_s);
}

TEST_F(Interop, OlufsenRoundTrip) {
  Model model = benchmark_model();
  model.network = convert_length_unit(model.network, LengthUnit::kMillimetre);  // written in cm, read in cm
  const Model back = round_trip("olufsen", model, temp("rt_olufsen"));
  expect_same_network(model.network, back.network);
  expect_same_params(model.params, back.params);
  EXPECT_EQ(model.inflow->q_ml_per_s, back.inflow->q_ml_per_s);
}

// What an svOneDSolver deck carries: the network, one blood, a power-law profile, per-vessel walls
// (olufsen law), the period (the inflow table's length), RCR and resistance outlets with Pd.
Model deck_model() {
  Model model = benchmark_model();
  solver::SolverParameters& p = model.params;
  p.flow.profile = solver::VelocityProfile::kPowerLaw;
  p.flow.gamma = 9.0;
  solver::WallParameters stiff = p.wall;
  stiff.k3_g_per_cm_s2 = 7.3e5;
  stiff.p0_mmHg = 61.7;
  p.vessel_walls = {{3, stiff}};
  p.outlet = solver::OutletParameters{};
  p.outlet.kind = solver::OutletKind::kRcr;
  p.outlet.r1_dyn_s_per_cm5 = 1.2e3;
  p.outlet.c_cm5_per_dyn = 2.5e-5;
  p.outlet.r2_dyn_s_per_cm5 = 1.9e4;
  solver::OutletParameters resistance;
  resistance.kind = solver::OutletKind::kResistance;
  resistance.resistance_dyn_s_per_cm5 = 2.1e4;
  resistance.p_venous_mmHg = 5.0;
  solver::OutletParameters rcr = p.outlet;
  rcr.r2_dyn_s_per_cm5 = 3.3e4;
  rcr.p_venous_mmHg = 3.0;
  p.terminal_outlets = {{4, resistance}, {7, rcr}};
  return model;
}

TEST_F(Interop, SvOneDSolverRoundTrip) {
  const Model model = deck_model();
  const Model back = round_trip("svonedsolver", model, temp("rt_svonedsolver"));
  expect_same_network(model.network, back.network);
  const solver::SolverParameters& e = model.params;
  const solver::SolverParameters& a = back.params;
  expect_same_options(e.blood, a.blood, "blood");
  expect_same_options(e.flow, a.flow, "flow");
  // Effective walls and outlets (a deck has no notion of defaults and overrides).
  for (const Vessel& v : model.network.vessels) {
    expect_same_options(e.wall_of(v.id), a.wall_of(v.id), "wall of " + std::to_string(v.id));
  }
  for (int id : model.network.terminal_ids()) {
    const solver::OutletParameters& eo = e.outlet_of(id);
    const solver::OutletParameters& ao = a.outlet_of(id);
    const std::string what = "outlet of " + std::to_string(id);
    EXPECT_EQ(eo.kind, ao.kind) << what;
    expect_close(eo.p_venous_mmHg, ao.p_venous_mmHg, what + " p_venous");
    if (eo.kind == solver::OutletKind::kRcr) {
      expect_close(eo.r1_dyn_s_per_cm5, ao.r1_dyn_s_per_cm5, what + " R1");
      expect_close(eo.c_cm5_per_dyn, ao.c_cm5_per_dyn, what + " C");
      expect_close(eo.r2_dyn_s_per_cm5, ao.r2_dyn_s_per_cm5, what + " R2");
    } else {
      expect_close(eo.resistance_dyn_s_per_cm5, ao.resistance_dyn_s_per_cm5, what + " R");
    }
  }
  EXPECT_EQ(model.inflow->t_s, back.inflow->t_s);
  EXPECT_EQ(model.inflow->q_ml_per_s, back.inflow->q_ml_per_s);
}

TEST_F(Interop, StructuredTreesAreExportedAsTheirSteadyResistance) {
  const Model model = benchmark_model();  // structured-tree outlets, per-terminal r_min
  std::vector<std::string> notes;
  const fs::path deck = find_format("svonedsolver").write(model, temp("st_deck"), notes).front();
  EXPECT_NE(read_text_file(deck).find("structured tree is written as its steady"), std::string::npos);
  EXPECT_FALSE(notes.empty());
  const Model back = find_format("svonedsolver").read(deck);
  for (int id : model.network.terminal_ids()) {
    const solver::OutletParameters& outlet = back.params.outlet_of(id);
    EXPECT_EQ(outlet.kind, solver::OutletKind::kResistance) << id;
    const double r =
        solver::outlet_steady_resistance(model.params.outlet_of(id), model.params,
                                         model.network.vessels[static_cast<std::size_t>(id)].radius_out);
    expect_close(r, outlet.resistance_dyn_s_per_cm5, "R of " + std::to_string(id));
    expect_close(model.params.wall.p0_mmHg, outlet.p_venous_mmHg, "Pd of " + std::to_string(id));
  }
}

// --- svOneDSolver import ---------------------------------------------------------------------------

TEST_F(Interop, ReadsTheHandWrittenDeck) {
  const Model model = find_format("svonedsolver").read(kData / "tree5.in");
  const Network& n = model.network;
  ASSERT_EQ(n.vessels.size(), 5u);
  // Deck ids 0, 3, 1, 2, 4 in breadth-first order: 3 ("right") is vessel 1, 1 ("left") vessel 2.
  EXPECT_EQ(n.vessels[0].children, (std::vector<int>{1, 2}));
  EXPECT_EQ(n.vessels[2].children, (std::vector<int>{3, 4}));
  EXPECT_EQ(n.vessels[1].length, 6.0);
  expect_close(std::sqrt(0.9 / std::numbers::pi), n.vessels[1].radius_in, "right r_in");
  expect_close(std::sqrt(0.38 / std::numbers::pi), n.vessels[4].radius_out, "left_b r_out");
  const solver::SolverParameters& p = model.params;
  EXPECT_EQ(p.blood.density_g_per_cm3, 1.06);
  EXPECT_EQ(p.blood.viscosity_g_per_cm_s, 0.04);
  EXPECT_EQ(p.flow.profile, solver::VelocityProfile::kPowerLaw);
  EXPECT_EQ(p.flow.gamma, 9.0);
  EXPECT_EQ(p.flow.period_s, 0.8);
  EXPECT_EQ(p.wall.k1_g_per_cm_s2, 2.0e7);
  EXPECT_EQ(p.wall.k2_per_cm, -22.5267);
  expect_close(1.0e5 / solver::kDynPerCm2PerMmHg, p.wall.p0_mmHg, "p0");
  // LINEAR: constant Eh/r0 as k3.
  ASSERT_EQ(p.vessel_walls.count(1), 1u);
  EXPECT_EQ(p.vessel_walls.at(1).k1_g_per_cm_s2, 0.0);
  EXPECT_EQ(p.vessel_walls.at(1).k3_g_per_cm_s2, 1.2e6);
  // Outlets: RCR tables are Rp, C, Rd [, Pd]; Pd in dyn/cm^2 becomes mmHg.
  EXPECT_EQ(p.outlet_of(1).kind, solver::OutletKind::kRcr);
  EXPECT_EQ(p.outlet_of(1).r1_dyn_s_per_cm5, 3000.0);
  EXPECT_EQ(p.outlet_of(1).c_cm5_per_dyn, 2.0e-5);
  EXPECT_EQ(p.outlet_of(1).r2_dyn_s_per_cm5, 33000.0);
  EXPECT_EQ(p.outlet_of(3).kind, solver::OutletKind::kResistance);
  EXPECT_EQ(p.outlet_of(3).resistance_dyn_s_per_cm5, 36000.0);
  EXPECT_NEAR(p.outlet_of(3).p_venous_mmHg, 5.0, 1e-8);  // the deck's 6666.11937 has 9 digits
  EXPECT_NEAR(p.outlet_of(4).p_venous_mmHg, 2.0, 1e-8);
  ASSERT_TRUE(model.inflow.has_value());
  EXPECT_EQ(model.inflow->t_s.size(), 41u);
}

TEST_F(Interop, ConvertedDeckSolvesWithMassBalance) {
  ConvertOptions options;
  options.from = "svonedsolver";
  options.to = "hepaflow";
  options.input = kData / "tree5.in";
  options.output = temp("deck_to_hepaflow");
  EXPECT_EQ(convert(options).size(), 3u);
  // The three files run as they are.
  solver::SolveOptions solve;
  solve.network = options.output / "network.json";
  solve.params = options.output / "params.toml";
  solve.inflow = options.output / "inflow.csv";
  solve.output = temp("deck_solved");
  solve.vtp = false;
  const solver::SimulationResult r = solver::solve(solve);
  const solver::MassBalance& b = r.mass_balance;
  // Conservation of the scheme: inflow - outflow - storage is round-off (the solver's own bound).
  EXPECT_NEAR(b.inflow - b.outflow, b.storage, 1e-9 * b.inflow);
  // Periodic to the parameter file's storage tolerance (1e-6): outflow equals inflow.
  EXPECT_LT(b.relative_imbalance(), 1e-5);
  // The deck's inflow mean, by the trapezoid rule over its 40 intervals (computed from the file).
  const solver::InflowWaveform q = solver::read_inflow(solve.inflow, 0.8);
  EXPECT_NEAR(b.inflow, q.mean(), 1e-3 * q.mean());
  std::printf("tree5.in solved: %d periods, mean inflow %.4f mL/s, outflow %.4f mL/s, imbalance %.2e\n",
              r.n_periods, b.inflow, b.outflow, b.relative_imbalance());
}

TEST_F(Interop, ImportedTubeDeckMatchesPoiseuille) {
  // Steady flow through a stiff tube: hepaflow's solution of the imported deck against the closed
  // form p_in = Pd + Q (8 pi mu L / A^2 + R). The wall (Eh/r0 = 1e9) widens the tube by
  // p/((4/3) Eh/r0) ~ 1e-5 of its area, so the tolerance is 1e-4 of the pressure drop.
  const Model model = find_format("svonedsolver").read(kData / "tube_resistance.in");
  solver::SimulationOptions options;
  options.fixed_periods = 3;
  options.record_point_means = true;
  const solver::SimulationResult r = solver::simulate(
      model.network, model.params,
      solver::InflowWaveform(model.inflow->t_s, model.inflow->q_ml_per_s, model.params.flow.period_s),
      options);
  const double q = 40.0, pd = 2000.0, mu = 0.04, length = 12.0, area = 0.8, resistance = 300.0;
  const double p_in = pd + q * (8.0 * std::numbers::pi * mu * length / (area * area) + resistance);
  const double p_out = pd + q * resistance;
  const solver::VesselResult& tube = r.vessels.front();
  EXPECT_NEAR(tube.mean_p.front(), p_in, 1e-4 * (p_in - pd));
  EXPECT_NEAR(tube.mean_p.back(), p_out, 1e-4 * (p_in - pd));
  EXPECT_NEAR(r.mass_balance.outflow, q, 1e-6 * q);
}

// --- bad input -------------------------------------------------------------------------------------

void expect_error_at(const std::function<void()>& read, const fs::path& file, const std::string& item,
                     const std::string& words) {
  try {
    read();
    FAIL() << "expected an Error at " << item;
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_EQ(e.item(), item) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST_F(Interop, BadDecksNameFileAndLine) {
  const fs::path dir = temp("bad_decks");
  const std::string deck = read_text_file(kData / "tree5.in");
  auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string text = deck;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    write_text_atomically(dir / name, text);
    return dir / name;
  };
  auto line_of = [&](const fs::path& file, const std::string& words) {
    const std::string text = read_text_file(file);
    return "line " + std::to_string(1 + std::count(text.begin(), text.begin() + text.find(words), '\n'));
  };
  const Format& f = find_format("svonedsolver");
  fs::path file = variant("card.in", "OUTPUT TEXT", "OUTPUTS TEXT");
  expect_error_at([&] { f.read(file); }, file, line_of(file, "OUTPUTS"), "unknown card");
  file = variant("material.in", "0.0 MAT2 NONE", "0.0 MAT9 NONE");
  expect_error_at([&] { f.read(file); }, file, line_of(file, "SEGMENT right"), "MAT9");
  file = variant("joint.in", "JOINTINLET IN2 1 1", "JOINTINLET IN2 2 1 3");
  expect_error_at([&] { f.read(file); }, file, line_of(file, "JOINT JOINT2"), "trees");
  file = variant("number.in", "SEGMENT left 1 5.0", "SEGMENT left 1 5.0x");
  expect_error_at([&] { f.read(file); }, file, line_of(file, "SEGMENT left "), "not a number");
  file = variant("outlet.in", "RCR RCR_RIGHT", "FLOW RCR_RIGHT");
  expect_error_at([&] { f.read(file); }, file, line_of(file, "SEGMENT right"), "FLOW");
  // Issue 16: NODE cards are not kept, but a NaN coordinate is a damaged deck, not a drawing.
  file = variant("node.in", "NODE 1 0.0 0.0 -8.0", "NODE 1 0.0 nan -8.0");
  expect_error_at([&] { f.read(file); }, file, line_of(file, "NODE 1"), "node y");
  file = variant("rcr.in", "0.0 33000.0\n", "");
  expect_error_at([&] { f.read(file); }, file, line_of(file, "DATATABLE RCR_RIGHT"), "Rp, C, Rd");
}

TEST_F(Interop, BadOlufsenFilesNameFileAndLine) {
  const fs::path dir = temp("bad_olufsen");
  for (const char* name : {"connectivity.txt", "dimensions.txt", "terminals.txt"}) {
    fs::copy_file(kData / "olufsen_9_vessel" / name, dir / name);
  }
  write_text_atomically(dir / "rmin.txt", "0.08\n0.0005\n0.08\n0.05\n0.001\n0.002\n");
  expect_error_at([&] { find_format("olufsen").read(dir); }, dir / "rmin.txt", "line 6", "more r_min values");
  // terminals.txt cut short (issue 16): with rmin.txt's "id r_min" rows the list orders nothing, and
  // its missing terminals were never noticed.
  write_text_atomically(dir / "rmin.txt", "2 0.08\n4 0.0005\n6 0.08\n7 0.05\n8 0.001\n");
  write_text_atomically(dir / "terminals.txt", "2\n4\n6\n");
  expect_error_at([&] { find_format("olufsen").read(dir); }, dir / "terminals.txt", "",
                  "lists 3 terminals, but the network has 5");
  write_text_atomically(dir / "terminals.txt", "2\n4\n6\n7\n7\n");
  expect_error_at([&] { find_format("olufsen").read(dir); }, dir / "terminals.txt", "",
                  "lists a terminal twice");
  write_text_atomically(dir / "rmin.txt", "0.08\n0.0005\n");
  write_text_atomically(dir / "terminals.txt", "2\n3\n");
  expect_error_at([&] { find_format("olufsen").read(dir); }, dir / "terminals.txt", "line 2",
                  "not a terminal");
  write_text_atomically(dir / "connectivity.txt", "0 1 2 0\n1 3 4 0\n2 0 0 0\n1 5 6 0\n");
  expect_error_at([&] { find_format("olufsen").read(dir); }, dir / "connectivity.txt", "line 4",
                  "listed twice");
}

TEST_F(Interop, UnknownFormatListsTheKnownOnes) {
  try {
    find_format("openfoam");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("svonedsolver"), std::string::npos);
  }
}

}  // namespace
}  // namespace hepaflow::interop
