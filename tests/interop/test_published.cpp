// Verification beyond round trips (issue 17): public models, imported with `hepaflow convert`'s readers
// and solved by hepaflow, against the results their own tool publishes.
//
// svOneDSolver (SimVascular) checks its solver with test decks (tests/cases/*.in) and the values its
// test_integration.py expects. The decks here (tests/interop/data/sv_*.in) describe the same physical
// cases; each header names the deck and test it follows. hepaflow is compared at the same quantity and
// place; svOneDSolver checks its last time step, which for these steady cases is the steady state, so
// hepaflow's last-period mean is compared. Tolerances are svOneDSolver's own where hepaflow meets them;
// the comments say where and why they differ.
//
// Not covered here (docs/interop.md): the pressure-inlet decks (hepaflow prescribes the inlet flow),
// and bifurcation_RCR, whose expected values are
// the second cycle of a run that has not reached its periodic state, started from a state (capacitors
// at p_ref) that hepaflow's InitialState does not offer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "interop/convert.h"
#include "solver/inflow.h"
#include "solver/simulation.h"

namespace hepaflow::interop {
namespace {

namespace fs = std::filesystem;

const fs::path kData = "tests/interop/data";

solver::SimulationResult solve_deck(const std::string& deck) {
  const Model model = find_format("svonedsolver").read(kData / deck);
  const solver::InflowWaveform inflow(model.inflow->t_s, model.inflow->q_ml_per_s,
                                      model.params.flow.period_s);
  return solver::simulate(model.network, model.params, inflow);
}

// |actual/expected − 1| <= rtol, with both numbers in the message; the agreement is printed too.
void expect_relative(double expected, double actual, double rtol, const std::string& what) {
  const double deviation = std::abs(actual / expected - 1.0);
  std::printf("%-18s hepaflow %.10g, svOneDSolver %.10g, |ratio - 1| = %.1e\n", what.c_str(), actual,
              expected, deviation);
  EXPECT_LE(deviation, rtol) << what << ": hepaflow " << actual << ", svOneDSolver " << expected << " (rtol "
                             << rtol << ")";
}

// tests/cases/tube_rcr.in (test_tube_rcr) and tube_pressure.in (test_tube_pressure, the same expected
// values): p_in = Q 8 pi mu L / A^2 + p_out, p_out = Q (Rp + Rd) or the prescribed 10000 dyn/cm^2.
void expect_published_tube(const std::string& deck) {
  SCOPED_TRACE(deck);
  const solver::SimulationResult r = solve_deck(deck);
  const solver::VesselResult& tube = r.vessels.at(0);
  // svOneDSolver's rtol 1e-7 on p_in is not met by hepaflow (1.1e-7): its tube widens by
  // p / ((4/3) Eh/r0) ~ 1.1e-6 of its area under the wall law both tools share (A_out below), which
  // lowers the Poiseuille drop (~1/A^2) by up to ~2.2e-6 of its 1005 dyn/cm^2, i.e. 2e-7 of p_in. 5e-7
  // is that effect with a margin, still 1/180000 of the pressure drop being checked.
  expect_relative(11005.30965, tube.mean_p.front(), 5e-7, "p_in");
  // p_out whatever the wall: svOneDSolver's 1e-8.
  expect_relative(10000.0, tube.mean_p.back(), 1e-8, "p_out");
  // svOneDSolver's 1e-16 is below round-off of a time-stepped run; a steady start keeps hepaflow's
  // outflow at the inflow to round-off of ~1e6 steps.
  expect_relative(100.0, tube.mean_q_out, 1e-10, "q_out");
  expect_relative(1.0, tube.series[2].a.back(), 1e-5, "A_out");
}

TEST(PublishedSvOneDSolver, TubeWithRcrOutlet) { expect_published_tube("sv_tube_rcr.in"); }

TEST(PublishedSvOneDSolver, TubeIntoAPrescribedPressure) {
  // A PRESSURE outlet is read as a resistance outlet of R = 0 to that pressure.
  expect_published_tube("sv_tube_pressure.in");
  // ... and written back as one.
  const Model model = find_format("svonedsolver").read(kData / "sv_tube_pressure.in");
  const fs::path dir = fs::temp_directory_path() / "hepaflow_published_pressure";
  std::vector<std::string> notes;
  const fs::path deck = find_format("svonedsolver").write(model, dir, notes).front();
  const Model again = find_format("svonedsolver").read(deck);
  const solver::OutletParameters& outlet = again.params.outlet_of(0);
  EXPECT_EQ(outlet.kind, solver::OutletKind::kResistance);
  EXPECT_EQ(outlet.resistance_dyn_s_per_cm5, 0.0);
  EXPECT_DOUBLE_EQ(outlet.p_venous_mmHg, model.params.outlet_of(0).p_venous_mmHg);
  fs::remove_all(dir);
}

// The published pressures of an aortic bifurcation deck, dyn/cm^2: parent inlet, the junction,
// daughters' outlets.
struct BifurcationPressures {
  double parent_in, junction, daughter_out;
};

// tests/cases/bifurcation_R.in (test_bifurcation_R), bifurcation_R_linear.in (the same expected
// values) and bifurcation_P (test_bifurcation_P): Poiseuille drops in the parent and in each daughter,
// the daughters in parallel into R or into a prescribed pressure.
void expect_published_bifurcation(const std::string& deck, const BifurcationPressures& published) {
  SCOPED_TRACE(deck);
  const solver::SimulationResult r = solve_deck(deck);
  const solver::VesselResult& parent = r.vessels.at(0);
  // svOneDSolver's rtol 1e-5 on every value (1e-6 on bifurcation_P's flows, met here too).
  constexpr double kRtol = 1e-5;
  expect_relative(published.parent_in, parent.mean_p.front(), kRtol, "parent p_in");
  expect_relative(published.junction, parent.mean_p.back(), kRtol, "parent p_out");
  for (int id : {1, 2}) {
    const solver::VesselResult& daughter = r.vessels.at(static_cast<std::size_t>(id));
    const std::string which = "daughter " + std::to_string(id);
    expect_relative(published.junction, daughter.mean_p.front(), kRtol, which + " p_in");
    expect_relative(published.daughter_out, daughter.mean_p.back(), kRtol, which + " p_out");
    expect_relative(3.9925, daughter.mean_q_out, 1e-6, which + " q_out");
  }
}

constexpr BifurcationPressures kIntoResistances{3997.46433118937, 3984.67700709878, 3958.0048};

TEST(PublishedSvOneDSolver, BifurcationWithResistancesOlufsenWall) {
  expect_published_bifurcation("sv_bifurcation_R.in", kIntoResistances);
}

TEST(PublishedSvOneDSolver, BifurcationWithResistancesLinearWall) {
  expect_published_bifurcation("sv_bifurcation_R_linear.in", kIntoResistances);
}

TEST(PublishedSvOneDSolver, BifurcationIntoPrescribedPressures) {
  // A PRESSURE outlet is read as a resistance outlet of R = 0 to that pressure.
  expect_published_bifurcation("sv_bifurcation_P.in", {4039.45953118937, 4026.67220709878, 4000.0});
}

}  // namespace
}  // namespace hepaflow::interop
