// Accuracy against speed of the solver's grid (issue 13): the Olufsen group's 9-vessel case and the
// phantom's two trees (healthy HLHS parameters), each run to its periodic state on
//   - the old default grid, 10 points per cm,
//   - the default wavelength grid (numerics.grid = "wavelength") and any --grid K:m given,
//   - a reference grid of --reference N points per cm (default 40), Δt by the same CFL rule,
// printing for each run the CPU time, periods, steps per period and grid points, and its difference
// from the reference: the RMS over the last period of p and q at the proximal, mid and distal point of
// every vessel, relative to the range (max − min) of the reference signal there, and for p also
// relative to its mean. The worst point of the network is printed, with the part of its difference
// that is a shift of the period's mean (on the phantom portal vein nearly all of it: the shortest
// vessels' ends, see docs/stages.md).
// Run: build/bench/bench_solver_accuracy [sample_data] [--reference 40] [--grid K:m[:min_points[:Z[:cfl]]]
// ...]
//      [--periodicity-tolerance 1e-3] [--case portal]
//      [--network N.network.json --params P.toml --inflow Q.csv]   (a further case, e.g. a real tree;
//      --case N.network.json runs only it)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "phantom/phantom.h"
#include "pipeline/progress.h"
#include "solver/inflow.h"
#include "solver/parameters.h"
#include "solver/simulation.h"

namespace {

using namespace hepaflow;
using namespace hepaflow::solver;

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

// A recorded periodic series at time t (linear between samples).
double sample_at(const std::vector<double>& series, double sample_dt_s, double t_s) {
  const auto n = series.size();
  const double x = t_s / sample_dt_s;
  const auto k = static_cast<std::size_t>(std::floor(x));
  const double w = x - std::floor(x);
  return (1.0 - w) * series[k % n] + w * series[(k + 1) % n];
}

struct Difference {
  double value = 0.0;       // RMS difference over the scale
  double scale = 0.0;       // the reference's range or mean there
  double mean_shift = 0.0;  // the difference's mean over the period, over the scale
  int vessel_id = 0;
  int point_idx = 0;  // 0 proximal, 1 mid, 2 distal
};

void keep_worst(Difference& worst, double rms, double mean, double scale, int vessel_id, int point_idx) {
  if (rms / scale > worst.value) worst = {rms / scale, scale, mean / scale, vessel_id, point_idx};
}

struct Comparison {
  Difference p_of_range, q_of_range, p_of_mean;
};

// The run's series against the reference's, the reference interpolated at the run's sample times.
Comparison compare(const SimulationResult& run, const SimulationResult& reference) {
  Comparison c;
  for (std::size_t k = 0; k < run.vessels.size(); ++k) {
    for (int point = 0; point < 3; ++point) {
      const PointSeries& s = run.vessels[k].series[static_cast<std::size_t>(point)];
      const PointSeries& r = reference.vessels[k].series[static_cast<std::size_t>(point)];
      // The RMS of the difference and its mean.
      auto rms = [&](const std::vector<double>& x, const std::vector<double>& x_ref, double& mean) {
        double sum = 0.0;
        mean = 0.0;
        for (std::size_t m = 0; m < x.size(); ++m) {
          const double d = x[m] - sample_at(x_ref, reference.sample_dt_s, run.sample_dt_s * m);
          sum += d * d;
          mean += d / static_cast<double>(x.size());
        }
        return std::sqrt(sum / static_cast<double>(x.size()));
      };
      auto range = [](const std::vector<double>& x) {
        const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
        return *hi - *lo;
      };
      double p_mean = 0.0;
      for (double p : r.p) p_mean += p / static_cast<double>(r.p.size());
      double p_shift = 0.0, q_shift = 0.0;
      const double p_rms = rms(s.p, r.p, p_shift);
      const double q_rms = rms(s.q, r.q, q_shift);
      const int id = run.vessels[k].id;
      keep_worst(c.p_of_range, p_rms, p_shift, range(r.p), id, point);
      keep_worst(c.p_of_mean, p_rms, p_shift, std::abs(p_mean), id, point);
      keep_worst(c.q_of_range, q_rms, q_shift, range(r.q), id, point);
    }
  }
  return c;
}

struct Case {
  std::string name;
  Network network;
  SolverParameters params;
  InflowWaveform inflow;
};

struct Grid {
  std::string label;
  NumericsParameters numerics;
};

struct Timed {
  SimulationResult result;
  double cpu_s = 0.0;
};

Timed run(const Case& c, const NumericsParameters& numerics) {
  SolverParameters p = c.params;
  p.numerics = numerics;
  Timed t;
  const double start = cpu_seconds();
  t.result = simulate(c.network, p, c.inflow);
  t.cpu_s = cpu_seconds() - start;
  return t;
}

std::string where(const Difference& d) {
  static const char* kPoints[] = {"prox", "mid", "dist"};
  char text[64];
  std::snprintf(text, sizeof text, "v%d %s", d.vessel_id, kPoints[d.point_idx]);
  return text;
}

void print_run(const char* label, const Timed& t, const Comparison* c) {
  const SimulationResult& r = t.result;
  std::printf("  %-22s CPU %7.3f s  %2d periods  %6d steps/period  %6ld points  set-up %4.1f%%", label,
              t.cpu_s, r.n_periods, r.n_steps_per_period, r.plan.n_points,
              100.0 * r.timings.setup_s / r.wall_time_s);
  if (c) {
    std::printf(
        "  P %.3f%% of range (%s, range %.3g mmHg; mean shift %+.3f%%), %.3f%% of mean; Q %.3f%% of range "
        "(%s, "
        "%.3g mL/s)",
        100.0 * c->p_of_range.value, where(c->p_of_range).c_str(), c->p_of_range.scale / kDynPerCm2PerMmHg,
        100.0 * c->p_of_range.mean_shift, 100.0 * c->p_of_mean.value, 100.0 * c->q_of_range.value,
        where(c->q_of_range).c_str(), c->q_of_range.scale);
  }
  std::printf("  |out/in - 1| %.1e\n", r.mass_balance.relative_imbalance());
}

NumericsParameters points_per_cm_grid(const NumericsParameters& base, double points_per_cm) {
  NumericsParameters n = base;
  n.grid = GridSpacing::kPointsPerCm;
  n.points_per_cm = points_per_cm;
  n.impedance_harmonics = 0;  // the old set-up, and the reference's: Z at every harmonic
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path data = "sample_data";
  double reference_points_per_cm = 40.0;
  std::optional<double> periodicity_tolerance;
  std::string only_case;  // run only the cases whose name contains this
  struct GridSpec {
    int harmonics = 0;
    double points_per_wavelength = 0.0;
    int min_points = 0;
    int impedance_harmonics = 0;
    double cfl = 0.0;
  };
  std::vector<GridSpec> extra_grids;
  // A network of the user's (a real tree) with its parameter and inflow files, as a further case.
  std::filesystem::path network_file, params_file, inflow_file;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--network" && i + 1 < argc) {
      network_file = argv[++i];
    } else if (arg == "--params" && i + 1 < argc) {
      params_file = argv[++i];
    } else if (arg == "--inflow" && i + 1 < argc) {
      inflow_file = argv[++i];
    } else if (arg == "--reference" && i + 1 < argc) {
      reference_points_per_cm = std::stod(argv[++i]);
    } else if (arg == "--case" && i + 1 < argc) {
      only_case = argv[++i];
    } else if (arg == "--periodicity-tolerance" && i + 1 < argc) {
      periodicity_tolerance = std::stod(argv[++i]);
    } else if (arg == "--grid" && i + 1 < argc) {
      GridSpec g;
      NumericsParameters defaults;
      g.min_points = defaults.min_points;
      g.impedance_harmonics = defaults.impedance_harmonics;
      if (std::sscanf(argv[++i], "%d:%lf:%d:%d:%lf", &g.harmonics, &g.points_per_wavelength, &g.min_points,
                      &g.impedance_harmonics, &g.cfl) < 2) {
        std::fprintf(stderr, "--grid K:m[:min_points[:impedance_harmonics[:cfl]]] (cfl 0: the case's)\n");
        return 2;
      }
      extra_grids.push_back(g);
    } else {
      data = arg;
    }
  }
  Progress::set_quiet(true);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each line as it is measured, also into a file

  std::vector<Case> cases;
  {
    const std::filesystem::path dir = data / "benchmarks/olufsen_9_vessel";
    SolverParameters p = read_parameters(dir / "params.toml");
    p.numerics = NumericsParameters{};  // the study's grids replace the file's points_per_cm
    cases.push_back({"Olufsen 9-vessel case", read_network(dir / "network.json"), p,
                     read_inflow(dir / "inflow.csv", p.flow.period_s)});
  }
  const PhantomTrees trees = grow_phantom_trees(PhantomOptions{});
  for (const char* tree : {"portal_vein", "hepatic_artery"}) {
    SolverParameters p = read_parameters(data / "params/healthy_hlhs" / (std::string(tree) + ".toml"));
    const std::string inflow = "inflow/hlhs_" + std::string(tree) + ".csv";
    const bool portal = std::string(tree) == "portal_vein";
    // The files' other numerics (periodicity, max_periods) stay; their grid is the study's.
    p.numerics.grid = GridSpacing::kWavelength;
    cases.push_back({std::string("phantom ") + tree, portal ? trees.portal_vein : trees.hepatic_artery, p,
                     read_inflow(data / inflow, p.flow.period_s)});
  }

  if (!network_file.empty()) {
    SolverParameters p = read_parameters(params_file);
    p.numerics.grid = GridSpacing::kWavelength;
    cases.push_back({network_file.filename().string(), read_network(network_file), p,
                     read_inflow(inflow_file, p.flow.period_s)});
  }

  for (Case& c : cases) {
    if (c.name.find(only_case) == std::string::npos) continue;
    if (periodicity_tolerance) c.params.numerics.periodicity_tolerance = *periodicity_tolerance;
    std::printf("%s (%zu vessels, %zu outlets)\n", c.name.c_str(), c.network.vessels.size(),
                c.network.terminal_ids().size());
    std::vector<Grid> grids = {{"10 points/cm (old)", points_per_cm_grid(c.params.numerics, 10.0)},
                               {"default wavelength", c.params.numerics}};
    for (const GridSpec& spec : extra_grids) {
      char label[64];
      std::snprintf(label, sizeof label, "K=%d m=%g min %d Z %d", spec.harmonics, spec.points_per_wavelength,
                    spec.min_points, spec.impedance_harmonics);
      std::string name = label;
      if (spec.cfl > 0.0) name += " cfl " + std::to_string(spec.cfl).substr(0, 4);
      Grid g{name, c.params.numerics};
      g.numerics.harmonics = spec.harmonics;
      g.numerics.points_per_wavelength = spec.points_per_wavelength;
      g.numerics.min_points = spec.min_points;
      g.numerics.impedance_harmonics = spec.impedance_harmonics;
      if (spec.cfl > 0.0) g.numerics.cfl = spec.cfl;
      grids.push_back(g);
    }
    const Timed reference = run(c, points_per_cm_grid(c.params.numerics, reference_points_per_cm));
    const std::string ref_label =
        "reference " + std::to_string(static_cast<int>(reference_points_per_cm)) + "/cm";
    print_run(ref_label.c_str(), reference, nullptr);
    for (const Grid& g : grids) {
      const Timed t = run(c, g.numerics);
      const Comparison comparison = compare(t.result, reference.result);
      print_run(g.label.c_str(), t, &comparison);
    }
  }
  return 0;
}
