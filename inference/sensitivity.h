// `hepaflow sensitivity`: global sensitivity and forward uncertainty of a model's outputs over
// ranges of its parameters. Each parameter is uniform on its range in its scale (log: ln θ uniform).
//
// Sobol (variance-based): Saltelli's design on a Sobol low-discrepancy sequence (Boost.Random), N base
// points of dimension 2k split into matrices A and B, and k matrices A_B^(i) (A with column i from B):
// N(k + 2) evaluations. With f_A, f_B, f_ABi the outputs and V the variance of f over A and B,
//   first order  S_i  = (1/N) Σ (f_B − f̄) (f_ABi − f_A) / V    (Saltelli et al. 2010, eq. (b) of table 2,
//                                                               centred on the mean f̄ of f_A and f_B)
//   total        ST_i = (1/2N) Σ (f_A − f_ABi)² / V            (Jansen 1999)
// with 95 % bootstrap confidence intervals (the half-width of the 2.5–97.5 % percentile interval over
// resamples of the N rows).
//
// Morris (elementary effects): r trajectories on a p-level grid of the unit cube, step Δ = p/(2(p − 1));
// each trajectory moves one parameter at a time by ±Δ in random order: r(k + 1) evaluations. Per
// parameter μ* = mean |EE|, μ = mean EE and σ = standard deviation of EE, with EE_i = Δf / (±Δ) in the
// unit (scaled) coordinates (Morris 1991; μ* of Campolongo et al. 2007).
//
// Output distributions (mean, standard deviation, quantiles) come from the A and B points (Sobol) or
// from every trajectory point (Morris, which over-weights the grid).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "inference/evaluate.h"
#include "inference/model.h"

namespace hepaflow::inference {

enum class SensitivityMethod { kSobol, kMorris };
inline std::array<std::pair<SensitivityMethod, const char*>, 2> enum_names(SensitivityMethod /*tag*/) {
  return {{{SensitivityMethod::kSobol, "sobol"}, {SensitivityMethod::kMorris, "morris"}}};
}

struct SensitivitySettings {
  SensitivityMethod method = SensitivityMethod::kSobol;
  int samples = 256;       // Sobol: base points N; Morris: trajectories r
  int bootstrap = 200;     // Sobol: bootstrap resamples
  int levels = 4;          // Morris: grid levels p (even)
  std::uint64_t seed = 1;  // Morris trajectories and bootstrap resamples
  int threads = 0;         // per process; 0: the hardware threads shared by the processes of a node
};

// Points in parameter values (one row per evaluation) and what they are.
struct SensitivityDesign {
  std::vector<std::vector<double>> points;
  std::size_t n_base = 0;  // Sobol: N (points are A, B, A_B^(1..k), N each); Morris: trajectories
};
SensitivityDesign sobol_design(const std::vector<ParameterRange>& ranges, int n_base);
SensitivityDesign morris_design(const std::vector<ParameterRange>& ranges, int n_trajectories, int levels,
                                std::uint64_t seed);

struct IndexRow {
  std::string output, parameter;
  double s1 = 0.0, s1_ci = 0.0, st = 0.0, st_ci = 0.0;  // Sobol
  double mu_star = 0.0, mu = 0.0, sigma = 0.0;          // Morris
};

struct DistributionRow {
  std::string output;
  std::size_t n = 0;
  double mean = 0.0, sd = 0.0, min = 0.0, q05 = 0.0, q25 = 0.0, q50 = 0.0, q75 = 0.0, q95 = 0.0, max = 0.0;
};

struct SensitivityResult {
  SensitivityMethod method = SensitivityMethod::kSobol;
  std::vector<std::string> parameter_names, output_names;
  SensitivityDesign design;
  std::vector<std::vector<double>> outputs;  // per point, per output
  std::vector<IndexRow> indices;             // per output, per parameter
  std::vector<DistributionRow> distributions;
};

// Indices from a design's outputs (every rank can call it; the result depends only on its arguments).
std::vector<IndexRow> sobol_indices(const SensitivityDesign& design,
                                    const std::vector<std::vector<double>>& outputs,
                                    const std::vector<std::string>& parameter_names,
                                    const std::vector<std::string>& output_names, int bootstrap,
                                    std::uint64_t seed);
std::vector<IndexRow> morris_indices(const SensitivityDesign& design,
                                     const std::vector<std::vector<double>>& outputs,
                                     const std::vector<ParameterRange>& ranges,
                                     const std::vector<std::string>& output_names);

// The whole analysis of `model` over `ranges`, samples spread over `session`'s ranks. On rank 0 the
// full result; on the others an empty one (no outputs). A failed evaluation is an Error naming the
// point.
SensitivityResult run_sensitivity(const Model& model, const std::vector<ParameterRange>& ranges,
                                  const SensitivitySettings& settings, const MpiSession& session);

// Writes samples.csv, sobol.csv or morris.csv, distributions.csv and plots/<output>.png into `dir`;
// returns the paths.
std::vector<std::filesystem::path> write_sensitivity(const std::filesystem::path& dir,
                                                     const SensitivityResult& result);

struct SensitivityOptions {
  std::filesystem::path network;  // *.network.json or an Olufsen folder
  std::filesystem::path params;   // parameter file (TOML): the values of every other key
  std::filesystem::path inflow;   // inflow waveform CSV
  std::filesystem::path ranges;   // [[parameter]] ranges and optional [[output]] entries (TOML)
  std::filesystem::path output;   // output folder
  SensitivityMethod method = SensitivityMethod::kSobol;  // sobol | morris
  int samples = 64;            // Sobol: base points N (N(k+2) runs); Morris: trajectories r (r(k+1) runs)
  int bootstrap = 200;         // bootstrap resamples of the Sobol confidence intervals
  int levels = 4;              // Morris grid levels
  int seed = 1;                // seed of the Morris trajectories and the bootstrap
  int threads = 0;             // threads per process (0: the node's cores shared by its processes)
  std::optional<int> periods;  // periods per run (default: to periodicity, per run)

  template <class F>
  void fields(F& f) {
    f("network", network, "network: *.network.json, or a folder with connectivity.txt and dimensions.txt");
    f("params", params, "solver parameter file (TOML) with the values of all other keys");
    f("inflow", inflow, "inflow waveform CSV (t_s,q_ml_per_s), one period");
    f("ranges", ranges, "parameter ranges (TOML: [[parameter]] key, min, max, scale; optional [[output]])");
    f("output", output, "output folder");
    f("method", method, "global sensitivity method");
    f("samples", samples, "Sobol: base points N (N*(k+2) solver runs); Morris: trajectories (r*(k+1) runs)");
    f("bootstrap", bootstrap, "bootstrap resamples for the Sobol confidence intervals");
    f("levels", levels, "Morris: grid levels p (even)");
    f("seed", seed, "seed of the Morris trajectories and the bootstrap resamples");
    f("threads", threads, "threads per process (0: the node's cores shared by its MPI processes)");
    f("periods", periods, "periods per solver run (default: run each to periodicity)");
  }
  void check() const;
};

// The driver: reads the inputs, runs the analysis over the MPI ranks (or local threads), and on rank 0
// writes the files of write_sensitivity and manifest.json.
void sensitivity(const SensitivityOptions& options);

}  // namespace hepaflow::inference
