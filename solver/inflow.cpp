#include "solver/inflow.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "pipeline/atomic_file.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/progress.h"

namespace hepaflow::solver {
namespace {

// A gap this large between the last sample and T is reported (the wrap is then more than a step).
constexpr double kLongWrapFraction = 0.1;
// The largest inflow magnitude read, mL/s: a human aorta peaks near 600 mL/s, so 1e5 is a unit
// mistake or a corrupt number, whose steady state would overflow the wall law.
constexpr double kMaxFlowMlPerS = 1e5;

}  // namespace

InflowWaveform::InflowWaveform(std::vector<double> t_s, std::vector<double> q_ml_per_s, double period_s,
                               const std::filesystem::path& file, const std::string& period_source)
    : t_s_(std::move(t_s)), q_(std::move(q_ml_per_s)), period_s_(period_s) {
  require(t_s_.size() == q_.size(), file, "t_s", "needs as many flow values as times");
  // One row is no waveform: a constant inflow is written as two rows (t = 0 and t = T).
  require(
      t_s_.size() >= 2, file, "t_s",
      "needs at least two samples (got " + std::to_string(t_s_.size()) + "); a constant flow is two rows");
  require(period_s_ > 0.0 && std::isfinite(period_s_), file, "period", "must be positive");
  // A relative slack for "the last sample is at T": the files are written with ~10 digits.
  const double slack_s = 1e-6 * period_s_;
  require(std::abs(t_s_.front()) <= slack_s, file, "t_s", "the first sample must be at t = 0");
  t_s_.front() = 0.0;
  for (std::size_t i = 0; i < t_s_.size(); ++i) {
    const std::string item = "sample " + std::to_string(i + 1);
    require(std::isfinite(t_s_[i]) && std::isfinite(q_[i]), file, item, "not a finite number");
    if (i > 0) require(t_s_[i] > t_s_[i - 1], file, item, "t_s must increase strictly");
    require(std::abs(q_[i]) <= kMaxFlowMlPerS, file, item,
            "q = " + format_number(q_[i]) + " mL/s is no blood flow (at most " +
                format_number(kMaxFlowMlPerS) + " mL/s in magnitude; is the file in other units?)");
  }
  // Retrograde (negative) flow is real (hepatofugal portal flow); no flow at all is nothing to simulate.
  require(std::any_of(q_.begin(), q_.end(), [](double q) { return q != 0.0; }), file, "q_ml_per_s",
          "the flow is zero at every sample: there is no flow to simulate");
  require(t_s_.back() <= period_s_ + slack_s, file, "t_s",
          "the last sample (" + std::to_string(t_s_.back()) +
              " s) lies beyond the period T = " + std::to_string(period_s_) + " s " +
              (period_source.empty() ? std::string("of the parameter file") : "(" + period_source + ")"));
  const double last_sample_s = t_s_.back();
  // The waveform wraps linearly from the last sample to the first: over a long gap that is seldom what
  // was measured (a file for a slower heart, say), so it is said.
  if (period_s_ - last_sample_s > kLongWrapFraction * period_s_) {
    Progress::note((file.empty() ? std::string("inflow") : file.string()) + ": warning: the samples end at " +
                   format_number(last_sample_s) + " s of the period T = " + format_number(period_s_) +
                   " s; q(t) is interpolated linearly back to the first sample over the remaining " +
                   format_number(period_s_ - last_sample_s) + " s");
  }
  if (t_s_.back() >= period_s_ - slack_s && t_s_.size() > 1) {
    t_s_.back() = period_s_;  // the repeat of the first sample: keep its own value
  } else {
    t_s_.push_back(period_s_);
    q_.push_back(q_.front());
  }
}

InflowWaveform InflowWaveform::constant(double q_ml_per_s, double period_s) {
  return InflowWaveform({0.0, period_s}, {q_ml_per_s, q_ml_per_s}, period_s);
}

double InflowWaveform::operator()(double t_s) const {
  double t = std::fmod(t_s, period_s_);
  if (t < 0.0) t += period_s_;
  const auto upper = std::upper_bound(t_s_.begin(), t_s_.end(), t);
  if (upper == t_s_.begin()) return q_.front();
  if (upper == t_s_.end()) return q_.back();
  const std::size_t i = static_cast<std::size_t>(upper - t_s_.begin()) - 1;
  const double w = (t - t_s_[i]) / (t_s_[i + 1] - t_s_[i]);
  return (1.0 - w) * q_[i] + w * q_[i + 1];
}

double InflowWaveform::peak_magnitude() const {
  double peak = 0.0;
  for (double q : q_) peak = std::max(peak, std::abs(q));
  return peak;
}

double InflowWaveform::mean() const {
  double volume = 0.0;
  for (std::size_t i = 0; i + 1 < t_s_.size(); ++i)
    volume += 0.5 * (q_[i] + q_[i + 1]) * (t_s_[i + 1] - t_s_[i]);
  return volume / period_s_;
}

namespace {

// A file of whitespace-separated `time flow` rows with no header (SimVascular's inflow.flow, the
// Olufsen group's Qin files): its first data line holds two numbers and no comma.
bool is_whitespace_columns(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    if (line.find(',') != std::string::npos) return false;
    std::istringstream fields(line);
    double t = 0.0, q = 0.0;
    std::string rest;
    return static_cast<bool>(fields >> t >> q) && !(fields >> rest);
  }
  return false;
}

InflowSamples read_whitespace_samples(const std::filesystem::path& file, const std::string& text) {
  std::istringstream in(text);
  std::string line;
  InflowSamples samples;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    double time = 0.0, flow = 0.0;
    std::string rest;
    require(static_cast<bool>(fields >> time >> flow) && !(fields >> rest), file,
            "line " + std::to_string(line_number),
            "expected two numbers, time (s) and flow (mL/s), separated by spaces");
    samples.t_s.push_back(time);
    samples.q_ml_per_s.push_back(flow);
  }
  return samples;
}

}  // namespace

InflowSamples read_inflow_samples(const std::filesystem::path& file) {
  const std::string text = read_text_file(file);
  if (is_whitespace_columns(text)) return read_whitespace_samples(file, text);
  const CsvTable table = read_csv(file);
  return {table.column_values("t_s", file), table.column_values("q_ml_per_s", file)};
}

InflowWaveform read_inflow(const std::filesystem::path& file, double period_s,
                           const std::string& period_source) {
  InflowSamples samples = read_inflow_samples(file);
  return InflowWaveform(std::move(samples.t_s), std::move(samples.q_ml_per_s), period_s, file, period_source);
}

}  // namespace hepaflow::solver
