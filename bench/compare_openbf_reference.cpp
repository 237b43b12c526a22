// hepaflow against openBF's own published results for one of its models (issue 17): the model's YAML
// is imported with `hepaflow convert`'s openBF reader and solved, and the pressure and flow at the
// vessels that openBF's test keeps reference files for are compared with those files.
//
// The folder holds the model YAML (one *.yaml), its inlet file, and ref/<label>_P.last,
// ref/<label>_Q.last as openBF writes them: one row per saved time, `t v(1) v(node2) v(node3)
// v(node4) v(M)`, the values at the vessel's first cell, at round(M/4), round(M/2), round(3M/4) and
// at its last cell, P in Pa (transmural plus Pext), Q in m^3/s, over the run's last cycle.
// hepaflow records x = 0, L/2 and L; columns 1, 3 and 5 are compared with those.
//
// openBF's test runs `solver.cycles` cycles from rest (A = A0, Q = 0, Windkessel capacitors at 0)
// and keeps the last one, which is not yet periodic. hepaflow is run twice: the same way (from rest,
// exactly that many periods: the like-for-like comparison), and to its own periodic state (how far
// the reference cycle is from periodic). Each is sampled at the reference times.
//
// Run: build/bench/compare_openbf_reference /tmp/openbf_adan   (docs/interop.md says how to fetch it)
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "interop/convert.h"
#include "pipeline/error.h"
#include "solver/inflow.h"
#include "solver/simulation.h"

namespace {

namespace fs = std::filesystem;
using namespace hepaflow;

constexpr double kPaPerMmHg = 133.322;
constexpr double kDynPerCm2PerPa = 10.0;
constexpr double kMlPerM3 = 1e6;

// One reference file: times and the five columns of values.
struct Reference {
  std::vector<double> t;
  std::vector<std::array<double, 5>> values;
};

Reference read_reference(const fs::path& file) {
  std::ifstream in(file);
  require(static_cast<bool>(in), file, "", "cannot be opened");
  Reference ref;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    double t = 0;
    std::array<double, 5> v{};
    if (!(fields >> t)) continue;
    for (double& x : v) require(static_cast<bool>(fields >> x), file, "", "a row has fewer than 6 columns");
    ref.t.push_back(t);
    ref.values.push_back(v);
  }
  require(ref.t.size() >= 2, file, "", "holds fewer than two rows");
  return ref;
}

fs::path the_yaml(const fs::path& folder) {
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() == ".yaml" || entry.path().extension() == ".yml") return entry.path();
  }
  throw Error(folder, "", "holds no openBF model (*.yaml)");
}

// A recorded periodic series at time t from the start of its period (linear between samples).
double sample_at(const std::vector<double>& series, double sample_dt_s, double t_s) {
  const auto n = series.size();
  const double x = std::max(0.0, t_s) / sample_dt_s;
  const auto k = static_cast<std::size_t>(std::floor(x));
  const double w = x - std::floor(x);
  return (1.0 - w) * series[k % n] + w * series[(k + 1) % n];
}

struct Difference {
  double rms_percent_of_range = 0, mean = 0, max = 0, min = 0;  // mean/max/min: hepaflow − reference
};

Difference compare(const std::vector<double>& reference, const std::vector<double>& ours) {
  const auto [lo, hi] = std::minmax_element(reference.begin(), reference.end());
  double squares = 0, mean_ref = 0, mean_ours = 0;
  for (std::size_t k = 0; k < reference.size(); ++k) {
    squares += (ours[k] - reference[k]) * (ours[k] - reference[k]);
    mean_ref += reference[k];
    mean_ours += ours[k];
  }
  const double n = static_cast<double>(reference.size());
  Difference d;
  d.rms_percent_of_range = 100.0 * std::sqrt(squares / n) / (*hi - *lo);
  d.mean = (mean_ours - mean_ref) / n;
  d.max = *std::max_element(ours.begin(), ours.end()) - *hi;
  d.min = *std::min_element(ours.begin(), ours.end()) - *lo;
  return d;
}

solver::SimulationResult solve(const interop::Model& model, const solver::SimulationOptions& options) {
  const solver::InflowWaveform inflow(model.inflow->t_s, model.inflow->q_ml_per_s,
                                      model.params.flow.period_s);
  return solver::simulate(model.network, model.params, inflow, options);
}

// hepaflow's P (Pa) or Q (m^3/s) at one of its three recorded points, at the reference's times.
std::vector<double> ours_at(const solver::SimulationResult& r, int vessel, int point, bool pressure,
                            const Reference& ref, double period_s) {
  const solver::PointSeries& s =
      r.vessels[static_cast<std::size_t>(vessel)].series[static_cast<std::size_t>(point)];
  std::vector<double> out;
  for (double t : ref.t) {
    const double phase = t - period_s * std::floor(t / period_s + 1e-9);
    out.push_back(pressure ? sample_at(s.p, r.sample_dt_s, phase) / kDynPerCm2PerPa
                           : sample_at(s.q, r.sample_dt_s, phase) / kMlPerM3);
  }
  return out;
}

std::vector<double> column(const Reference& ref, int c) {
  std::vector<double> out;
  for (const auto& row : ref.values) out.push_back(row[static_cast<std::size_t>(c)]);
  return out;
}

void print_vessel(const std::string& label, int vessel, const Reference& p_ref, const Reference& q_ref,
                  const solver::SimulationResult& r, double period_s) {
  static const char* kWhere[3] = {"x=0", "x=L/2", "x=L"};
  for (int point = 0; point < 3; ++point) {
    const int c = 2 * point;  // reference columns 1, 3, 5 = x = 0, ~L/2, ~L
    const Difference p = compare(column(p_ref, c), ours_at(r, vessel, point, true, p_ref, period_s));
    std::vector<double> q_ref_ml = column(q_ref, c);
    for (double& q : q_ref_ml) q *= kMlPerM3;
    std::vector<double> q_ours = ours_at(r, vessel, point, false, q_ref, period_s);
    for (double& q : q_ours) q *= kMlPerM3;
    const Difference q = compare(q_ref_ml, q_ours);
    std::printf("%-26s %-6s | %6.2f %7.2f %7.2f %7.2f | %6.2f %8.3f\n", label.c_str(), kWhere[point],
                p.rms_percent_of_range, p.mean / kPaPerMmHg, p.max / kPaPerMmHg, p.min / kPaPerMmHg,
                q.rms_percent_of_range, q.mean);
  }
}

void print_comparison(const std::string& title, const interop::Model& model, const fs::path& folder,
                      const solver::SimulationResult& r) {
  std::printf("\n%s: %d periods, dt = %.3g s, %d steps per period\n", title.c_str(), r.n_periods, r.dt_s,
              r.n_steps_per_period);
  std::printf("%-26s %-6s | P: RMS%%  mean    sys     dia   (mmHg) | Q: RMS%%  mean (mL/s)\n", "vessel",
              "where");
  std::map<std::string, int> id_of_label;
  for (const Vessel& v : model.network.vessels) {
    if (v.extra.contains("label")) id_of_label[v.extra["label"].get<std::string>()] = v.id;
  }
  std::vector<fs::path> p_files;
  for (const auto& entry : fs::directory_iterator(folder / "ref")) {
    const std::string name = entry.path().filename().string();
    if (name.size() > 7 && name.ends_with("_P.last")) p_files.push_back(entry.path());
  }
  std::sort(p_files.begin(), p_files.end());
  for (const fs::path& p_file : p_files) {
    const std::string name = p_file.filename().string();
    const std::string label = name.substr(0, name.size() - 7);
    const auto found = id_of_label.find(label);
    require(found != id_of_label.end(), p_file, "",
            "names vessel " + label + ", which the model does not have");
    print_vessel(label, found->second, read_reference(p_file),
                 read_reference(folder / "ref" / (label + "_Q.last")), r, model.params.flow.period_s);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr,
                 "usage: %s FOLDER   (the openBF model YAML, its inlet file, ref/*_P.last, *_Q.last)\n",
                 argv[0]);
    return 2;
  }
  try {
    const fs::path folder = argv[1];
    const interop::Model model = interop::find_format("openbf").read(the_yaml(folder));
    const int cycles = model.params.numerics.max_periods;  // openBF's solver.cycles

    solver::SimulationOptions as_openbf;
    as_openbf.initial_state = solver::InitialState::kRest;
    as_openbf.fixed_periods = cycles;
    as_openbf.record_point_means = false;
    print_comparison("hepaflow from rest, " + std::to_string(cycles) + " periods (as openBF's test)", model,
                     folder, solve(model, as_openbf));

    // To periodicity: openBF's cycle count is only its test's length, not a limit of the model.
    interop::Model to_periodic = model;
    to_periodic.params.numerics.max_periods = solver::NumericsParameters{}.max_periods;
    solver::SimulationOptions periodic;
    periodic.record_point_means = false;
    print_comparison("hepaflow periodic", model, folder, solve(to_periodic, periodic));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compare_openbf_reference: %s\n", e.what());
    return 1;
  }
  return 0;
}
