#include "solver/impedance_command.h"

#include <cmath>
#include <complex>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"
#include "solver/parameters.h"

namespace hepaflow::solver {
namespace {

// Frequencies per progress step: each costs one memoised tree evaluation.
constexpr std::size_t kChunk = 64;
// The widest root a tree is built on, cm: the widest vessel of the body, the aortic root, is about
// 1.5 cm in radius, so a root of metres is another unit (mm, µm) or a corrupt number, whose tree
// would otherwise be refused for its size without naming the option.
constexpr double kWidestRootRadiusCm = 5.0;

std::vector<std::string> describe(const StructuredTreeParameters& p, const StructuredTreeSize& size) {
  char line[512];
  std::snprintf(
      line, sizeof line,
      "structured tree: r_root=%g cm alpha=%g beta=%g lrr=%g rmin=%g cm ks1=%g g/(cm*s^2) ks2=%g 1/cm "
      "ks3=%g g/(cm*s^2) rho=%g g/cm^3 mu=%g g/(cm*s) T=%g s; %.6g segments, %d distinct",
      p.root_radius_cm, p.alpha, p.beta, p.lrr, p.r_min_cm, p.ks1_g_per_cm_s2, p.ks2_per_cm,
      p.ks3_g_per_cm_s2, p.density_g_per_cm3, p.viscosity_g_per_cm_s, p.period_s, size.n_segments,
      size.n_distinct);
  return {line};
}

// ω_k = 2πk/T for k = 0..n_harmonics, rad/s.
std::vector<double> harmonics_rad_per_s(double period_s, int n_harmonics) {
  const std::size_t n_omega = static_cast<std::size_t>(n_harmonics) + 1;
  std::vector<double> omega(n_omega);
  for (std::size_t k = 0; k < n_omega; ++k) omega[k] = 2.0 * std::numbers::pi * k / period_s;
  return omega;
}

// Z(ω) in chunks, so that the progress bar moves on long lists of frequencies.
std::vector<std::complex<double>> impedance_at(const StructuredTreeParameters& p,
                                               const std::vector<double>& omega) {
  const std::size_t n_omega = omega.size();
  std::vector<std::complex<double>> z;
  z.reserve(n_omega);
  Progress bar("impedance", n_omega);
  for (std::size_t first = 0; first < n_omega; first += kChunk) {
    const std::size_t last = std::min(n_omega, first + kChunk);
    const std::vector<double> chunk(omega.begin() + static_cast<std::ptrdiff_t>(first),
                                    omega.begin() + static_cast<std::ptrdiff_t>(last));
    for (const auto& value : structured_tree_impedance(p, chunk)) z.push_back(value);
    bar.advance(last - first);
  }
  return z;
}

// The impedance CSV, to `file` or (when empty) to standard output.
void write_impedance(const std::filesystem::path& file, const std::vector<double>& omega,
                     const std::vector<std::complex<double>>& z, std::vector<std::string> comments) {
  CsvTable table;
  table.header = {"omega_rad_per_s", "re_Z", "im_Z"};
  for (std::size_t k = 0; k < omega.size(); ++k) table.rows.push_back({omega[k], z[k].real(), z[k].imag()});
  comments.emplace_back(
      "input impedance Z(omega_k), omega_k = 2*pi*k/T: omega in rad/s, re_Z and im_Z in dyn*s/cm^5");
  if (file.empty()) {
    for (const std::string& line : comments) std::printf("# %s\n", line.c_str());
    std::printf("omega_rad_per_s,re_Z,im_Z\n");
    for (const auto& row : table.rows) std::printf("%.10g,%.10g,%.10g\n", row[0], row[1], row[2]);
  } else {
    write_csv(file, table, comments);
  }
}

void write_impulse_response(const std::filesystem::path& file, const StructuredTreeParameters& p,
                            int n_samples, std::vector<std::string> comments) {
  const std::vector<double> response = structured_tree_impulse_response(p, n_samples);
  const double dt_s = p.period_s / n_samples;
  CsvTable ir;
  ir.header = {"t_s", "z_dyn_per_cm5"};
  for (std::size_t j = 0; j < response.size(); ++j) ir.rows.push_back({j * dt_s, response[j]});
  comments.emplace_back(
      "impulse response z(t_j), t_j = j*T/N: t in s, z in dyn*s/cm^5 per s = dyn/cm^5; "
      "p_n = dt * sum_j z_j q_(n-j), dt = T/N");
  write_csv(file, ir, comments);
}

}  // namespace

void ImpedanceOptions::check() const {
  // The flags carry a parameter file's [blood], [flow] and [outlet] keys, held to the same physical
  // bounds: past them the tree's impedance overflows (a density or viscosity of 1e300 printed NaN with
  // exit 0). The flag is the key's last part.
  try {
    BloodParameters{tree.density_g_per_cm3, tree.viscosity_g_per_cm_s}.check("");
    FlowParameters flow;
    flow.period_s = tree.period_s;
    flow.check("");
    OutletParameters outlet;
    outlet.tree = tree;
    outlet.check("", "outlet");
  } catch (const Error& e) {
    const std::size_t dot = e.item().rfind('.');
    throw OptionError(dot == std::string::npos ? e.item() : e.item().substr(dot + 1), e.problem());
  }
  require_option(!(tree.root_radius_cm > kWidestRootRadiusCm), "root_radius_cm",
                 "must be at most " + format_number(kWidestRootRadiusCm) +
                     " cm (the aortic root is about 1.5 cm), got " + format_number(tree.root_radius_cm) +
                     " cm: another unit?");
  tree.check();
  require_option(harmonics >= 0, "harmonics", "must be >= 0, got " + std::to_string(harmonics));
  require_option(samples >= 2, "samples", "must be >= 2, got " + std::to_string(samples));
  require_option(max_evaluations > 0.0, "max_evaluations", "must be positive");
  // Frequencies asked for, times the segments each costs (the tree's size is known without building it).
  const double n_distinct = static_cast<double>(structured_tree_size(tree).n_distinct);
  const double frequencies =
      static_cast<double>(harmonics) + 1.0 + (impulse_response.empty() ? 0.0 : samples / 2.0 + 1.0);
  const double evaluations = frequencies * n_distinct;
  require_option(evaluations <= max_evaluations, "harmonics",
                 "asks for " + format_number(evaluations) + " tree-segment evaluations (" +
                     format_number(frequencies) + " frequencies x " + format_number(n_distinct) +
                     " distinct segments), more than {max_evaluations} = " + format_number(max_evaluations) +
                     "; lower {harmonics} or {samples}, or raise the limit");
}

void run_impedance(const ImpedanceOptions& options) {
  options.check();
  const StructuredTreeParameters& p = options.tree;
  const std::vector<std::string> comments = describe(p, structured_tree_size(p));
  const std::vector<double> omega = harmonics_rad_per_s(p.period_s, options.harmonics);
  const std::vector<std::complex<double>> z = impedance_at(p, omega);
  // Never a NaN printed as a result: a tree the bounds let through but the model cannot evaluate is
  // refused (none is known).
  for (std::size_t k = 0; k < z.size(); ++k) {
    require(std::isfinite(z[k].real()) && std::isfinite(z[k].imag()),
            "impedance: Z is not finite at omega = " + format_number(omega[k]) +
                " rad/s: the tree's parameters are outside what the model evaluates");
  }
  write_impedance(options.output, omega, z, comments);
  if (!options.impulse_response.empty())
    write_impulse_response(options.impulse_response, p, options.samples, comments);
}

void setup_impedance_command(CLI::App& app) {
  auto options = std::make_shared<ImpedanceOptions>();
  add_cli_options(app, *options);
  app.callback([options] { run_impedance(*options); });
}

}  // namespace hepaflow::solver
