#include "solver/outlet_convolution.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <mutex>
#include <string>

#include "pipeline/error.h"
#include "solver/fftw_planner.h"

namespace hepaflow::solver {
namespace {

void check_arguments(const std::vector<double>& z, double dt_s, const std::vector<double>& past_flows) {
  const std::string item = "outlet convolution";
  require(!z.empty(), "", item, "the impulse response has no samples");
  require(std::isfinite(dt_s) && dt_s > 0.0, "", item, "time step must be positive");
  require(past_flows.size() + 1 == z.size(), "", item,
          "the history holds " + std::to_string(past_flows.size()) + " past flows, the impulse response " +
              std::to_string(z.size()) + " samples (it needs one fewer)");
  for (std::size_t j = 0; j < past_flows.size(); ++j) {
    require(std::isfinite(past_flows[j]), "", item, "past flow " + std::to_string(j) + " is not finite");
  }
  for (std::size_t j = 0; j < z.size(); ++j) {
    require(std::isfinite(z[j]), "", item, "impulse-response sample " + std::to_string(j) + " is not finite");
  }
}

// A history of N−1 flows all equal to q (a steady past).
std::vector<double> constant_history(const std::vector<double>& z, double q) {
  require(std::isfinite(q), "", "outlet convolution", "initial flow is not finite");
  return std::vector<double>(std::max<std::size_t>(z.size(), 1) - 1, q);
}

// The reference form: Δt·Σ_{j=1}^{N−1} z_j q_{n−j} summed afresh at every step over a ring of the
// last N−1 flows, as the reference C code does.
class NaiveConvolution final : public OutletConvolution {
 public:
  // flows_[i] = q_{n−1−i}: the history reversed.
  NaiveConvolution(std::vector<double> z, double dt_s, const std::vector<double>& past_flows)
      : z_(std::move(z)), dt_s_(dt_s), flows_(past_flows.rbegin(), past_flows.rend()) {
    update();
  }

  double history_pressure() const override { return history_; }
  double instantaneous_coefficient() const override { return dt_s_ * z_[0]; }

  void push(double q_n) override {
    if (flows_.empty()) return;
    newest_ = newest_ == 0 ? flows_.size() - 1 : newest_ - 1;
    flows_[newest_] = q_n;
    update();
  }

  std::vector<double> past_flows() const override {
    const std::size_t m = flows_.size();
    std::vector<double> past(m);
    for (std::size_t i = 0; i < m; ++i) past[i] = flows_[(newest_ + m - 1 - i) % m];
    return past;
  }

 private:
  // flows_[(newest_ + j − 1) mod (N−1)] is q_{n−j}.
  void update() {
    const std::size_t m = flows_.size();
    double sum = 0.0;
    std::size_t slot = newest_;
    for (std::size_t j = 1; j <= m; ++j) {
      sum += z_[j] * flows_[slot];
      slot = slot + 1 == m ? 0 : slot + 1;
    }
    history_ = dt_s_ * sum;
  }

  std::vector<double> z_;
  double dt_s_;
  std::vector<double> flows_;
  std::size_t newest_ = 0;
  double history_ = 0.0;
};

// Uniformly partitioned overlap-save convolution with the current block summed directly.
//
// Flows are grouped in blocks X_b of B samples. For an output in block c, the inputs of an earlier
// block b = c − d (d ≥ 1) enter through the kernel segment g_d = z[(d−1)B .. (d+1)B − 1] (z_0 is the
// instantaneous term and left out): the last B samples of the circular convolution of [X_b, 0] with
// g_d (length 2B) are exactly that block's contribution, since no index wraps around there. So at
// each block boundary IFFT(Σ_{d=1}^{P} U_{c−d}·G_d), U_b = FFT([X_b, 0]), G_d = FFT(g_d), gives all
// of the history except the current block's own samples, which are added directly.
class PartitionedConvolution final : public OutletConvolution {
 public:
  PartitionedConvolution(std::vector<double> z, double dt_s, std::vector<double> past_flows, int block_size)
      : n_(z.size()),
        b_(static_cast<std::size_t>(block_size)),
        n_bins_(b_ + 1),
        n_parts_((n_ - 1) / b_ + 1),
        dt_s_(dt_s),
        z0_(z[0]),
        direct_kernel_(b_, 0.0),
        block_(b_, 0.0),
        past_(b_, 0.0),
        kernel_re_(n_parts_ * n_bins_),
        kernel_im_(n_parts_ * n_bins_),
        fdl_re_(n_parts_ * n_bins_),
        fdl_im_(n_parts_ * n_bins_),
        acc_re_(n_bins_),
        acc_im_(n_bins_),
        time_(2 * b_),
        spectrum_(n_bins_),
        recent_(std::move(past_flows)) {
    for (std::size_t j = 1; j < std::min(b_, n_); ++j) direct_kernel_[j] = z[j];
    {
      std::lock_guard<std::mutex> lock(fftw_planner_mutex());
      const int n_fft = static_cast<int>(2 * b_);
      auto* spectrum = reinterpret_cast<fftw_complex*>(spectrum_.data());
      forward_ = fftw_plan_dft_r2c_1d(n_fft, time_.data(), spectrum, FFTW_ESTIMATE);
      backward_ = fftw_plan_dft_c2r_1d(n_fft, spectrum, time_.data(), FFTW_ESTIMATE);
    }
    for (std::size_t d = 1; d <= n_parts_; ++d) {
      for (std::size_t l = 0; l < 2 * b_; ++l) {
        const std::size_t lag = (d - 1) * b_ + l;
        time_[l] = lag >= 1 && lag < n_ ? z[lag] : 0.0;
      }
      fftw_execute(forward_);
      split(kernel_re_.data() + (d - 1) * n_bins_, kernel_im_.data() + (d - 1) * n_bins_);
    }
    // Past block c − d (d = 1..P, ring slot d − 1) holds q_{n−dB}, …, q_{n−dB+B−1}. Its samples older
    // than the history meet only kernel lags ≥ N, which are zero; they repeat the oldest flow, so that a
    // constant history gives every block the same transform.
    const auto m = static_cast<std::ptrdiff_t>(recent_.size());
    for (std::size_t d = 1; d <= n_parts_; ++d) {
      for (std::size_t i = 0; i < b_; ++i) {
        const std::ptrdiff_t idx = m - static_cast<std::ptrdiff_t>(d * b_ - i);
        time_[i] = m == 0 ? 0.0 : recent_[static_cast<std::size_t>(std::max<std::ptrdiff_t>(idx, 0))];
      }
      std::fill(time_.begin() + static_cast<std::ptrdiff_t>(b_), time_.end(), 0.0);
      fftw_execute(forward_);
      split(fdl_re_.data() + (d - 1) * n_bins_, fdl_im_.data() + (d - 1) * n_bins_);
    }
    start_block();
  }

  ~PartitionedConvolution() override {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    fftw_destroy_plan(forward_);
    fftw_destroy_plan(backward_);
  }
  PartitionedConvolution(const PartitionedConvolution&) = delete;
  PartitionedConvolution& operator=(const PartitionedConvolution&) = delete;

  double history_pressure() const override { return history_; }
  double instantaneous_coefficient() const override { return dt_s_ * z0_; }

  void push(double q_n) override {
    if (!recent_.empty()) {
      recent_[oldest_] = q_n;
      oldest_ = oldest_ + 1 == recent_.size() ? 0 : oldest_ + 1;
    }
    block_[filled_++] = q_n;
    if (filled_ == b_) {
      finish_block();
      start_block();
      return;
    }
    // Σ_{j=1}^{m} z_j x_{cB+m−j}: four partial sums break the chain of dependent additions.
    const std::size_t m = filled_;
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    std::size_t j = 1;
    for (; j + 3 <= m; j += 4) {
      s0 += direct_kernel_[j] * block_[m - j];
      s1 += direct_kernel_[j + 1] * block_[m - j - 1];
      s2 += direct_kernel_[j + 2] * block_[m - j - 2];
      s3 += direct_kernel_[j + 3] * block_[m - j - 3];
    }
    for (; j <= m; ++j) s0 += direct_kernel_[j] * block_[m - j];
    history_ = dt_s_ * (past_[m] + ((s0 + s1) + (s2 + s3)));
  }

  std::vector<double> past_flows() const override {
    std::vector<double> past(recent_.size());
    for (std::size_t i = 0; i < past.size(); ++i) past[i] = recent_[(oldest_ + i) % recent_.size()];
    return past;
  }

 private:
  void split(double* re, double* im) const {
    for (std::size_t k = 0; k < n_bins_; ++k) {
      re[k] = spectrum_[k].real();
      im[k] = spectrum_[k].imag();
    }
  }

  // The completed block becomes U_c, the newest entry of the frequency-domain delay line.
  void finish_block() {
    std::copy(block_.begin(), block_.end(), time_.begin());
    std::fill(time_.begin() + static_cast<std::ptrdiff_t>(b_), time_.end(), 0.0);
    fftw_execute(forward_);
    newest_ = newest_ == 0 ? n_parts_ - 1 : newest_ - 1;
    split(fdl_re_.data() + newest_ * n_bins_, fdl_im_.data() + newest_ * n_bins_);
    filled_ = 0;
  }

  // past_[m] = contribution of all completed blocks to step cB + m of the block now starting.
  void start_block() {
    std::fill(acc_re_.begin(), acc_re_.end(), 0.0);
    std::fill(acc_im_.begin(), acc_im_.end(), 0.0);
    std::size_t slot = newest_;  // holds U_{c−1}, paired with G_1
    double* acc_re = acc_re_.data();
    double* acc_im = acc_im_.data();
    for (std::size_t d = 0; d < n_parts_; ++d) {
      const double* u_re = fdl_re_.data() + slot * n_bins_;
      const double* u_im = fdl_im_.data() + slot * n_bins_;
      const double* g_re = kernel_re_.data() + d * n_bins_;
      const double* g_im = kernel_im_.data() + d * n_bins_;
      for (std::size_t k = 0; k < n_bins_; ++k) {
        acc_re[k] += u_re[k] * g_re[k] - u_im[k] * g_im[k];
        acc_im[k] += u_re[k] * g_im[k] + u_im[k] * g_re[k];
      }
      slot = slot + 1 == n_parts_ ? 0 : slot + 1;
    }
    for (std::size_t k = 0; k < n_bins_; ++k) spectrum_[k] = {acc_re[k], acc_im[k]};
    fftw_execute(backward_);
    // FFTW's inverse is unnormalised: divide by the transform length 2B.
    const double scale = 1.0 / static_cast<double>(2 * b_);
    for (std::size_t m = 0; m < b_; ++m) past_[m] = time_[b_ + m] * scale;
    history_ = dt_s_ * past_[0];
  }

  std::size_t n_;        // impulse-response length N
  std::size_t b_;        // block size B
  std::size_t n_bins_;   // B + 1 bins of a real FFT of 2B
  std::size_t n_parts_;  // P kernel segments
  double dt_s_;
  double z0_;
  std::vector<double> direct_kernel_;          // z_j for j < B (z_0 left out)
  std::vector<double> block_;                  // flows of the current block
  std::size_t filled_ = 0;                     // how many of them are known
  std::vector<double> past_;                   // contribution of completed blocks to the current block
  std::vector<double> kernel_re_, kernel_im_;  // G_d, d = 1..P, split into real and imaginary parts
  std::vector<double> fdl_re_, fdl_im_;        // ring of U_b for the last P blocks
  std::size_t newest_ = 0;                     // ring slot of the newest U
  std::vector<double> acc_re_, acc_im_;
  std::vector<double> time_;
  std::vector<std::complex<double>> spectrum_;
  fftw_plan forward_ = nullptr;
  fftw_plan backward_ = nullptr;
  double history_ = 0.0;
  // The last N−1 flows in time order from recent_[oldest_] (a ring): only for past_flows(), since the
  // delay line keeps them as transforms of blocks.
  std::vector<double> recent_;
  std::size_t oldest_ = 0;
};

int default_block_size(std::size_t n) {
  // Per step the direct part costs about B/2 multiply-adds and the delay line about 4N/B
  // (complex, vectorised); B ≈ sqrt(8N) balances them (bench/bench_convolution.cpp).
  int b = 16;
  while (static_cast<double>(b) * b < 8.0 * static_cast<double>(n) && b < (1 << 14)) b *= 2;
  return b;
}

// What FFTW allocates for the forward and the inverse plan of one fast convolution: measured with
// mallinfo2 at 3.7 kB (FFTs of 32) to 13 kB (32768, the largest block's), FFTW_ESTIMATE, FFTW 3.3.
constexpr double kFftwPlanPairBytes = 16e3;

}  // namespace

double convolution_memory_bytes(std::size_t n_samples, bool naive) {
  const auto n = static_cast<double>(n_samples);
  if (naive) return 8.0 * (2.0 * n - 1.0);  // the impulse response and the ring of past flows
  const std::size_t b = static_cast<std::size_t>(default_block_size(n_samples));
  const auto n_bins = static_cast<double>(b + 1);
  const auto n_parts = static_cast<double>((n_samples - 1) / b + 1);
  const auto block = static_cast<double>(b);
  // PartitionedConvolution: direct kernel, block and past (B each); kernel and delay-line spectra
  // (real and imaginary, P partitions of B + 1 bins each); accumulator and spectrum (2 (B + 1));
  // the FFT buffer (2B); the history of N − 1 flows.
  const double doubles = 3.0 * block + 4.0 * n_parts * n_bins + 4.0 * n_bins + 2.0 * block + (n - 1.0);
  return 8.0 * doubles + kFftwPlanPairBytes;
}

std::unique_ptr<OutletConvolution> make_naive_convolution(std::vector<double> z, double dt_s,
                                                          std::vector<double> past_flows) {
  check_arguments(z, dt_s, past_flows);
  return std::make_unique<NaiveConvolution>(std::move(z), dt_s, past_flows);
}

std::unique_ptr<OutletConvolution> make_fast_convolution(std::vector<double> z, double dt_s,
                                                         std::vector<double> past_flows, int block_size) {
  check_arguments(z, dt_s, past_flows);
  if (block_size == 0) block_size = default_block_size(z.size());
  require(block_size >= 2 && (block_size & (block_size - 1)) == 0, "", "outlet convolution",
          "block size must be a power of two >= 2, got " + std::to_string(block_size));
  return std::make_unique<PartitionedConvolution>(std::move(z), dt_s, std::move(past_flows), block_size);
}

std::unique_ptr<OutletConvolution> make_naive_convolution(std::vector<double> z, double dt_s,
                                                          double q_initial) {
  std::vector<double> past = constant_history(z, q_initial);
  return make_naive_convolution(std::move(z), dt_s, std::move(past));
}

std::unique_ptr<OutletConvolution> make_fast_convolution(std::vector<double> z, double dt_s, double q_initial,
                                                         int block_size) {
  std::vector<double> past = constant_history(z, q_initial);
  return make_fast_convolution(std::move(z), dt_s, std::move(past), block_size);
}

std::unique_ptr<OutletConvolution> make_fast_convolution(std::vector<double> z, double dt_s,
                                                         double q_initial) {
  return make_fast_convolution(std::move(z), dt_s, q_initial, 0);
}

}  // namespace hepaflow::solver
