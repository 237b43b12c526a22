// openBF's YAML networks (interop/format_openbf.h) against things the code did not produce:
//  - a bifurcation written by hand in openBF's published format (tests/interop/data) reads with the
//    SI → CGS factors worked out here by hand, its wall gives openBF's own pressure law, and it solves
//    in hepaflow with outflow equal to inflow;
//  - export → import gives back the same network and parameters to 1e-12;
//  - bad files are Errors naming the file and the item (the Circle of Willis' merging node included).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "interop/format_openbf.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/progress.h"
#include "solver/model.h"
#include "solver/simulation.h"

namespace hepaflow::interop {
namespace {

namespace fs = std::filesystem;
using solver::OutletKind;
using solver::WallLaw;

const fs::path kBifurcation = "tests/interop/data/openbf_bifurcation.yaml";

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hepaflow_openbf_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

// Relative comparison for converted values: the conversions are a few multiplications, so 1e-12.
void expect_rel(double actual, double expected, const std::string& what) {
  EXPECT_NEAR(actual, expected, 1e-12 * std::abs(expected)) << what;
}

// The Error's message when reading `text` as an openBF file (with a valid inlet file beside it).
std::string error_of(const std::string& text, const std::string& name) {
  const fs::path dir = temp_dir(name);
  write(dir / "case.yaml", text);
  write(dir / "case_inlet.dat", "0 1e-6\n0.5 2e-6\n1 1e-6\n");
  try {
    read_openbf(dir / "case.yaml");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("case.yaml"), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error for " << name;
  return "";
}

class OpenBF : public ::testing::Test {
 protected:
  void SetUp() override { Progress::set_quiet(true); }
};

TEST_F(OpenBF, HandWrittenBifurcationReadsWithTheSiToCgsFactors) {
  const Model model = read_openbf(kBifurcation);
  const Network& n = model.network;
  ASSERT_EQ(n.vessels.size(), 3u);
  EXPECT_EQ(n.length_unit, LengthUnit::kCentimetre);
  EXPECT_EQ(n.root().extra["label"], "P");
  ASSERT_EQ(n.root().children.size(), 2u);
  const Vessel& d1 = n.vessels[1];
  EXPECT_EQ(d1.extra["label"], "d1");
  expect_rel(n.root().length, 8.6, "L: 8.6e-2 m = 8.6 cm");
  expect_rel(n.root().radius_in, 0.75, "R0 = 0.75 cm");
  expect_rel(d1.radius_in, 0.55, "Rp");
  expect_rel(d1.radius_out, 0.50, "Rd");

  const solver::SolverParameters& p = model.params;
  expect_rel(p.blood.density_g_per_cm3, 1.06, "1060 kg/m^3 = 1.06 g/cm^3");
  expect_rel(p.blood.viscosity_g_per_cm_s, 0.04, "4e-3 Pa s = 0.04 P");
  EXPECT_EQ(p.flow.profile, solver::VelocityProfile::kPowerLaw);
  EXPECT_EQ(p.flow.gamma, 9.0);
  expect_rel(p.flow.period_s, 1.0, "period = the inlet file's last time");
  EXPECT_EQ(p.numerics.max_periods, 100);
  expect_rel(p.numerics.cfl, 0.9, "Ccfl");

  const solver::WallParameters& root_wall = p.wall_of(0);
  EXPECT_EQ(root_wall.law, WallLaw::kSqrtArea);
  expect_rel(root_wall.young_modulus_g_per_cm_s2, 5e6, "500 kPa = 5e6 dyn/cm^2");
  expect_rel(root_wall.thickness_cm, 0.1, "h0 1 mm");
  // d1 has no h0: openBF's h0(R0) = R0(0.2802 e^{-505.3 R0} + 0.1324 e^{-11.14 R0}) at R = 5.25 mm.
  const double r_mean = 0.525e-2;
  const double h_expected =
      r_mean * (0.2802 * std::exp(-505.3 * r_mean) + 0.1324 * std::exp(-11.14 * r_mean));
  expect_rel(p.wall_of(1).thickness_cm, h_expected * 100.0, "computed h0");
  expect_rel(p.wall_of(2).thickness_cm, 0.08, "h0 0.8 mm");

  for (int id : n.terminal_ids()) {
    const solver::OutletParameters& o = p.outlet_of(id);
    EXPECT_EQ(o.kind, OutletKind::kRcr);
    expect_rel(o.r1_dyn_s_per_cm5, 680.0, "R1 6.8e7 Pa s/m^3 = 680 dyn s/cm^5");
    expect_rel(o.r2_dyn_s_per_cm5, 10000.0, "R2 1e9 Pa s/m^3");
    expect_rel(o.c_cm5_per_dyn, 3.7e-5, "Cc 3.7e-10 m^3/Pa = 3.7e-5 cm^5/dyn");
  }
  ASSERT_TRUE(model.inflow.has_value());
  EXPECT_EQ(model.inflow->t_s.size(), 41u);
  expect_rel(model.inflow->q_ml_per_s.front(), 1.0, "1e-6 m^3/s = 1 mL/s");
}

TEST_F(OpenBF, WallIsOpenBFsPressureLaw) {
  // openBF: P = Pext + β(sqrt(A/A0) − 1), β = sqrt(π/A0)·h0·E/(1 − σ²), σ = 1/2 (SI), against
  // hepaflow's sqrt_area law with the imported E, h, p0, at 1.3·A0.
  const fs::path dir = temp_dir("wall");
  write(dir / "w.yaml",
        "project_name: w\nblood: {rho: 1050.0, mu: 3.5e-3}\nnetwork:\n"
        "  - {label: a, sn: 1, tn: 2, L: 0.1, R0: 0.004, E: 4.0e5, h0: 6.0e-4, Pext: 2000.0, Rt: 0.3}\n");
  write(dir / "w_inlet.dat", "0 1e-6\n0.8 1e-6\n");
  const Model model = read_openbf(dir / "w.yaml");
  const solver::WallParameters& wall = model.params.wall_of(0);
  const double r0 = 0.004;
  const double a0 = std::numbers::pi * r0 * r0;
  const double beta = std::sqrt(std::numbers::pi / a0) * 6e-4 * 4e5 / 0.75;
  const double p_openbf_pa = 2000.0 + beta * (std::sqrt(1.3) - 1.0);
  const double r0_cm = 0.4;
  const double s0 = std::sqrt(std::numbers::pi) * r0_cm;
  const double p_hepaflow = solver::law_pressure(wall.law, wall.stiffness(r0_cm), s0,
                                                 wall.p0_mmHg * solver::kDynPerCm2PerMmHg, 1.3 * s0 * s0);
  EXPECT_NEAR(p_hepaflow / 10.0, p_openbf_pa, 1e-10 * p_openbf_pa);
  // Rt = 0.3 → a resistance Zc·1.3/0.7, Zc = ρc0/A0, c0² = β/(2ρ) (openBF's wave speed at A0).
  const double zc = 1050.0 * std::sqrt(beta / (2.0 * 1050.0)) / a0;
  const solver::OutletParameters& outlet = model.params.outlet_of(0);
  EXPECT_EQ(outlet.kind, OutletKind::kResistance);
  expect_rel(outlet.resistance_dyn_s_per_cm5, zc * 1.3 / 0.7 * 1e-5, "Rt resistance");
}

TEST_F(OpenBF, HandWrittenBifurcationSolvesWithOutflowEqualToInflow) {
  const Model model = read_openbf(kBifurcation);
  solver::SolverParameters p = model.params;
  p.numerics.cfl = 0.5;
  // The uniform grid this test's tolerances were set on (the inflow's mean sampled at its Δt to 1e-6).
  p.numerics.grid = solver::GridSpacing::kPointsPerCm;
  p.numerics.points_per_cm = 5.0;
  const solver::InflowWaveform inflow(model.inflow->t_s, model.inflow->q_ml_per_s, p.flow.period_s);
  const solver::SimulationResult r = solver::simulate(model.network, p, inflow);
  std::printf(
      "measured: openBF bifurcation in hepaflow: periodic after %d periods, dt %.3g s, outflow/inflow - 1 = "
      "%.2e\n",
      r.n_periods, r.dt_s, r.mass_balance.outflow / r.mass_balance.inflow - 1.0);
  EXPECT_NEAR(r.mass_balance.inflow, inflow.mean(), 1e-6 * inflow.mean());
  // inflow − outflow − storage is the solver's volume bookkeeping (round-off); a periodic state
  // stores nothing over a period (the solver's storage_tolerance, 1e-6, plus round-off).
  const solver::MassBalance& m = r.mass_balance;
  EXPECT_LT(std::abs(m.inflow - m.outflow - m.storage), 1e-9 * m.inflow);
  EXPECT_LT(r.mass_balance.relative_imbalance(), 1e-5);
  const double q1 = r.vessels[1].mean_q_out;
  const double q2 = r.vessels[2].mean_q_out;
  EXPECT_NEAR(q1 + q2, r.mass_balance.outflow, 1e-9 * r.mass_balance.outflow);
  EXPECT_NEAR(q1 / q2, 1.0, 0.05) << "equal windkessels take nearly equal flow";
  // A periodic RCR stores nothing in C over a period, so its mean pressure is (R1 + R2)·mean q:
  // 10680 dyn s/cm^5 here. 1e-3: the periodicity tolerance and the sampled means.
  for (int id : model.network.terminal_ids()) {
    const solver::VesselResult& v = r.vessels[static_cast<std::size_t>(id)];
    const double expected = (680.0 + 10000.0) * v.mean_q_out;
    EXPECT_NEAR(v.mean_p.back(), expected, 1e-3 * expected) << "vessel " << id;
  }
}

TEST_F(OpenBF, ExportThenImportGivesBackNetworkAndParameters) {
  Model model;
  Network& n = model.network;
  n.name = "tree5";
  n.length_unit = LengthUnit::kMillimetre;
  auto add = [&](int id, std::optional<int> parent, std::vector<int> children, double length, double r_in,
                 double r_out) {
    Vessel v;
    v.id = id;
    v.parent = parent;
    v.children = std::move(children);
    v.length = length;
    v.radius_in = r_in;
    v.radius_out = r_out;
    v.extra["label"] = "seg" + std::to_string(id);
    n.vessels.push_back(v);
  };
  add(0, std::nullopt, {1, 2}, 41.3, 6.1, 5.7);
  add(1, 0, {3, 4}, 23.9, 4.3, 3.9);
  add(2, 0, {}, 31.7, 3.1, 2.9);
  add(3, 1, {}, 17.1, 2.7, 2.6);
  add(4, 1, {}, 19.3, 2.4, 2.1);
  solver::SolverParameters& p = model.params;
  model.has_params = true;
  p.blood.density_g_per_cm3 = 1.055;
  p.blood.viscosity_g_per_cm_s = 0.0351;
  p.wall.law = WallLaw::kSqrtArea;
  p.wall.young_modulus_g_per_cm_s2 = 3.7e6;
  p.wall.thickness_cm = 0.071;
  p.wall.p0_mmHg = 9.5;
  solver::WallParameters stiff = p.wall;
  stiff.young_modulus_g_per_cm_s2 = 8.1e6;
  stiff.thickness_cm = 0.043;
  stiff.p0_mmHg = 0.0;
  p.vessel_walls[3] = stiff;
  p.flow.profile = solver::VelocityProfile::kPowerLaw;
  p.flow.gamma = 7.0;
  p.flow.period_s = 0.85;
  p.numerics.cfl = 0.45;
  p.numerics.max_periods = 37;
  p.outlet.kind = OutletKind::kRcr;
  p.outlet.r1_dyn_s_per_cm5 = 1234.5;
  p.outlet.r2_dyn_s_per_cm5 = 23456.7;
  p.outlet.c_cm5_per_dyn = 3.21e-5;
  p.outlet.p_venous_mmHg = 4.5;
  solver::OutletParameters resistance;
  resistance.kind = OutletKind::kResistance;
  resistance.resistance_dyn_s_per_cm5 = 31415.9;
  p.terminal_outlets[4] = resistance;
  model.inflow = solver::InflowSamples{{0.0, 0.1, 0.3, 0.85}, {12.0, 310.5, -20.25, 12.0}};

  const fs::path dir = temp_dir("roundtrip");
  std::vector<std::string> notes;
  const std::vector<fs::path> written = write_openbf(model, dir, notes);
  ASSERT_EQ(written.size(), 2u);
  const Model back = read_openbf(written.front());
  const Network n_mm = convert_length_unit(back.network, LengthUnit::kMillimetre);
  ASSERT_EQ(n_mm.vessels.size(), n.vessels.size());
  for (std::size_t i = 0; i < n.vessels.size(); ++i) {
    const Vessel& a = n.vessels[i];
    const Vessel& b = n_mm.vessels[i];
    const std::string where = "vessel " + std::to_string(i);
    EXPECT_EQ(a.parent, b.parent) << where;
    EXPECT_EQ(a.children, b.children) << where;
    EXPECT_EQ(a.extra["label"], b.extra["label"]) << where;
    expect_rel(b.length, a.length, where + " length");
    expect_rel(b.radius_in, a.radius_in, where + " radius_in");
    expect_rel(b.radius_out, a.radius_out, where + " radius_out");
    const solver::WallParameters& wa = p.wall_of(a.id);
    const solver::WallParameters& wb = back.params.wall_of(b.id);
    EXPECT_EQ(wb.law, WallLaw::kSqrtArea) << where;
    expect_rel(wb.young_modulus_g_per_cm_s2, wa.young_modulus_g_per_cm_s2, where + " E");
    expect_rel(wb.thickness_cm, wa.thickness_cm, where + " h");
    EXPECT_NEAR(wb.p0_mmHg, wa.p0_mmHg, 1e-12 * std::abs(wa.p0_mmHg)) << where << " p0";
    if (!a.is_terminal()) continue;
    const solver::OutletParameters& oa = p.outlet_of(a.id);
    const solver::OutletParameters& ob = back.params.outlet_of(b.id);
    EXPECT_EQ(ob.kind, oa.kind) << where;
    if (oa.kind == OutletKind::kRcr) {
      expect_rel(ob.r1_dyn_s_per_cm5, oa.r1_dyn_s_per_cm5, where + " R1");
      expect_rel(ob.r2_dyn_s_per_cm5, oa.r2_dyn_s_per_cm5, where + " R2");
      expect_rel(ob.c_cm5_per_dyn, oa.c_cm5_per_dyn, where + " C");
      expect_rel(ob.p_venous_mmHg, oa.p_venous_mmHg, where + " p_venous");
    } else {
      // Through Rt = (R − Zc)/(R + Zc) and back: a few roundings of Zc-sized numbers.
      expect_rel(ob.resistance_dyn_s_per_cm5, oa.resistance_dyn_s_per_cm5, where + " R");
    }
  }
  expect_rel(back.params.blood.density_g_per_cm3, p.blood.density_g_per_cm3, "rho");
  expect_rel(back.params.blood.viscosity_g_per_cm_s, p.blood.viscosity_g_per_cm_s, "mu");
  EXPECT_EQ(back.params.flow.profile, p.flow.profile);
  expect_rel(back.params.flow.gamma, p.flow.gamma, "gamma");
  expect_rel(back.params.flow.period_s, p.flow.period_s, "period");
  expect_rel(back.params.numerics.cfl, p.numerics.cfl, "cfl");
  EXPECT_EQ(back.params.numerics.max_periods, p.numerics.max_periods);
  ASSERT_TRUE(back.inflow.has_value());
  ASSERT_EQ(back.inflow->t_s.size(), model.inflow->t_s.size());
  for (std::size_t i = 0; i < model.inflow->t_s.size(); ++i) {
    expect_rel(back.inflow->t_s[i] + 1.0, model.inflow->t_s[i] + 1.0, "t");
    expect_rel(back.inflow->q_ml_per_s[i], model.inflow->q_ml_per_s[i], "q");
  }
}

TEST_F(OpenBF, BadFilesAreErrorsNamingTheFileAndItem) {
  const std::string head = "project_name: case\nblood: {rho: 1060.0, mu: 0.004}\nnetwork:\n";
  const std::string a = "  - {label: a, sn: 1, tn: 2, L: 0.1, R0: 0.01, E: 4.0e5, h0: 1.0e-3}\n";
  const std::string b = "  - {label: b, sn: 2, tn: 3, L: 0.1, R0: 0.005, E: 4.0e5, h0: 1.0e-3}\n";

  EXPECT_NE(error_of(head + "  - {label: a, sn: 1\n", "syntax").find("line"), std::string::npos);
  EXPECT_NE(error_of(head + a + "  - {label: b, sn: 2, tn: 3, L: 0.1, R0: 0.005}\n", "no_e").find("vessel b"),
            std::string::npos);
  EXPECT_NE(error_of(head + a + "  - {label: b, sn: 2, tn: 3, L: ten, R0: 0.005, E: 4.0e5}\n", "bad_number")
                .find("vessel b.L"),
            std::string::npos);
  // Two vessels ending at node 3, as the vertebral arteries do at the basilar in the Circle of Willis.
  const std::string merging =
      error_of(head + a + b + "  - {label: c, sn: 2, tn: 4, L: 0.1, R0: 0.005, E: 4.0e5, h0: 1.0e-3}\n" +
                   "  - {label: d, sn: 4, tn: 3, L: 0.1, R0: 0.005, E: 4.0e5, h0: 1.0e-3}\n",
               "merging");
  EXPECT_NE(merging.find("node 3"), std::string::npos) << merging;
  EXPECT_NE(merging.find("trees"), std::string::npos) << merging;
  EXPECT_NE(error_of(head + a + "  - {label: b, sn: 5, tn: 6, L: 0.1, R0: 0.005, E: 4.0e5}\n", "two_inlets")
                .find("vessel b"),
            std::string::npos);
  EXPECT_NE(error_of(head + a + "  - {label: b, sn: 2, tn: 3, L: 0.1, R0: 0.005, E: 4.0e5, Rt: 1.0}\n",
                     "closed_end")
                .find("vessel b.Rt"),
            std::string::npos);
  EXPECT_NE(error_of(head + "  - {label: a, sn: 1, tn: 2, L: 0.1, R0: 0.01, E: 4.0e5, inlet: P}\n",
                     "pressure_inlet")
                .find("vessel a.inlet"),
            std::string::npos);
}

// Issue 16: a file cut at a vessel boundary is a valid tree of the vessels before the cut, whose
// parent of the lost vessels ends open (openBF's Rt = 0). Some terminals with outlet keys and some
// without is said, as a warning naming the file; a file where no terminal has them is not.
TEST_F(OpenBF, TerminalsWithoutOutletKeysBesideOthersWithThemAreWarned) {
  const std::string text = read_text_file(kBifurcation);
  const fs::path dir = temp_dir("cut");
  write(dir / "cut.yaml", text.substr(0, text.find("  - label: d2")));
  fs::copy_file("tests/interop/data/openbf_bifurcation_inlet.dat", dir / "openbf_bifurcation_inlet.dat");
  const auto said_reading = [](const fs::path& file) {
    Progress::set_quiet(false);
    ::testing::internal::CaptureStderr();
    read_openbf(file);
    Progress::set_quiet(true);
    return ::testing::internal::GetCapturedStderr();
  };
  // d1 keeps its windkessel; P lost d2 but not d1, so every terminal still has keys: nothing to say.
  EXPECT_EQ(said_reading(dir / "cut.yaml"), "");
  write(dir / "cut.yaml",
        text.substr(0, text.find("  - label: d1")) + text.substr(text.find("  - label: d2")));
  EXPECT_EQ(said_reading(dir / "cut.yaml"), "");
  // A third daughter without keys beside two with them: the file lost them, or never had them.
  write(dir / "cut.yaml", text +
                              "\n  - label: d3\n    sn: 2\n    tn: 5\n    L: 8.5e-2\n    R0: 0.3e-2\n"
                              "    E: 700.0e3\n    h0: 0.8e-3\n");
  const std::string said = said_reading(dir / "cut.yaml");
  EXPECT_NE(said.find((dir / "cut.yaml").string() + ": warning: 1 of 3 terminals have no outlet keys"),
            std::string::npos)
      << said;
  fs::remove_all(dir);
}

// Issue 16 (found by scripts/bad_input_sweep.sh): the folder of an openBF case given for its YAML file
// was exit 3 (yaml-cpp's stream failed on a directory); it is an error naming the folder.
TEST_F(OpenBF, FolderGivenForTheYamlFileIsAnInputError) {
  const fs::path dir = temp_dir("folder_as_yaml");
  try {
    read_openbf(dir);
    ADD_FAILURE() << "a folder was read as an openBF file";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), dir) << e.what();
    EXPECT_NE(e.problem().find("folder"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hepaflow::interop
