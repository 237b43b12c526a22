// Timed driver for the 1D solver (issue 3, performance): (a) a network of 9 vessels with 5
// structured-tree outlets for 8 periods, fast and naive convolution; (b) the phantom's two ground-truth
// networks (hepaflow phantom, default options) to periodicity. Prints the
// time per period and where it goes (set-up incl. impulse responses, interior, junctions, outlets incl.
// convolution, other); with --tables also (c) paper-style tables (its tables 4-6) of the root vessel for
// the four parameter sets; with --large also (d) a 919-vessel tree with 460 outlets.
// Run: build/bench/bench_solver [--tables] [--large] [sample_data folder]
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <string>

#include "phantom/phantom.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/parameters.h"
#include "solver/results.h"
#include "solver/simulation.h"
#include "tests/solver/solver_test_util.h"

namespace {

using namespace hepaflow;
using namespace hepaflow::solver;

// Process CPU time: the machines these run on are shared, so wall time overstates the cost.
double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

template <class F>
SimulationResult timed(double& cpu_s, F&& run) {
  const double start = cpu_seconds();
  SimulationResult r = run();
  cpu_s = cpu_seconds() - start;
  return r;
}

void report(const char* name, const Network& network, const SimulationResult& r, double cpu_s) {
  const SimulationTimings& t = r.timings;
  const double stepping = t.interior_s + t.junctions_s + t.outlets_s + t.other_s;
  const double setup = t.setup_s;
  std::printf(
      "%-34s %3zu vessels %2zu outlets  %2d periods  %5d steps/period  CPU %6.3f s (wall %6.3f s)"
      "  wall per period %6.4f s\n",
      name, network.vessels.size(), network.terminal_ids().size(), r.n_periods, r.n_steps_per_period, cpu_s,
      r.wall_time_s, stepping / r.n_periods);
  std::printf("%34s mass balance |outflow/inflow - 1| %.1e; memory estimate %.0f MB\n", "",
              r.mass_balance.relative_imbalance(), r.plan.memory_bytes / 1e6);
  std::printf(
      "%34s wall: set-up %5.1f%%  interior %5.1f%%  junctions %5.1f%%  outlets+convolution %5.1f%%  other "
      "%5.1f%%\n",
      "", 100.0 * setup / r.wall_time_s, 100.0 * t.interior_s / r.wall_time_s,
      100.0 * t.junctions_s / r.wall_time_s, 100.0 * t.outlets_s / r.wall_time_s,
      100.0 * t.other_s / r.wall_time_s);
}

}  // namespace

int main(int argc, char** argv) {
  bool tables = false, large = false;
  std::filesystem::path data = "sample_data";
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--tables") {
      tables = true;
    } else if (std::string(argv[i]) == "--large") {
      large = true;
    } else {
      data = argv[i];
    }
  }
  Progress::set_quiet(true);
  const SolverParameters ha = read_parameters(data / "params/healthy_hlhs/hepatic_artery.toml");
  const SolverParameters pv = read_parameters(data / "params/healthy_hlhs/portal_vein.toml");
  const InflowWaveform ha_inflow = read_inflow(data / "inflow/hlhs_hepatic_artery.csv", ha.flow.period_s);
  const InflowWaveform pv_inflow = read_inflow(data / "inflow/hlhs_portal_vein.csv", pv.flow.period_s);

  // (0) The Olufsen group's 9-vessel case (sample_data/benchmarks/olufsen_9_vessel; its reference C
  // code takes 70.1 s on one core) to the periodic solution.
  {
    const std::filesystem::path dir = data / "benchmarks/olufsen_9_vessel";
    const SolverParameters p = read_parameters(dir / "params.toml");
    const InflowWaveform q = read_inflow(dir / "inflow.csv", p.flow.period_s);
    const Network network = read_network(dir / "network.json");
    double cpu = 0.0;
    const SimulationResult r = timed(cpu, [&] { return simulate(network, p, q); });
    report("(0) Olufsen 9-vessel case", network, r, cpu);
    std::printf("%34s reference C/Fortran code: 70.1 s on one core (%.0fx)\n", "", 70.1 / cpu);
  }

  // (a) 9 vessels, 5 structured-tree outlets, 8 periods.
  const Network small = testing::murray_tree("small", 0.3, 4);
  SimulationOptions eight;
  eight.fixed_periods = 8;
  double cpu_fast = 0.0, cpu_naive = 0.0, cpu_pv = 0.0, cpu_ha = 0.0;
  const SimulationResult fast = timed(cpu_fast, [&] { return simulate(small, ha, ha_inflow, eight); });
  report("(a) 8 periods, fast convolution", small, fast, cpu_fast);
  SimulationOptions eight_naive = eight;
  eight_naive.naive_convolution = true;
  const SimulationResult naive =
      timed(cpu_naive, [&] { return simulate(small, ha, ha_inflow, eight_naive); });
  report("(a) 8 periods, naive convolution", small, naive, cpu_naive);
  std::printf("%34s outlet phase: naive %.3f s, fast %.3f s (%.1fx)\n", "", naive.timings.outlets_s,
              fast.timings.outlets_s, naive.timings.outlets_s / fast.timings.outlets_s);

  // (b) both liver trees to periodicity.
  const PhantomTrees trees = grow_phantom_trees(PhantomOptions{});
  const Network& portal = trees.portal_vein;
  const Network& artery = trees.hepatic_artery;
  const SimulationResult rp = timed(cpu_pv, [&] { return simulate(portal, pv, pv_inflow); });
  report("(b) portal vein to periodicity", portal, rp, cpu_pv);
  const SimulationResult ra = timed(cpu_ha, [&] { return simulate(artery, ha, ha_inflow); });
  report("(b) hepatic artery to periodicity", artery, ra, cpu_ha);
  std::printf("(b) both networks: CPU %.3f s, wall %.3f s\n", cpu_pv + cpu_ha,
              rp.wall_time_s + ra.wall_time_s);

  // (d) A tree the size of the 826-vessel pulmonary tree: 919 vessels and 460 structured-tree
  // outlets grown by Murray's law from a 6 mm portal trunk, healthy HLHS portal parameters, to
  // periodicity (run with OMP_NUM_THREADS=1 for one core; the set-up's outlets are built in parallel).
  if (large) {
    const Network tree = testing::murray_tree("large", 0.6, 459);
    double cpu = 0.0;
    const SimulationResult r = timed(cpu, [&] { return simulate(tree, pv, pv_inflow); });
    report("(d) 919-vessel tree to periodicity", tree, r, cpu);
  }
  if (!tables) return 0;

  // (c) The root vessel of each tree under the paper's four parameter sets (HLHS inflows for the HLHS
  // scenarios, DORV inflows for DORV), as in the paper's tables 4 (portal), 5 (hepatic) and 6 (WSS).
  std::printf("\n(c) root vessel, phantom networks (portal vein %zu vessels, hepatic artery %zu)\n",
              portal.vessels.size(), artery.vessels.size());
  std::printf("%-15s %-15s %8s %8s %8s %8s %9s %8s\n", "network", "scenario", "sys", "dia", "pulse", "mean",
              "q mL/s", "WSS Pa");
  for (const char* network_name : {"portal_vein", "hepatic_artery"}) {
    const bool is_portal = std::string(network_name) == "portal_vein";
    const Network& network = is_portal ? portal : artery;
    for (const char* scenario : {"healthy_hlhs", "early_fald", "late_fald", "dorv"}) {
      const SolverParameters p =
          read_parameters(data / "params" / scenario / (std::string(network_name) + ".toml"));
      const std::string patient = std::string(scenario) == "dorv" ? "dorv" : "hlhs";
      const InflowWaveform q =
          read_inflow(data / "inflow" / (patient + "_" + network_name + ".csv"), p.flow.period_s);
      const VesselSummary root = summarize(simulate(network, p, q)).front();
      std::printf("%-15s %-15s %8.1f %8.1f %8.1f %8.1f %9.2f %8.2f\n", network_name, scenario,
                  root.p_sys_mmHg, root.p_dia_mmHg, root.p_pulse_mmHg, root.p_mean_mmHg, root.q_mean_ml_s,
                  root.wss_mean_pa);
    }
  }
  return 0;
}
