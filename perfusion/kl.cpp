#include "perfusion/kl.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "pipeline/error.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

void require_sample(const std::vector<double>& sample, const char* name) {
  require(!sample.empty(), std::string("KL divergence: sample ") + name + " is empty");
  for (std::size_t i = 0; i < sample.size(); ++i) {
    require(std::isfinite(sample[i]),
            std::string("KL divergence: sample ") + name + " value " + std::to_string(i) + " is not finite");
  }
}

// The quantile q of sorted values, linearly interpolated (type 7 of Hyndman & Fan).
double quantile(const std::vector<double>& sorted, double q) {
  const double position = q * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (position - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

int number_of_bins(const std::vector<double>& a, const std::vector<double>& b, double range,
                   const KlOptions& options) {
  if (options.binning == Binning::kFixed) return options.bins;
  std::vector<double> pooled(a);
  pooled.insert(pooled.end(), b.begin(), b.end());
  std::sort(pooled.begin(), pooled.end());
  const double iqr = quantile(pooled, 0.75) - quantile(pooled, 0.25);
  // A sample concentrated on few values (territories share one value each) can have IQR = 0, where
  // Freedman–Diaconis gives no width: fall back to the fixed count.
  if (!(iqr > 0.0)) return options.bins;
  const double width = 2.0 * iqr / std::cbrt(static_cast<double>(pooled.size()));
  const double n_bins = std::ceil(range / width);
  return static_cast<int>(std::clamp(n_bins, 1.0, static_cast<double>(options.max_bins)));
}

std::vector<double> smoothed(const std::vector<double>& counts, double n_values, double pseudo_count) {
  const double total = n_values + pseudo_count * static_cast<double>(counts.size());
  std::vector<double> probabilities(counts.size());
  for (std::size_t i = 0; i < counts.size(); ++i) probabilities[i] = (counts[i] + pseudo_count) / total;
  return probabilities;
}

}  // namespace

void KlOptions::check() const {
  // A histogram of more bins than this holds nothing the samples can fill (a perfusion map has some
  // 1e5-1e6 points), and 1e9 bins took 16 GB before failing.
  constexpr int kMostBins = 1'000'000;
  require_option(bins >= 1 && bins <= kMostBins, "bins",
                 "must be between 1 and " + std::to_string(kMostBins) + ", got " + std::to_string(bins));
  require_option(max_bins >= 1 && max_bins <= kMostBins, "max_bins",
                 "must be between 1 and " + std::to_string(kMostBins) + ", got " + std::to_string(max_bins));
  require_option(pseudo_count >= 0.0 && std::isfinite(pseudo_count), "pseudo_count",
                 "must be finite and non-negative, got " + std::to_string(pseudo_count));
}

SharedHistogram shared_histogram(const std::vector<double>& a, const std::vector<double>& b,
                                 const KlOptions& options) {
  options.check();
  require_sample(a, "A");
  require_sample(b, "B");
  const auto [a_min, a_max] = std::minmax_element(a.begin(), a.end());
  const auto [b_min, b_max] = std::minmax_element(b.begin(), b.end());
  const double lo = std::min(*a_min, *b_min);
  const double hi = std::max(*a_max, *b_max);
  const double range = hi - lo;
  const int n_bins = range > 0.0 ? number_of_bins(a, b, range, options) : 1;

  SharedHistogram histogram;
  histogram.edges.resize(static_cast<std::size_t>(n_bins) + 1);
  for (int i = 0; i <= n_bins; ++i) histogram.edges[static_cast<std::size_t>(i)] = lo + range * i / n_bins;
  const auto bin_of = [&](double value) {
    if (range <= 0.0) return std::size_t{0};
    const auto bin = static_cast<long>(std::floor((value - lo) / range * n_bins));
    // The maximum belongs to the last bin (bins are [e_i, e_{i+1}), the last one closed).
    return static_cast<std::size_t>(std::clamp(bin, 0L, static_cast<long>(n_bins) - 1));
  };
  std::vector<double> count_a(static_cast<std::size_t>(n_bins), 0.0);
  std::vector<double> count_b(static_cast<std::size_t>(n_bins), 0.0);
  for (const double value : a) count_a[bin_of(value)] += 1.0;
  for (const double value : b) count_b[bin_of(value)] += 1.0;
  histogram.a = smoothed(count_a, static_cast<double>(a.size()), options.pseudo_count);
  histogram.b = smoothed(count_b, static_cast<double>(b.size()), options.pseudo_count);
  return histogram;
}

double kl_divergence(const std::vector<double>& p, const std::vector<double>& q) {
  require(p.size() == q.size() && !p.empty(), "KL divergence: the distributions have different lengths");
  double divergence = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    require(p[i] >= 0.0 && q[i] >= 0.0, "KL divergence: negative probability in bin " + std::to_string(i));
    if (p[i] == 0.0) continue;
    require(q[i] > 0.0,
            "KL divergence: bin " + std::to_string(i) +
                " is empty in B but not in A, so the divergence is infinite (use a pseudo-count)");
    divergence += p[i] * std::log(p[i] / q[i]);
  }
  return divergence;
}

double kl_divergence_of_samples(const std::vector<double>& a, const std::vector<double>& b,
                                const KlOptions& options) {
  const SharedHistogram histogram = shared_histogram(a, b, options);
  return kl_divergence(histogram.a, histogram.b);
}

}  // namespace hepaflow
