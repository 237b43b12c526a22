// The prescribed inflow at the root's inlet: one period of q(t), read from a CSV `t_s,q_ml_per_s`,
// interpolated linearly and repeated with the period T of the parameter file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace hepaflow::solver {

class InflowWaveform {
 public:
  // Samples t_s (strictly increasing, starting at 0, the last at most T) and q in mL/s (= cm^3/s).
  // If the last sample is at T it repeats the first; otherwise the waveform wraps from the last sample
  // to the first one of the next period. `file` names the source in errors, `period_source` where T
  // comes from (a sample beyond T is often a period that was never set: the fault is there).
  InflowWaveform(std::vector<double> t_s, std::vector<double> q_ml_per_s, double period_s,
                 const std::filesystem::path& file = {}, const std::string& period_source = "");

  // A constant flow (for steady problems).
  static InflowWaveform constant(double q_ml_per_s, double period_s);

  // q(t) in cm^3/s for any t ≥ 0 (periodic).
  double operator()(double t_s) const;
  // The exact mean over one period of the piecewise-linear waveform, cm^3/s.
  double mean() const;
  // The largest |q| over the period, cm^3/s (a sample's: the waveform is piecewise linear).
  double peak_magnitude() const;
  double period_s() const { return period_s_; }

 private:
  std::vector<double> t_s_;  // with the wrap sample at T appended
  std::vector<double> q_;
  double period_s_;
};

// An inflow file's rows as written, before any period is applied.
struct InflowSamples {
  std::vector<double> t_s;
  std::vector<double> q_ml_per_s;
};

// Reads a CSV with columns t_s and q_ml_per_s (comment lines '#' allowed), or a headerless file of
// whitespace-separated `time flow` rows in s and mL/s (SimVascular's inflow.flow).
InflowWaveform read_inflow(const std::filesystem::path& file, double period_s,
                           const std::string& period_source = "");
// The same file's rows (errors name the file and the line).
InflowSamples read_inflow_samples(const std::filesystem::path& file);

}  // namespace hepaflow::solver
