#include "solver/structured_tree.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <numbers>
#include <string>

#include "pipeline/error.h"
#include "solver/bessel.h"
#include "solver/fftw_planner.h"

namespace hepaflow::solver {
namespace {

using Complex = std::complex<double>;

// The radius of a segment after i α-steps and j β-steps is computed as r·α^i·β^j here and as a
// running product in the plain recursion; the two differ by rounding, so a radius within this
// relative distance of r_min counts as equal to it and both forms cut the tree at the same place.
constexpr double kRadiusTolerance = 1e-12;

// Memoised evaluation is exact only if the table of (α-steps, β-steps) pairs fits comfortably.
constexpr long kMaxDistinctSegments = 1'000'000;

bool ends_tree(const StructuredTreeParameters& p, double r_cm) {
  return r_cm <= p.r_min_cm * (1.0 + kRadiusTolerance);
}

double stiffness_eh_over_r0(const StructuredTreeParameters& p, double r_cm) {
  return p.ks1_g_per_cm_s2 * std::exp(p.ks2_per_cm * r_cm) + p.ks3_g_per_cm_s2;
}

// Number of steps by the factor `ratio` from the root until a segment ends the tree.
int steps_to_end(const StructuredTreeParameters& p, double ratio) {
  int steps = 0;
  while (!ends_tree(p, p.root_radius_cm * std::pow(ratio, steps))) ++steps;
  return steps;
}

Complex parallel(Complex a, Complex b) { return complex_divide(a * b, a + b); }

// One distinct segment of the tree with what does not depend on frequency.
struct Segment {
  double r_cm;
  double length_cm;
  double compliance;   // C = 3 A0 r0 / (2 Eh), cm^4·s²/g
  double wave_speed;   // c0 = sqrt(A0/(ρC)), the inviscid wave speed, cm/s
  double resistance;   // 8 μ L / (π r^4), the ω = 0 limit
  int daughter_alpha;  // index of the α-daughter's segment, −1 if this segment ends the tree
  int daughter_beta;   // index of the β-daughter's segment
};

Segment make_segment(const StructuredTreeParameters& p, double r_cm) {
  Segment s{};
  s.r_cm = r_cm;
  s.length_cm = p.lrr * r_cm;
  const double area_cm2 = std::numbers::pi * r_cm * r_cm;
  s.compliance = 1.5 * area_cm2 / stiffness_eh_over_r0(p, r_cm);
  s.wave_speed = std::sqrt(area_cm2 / (p.density_g_per_cm3 * s.compliance));
  s.resistance = 8.0 * p.viscosity_g_per_cm_s * s.length_cm / (std::numbers::pi * std::pow(r_cm, 4));
  s.daughter_alpha = s.daughter_beta = -1;
  return s;
}

// What the transmission-line formula of one segment needs at one frequency: c = c0·sqrt(1 − F_J),
// g = c·C and t = tan(ωL/c).
struct SegmentWave {
  Complex g;
  Complex t;
  double attenuation;  // |Im(ωL/c)|: a wave crossing the segment is damped by exp(−attenuation)
};

SegmentWave segment_wave(const Segment& s, double omega_rad_per_s, double sqrt_omega_over_nu) {
  const Complex c = s.wave_speed * complex_sqrt(womersley_one_minus_fj(s.r_cm * sqrt_omega_over_nu));
  const Complex x = complex_divide(omega_rad_per_s * s.length_cm, c);
  return {c * s.compliance, std::tan(x), std::abs(x.imag())};
}

// Z_in = (i g^{-1} t + Z_L) / (1 + i g Z_L t): the formula of segment_input_impedance divided by
// cos(ωL/c), which keeps it finite when Im(ωL/c) is large.
Complex segment_impedance(const SegmentWave& w, Complex z_load) {
  const Complex i(0.0, 1.0);
  return complex_divide(i * complex_divide(w.t, w.g) + z_load, 1.0 + i * w.g * z_load * w.t);
}

// A wave that travels from the root down to a segment and back is damped by exp(−2 Σ attenuation) over
// the segments on its way. Beyond a total of 18 that is below 2.3e-16, under the rounding of the root's
// impedance, so the load of such a segment cannot change Z at the root: the segment is evaluated as if
// matched (Z_in = Z_L = its characteristic impedance) and its subtree is skipped at that frequency.
// At high frequencies this leaves only the top few levels of the tree to evaluate.
constexpr double kOpaqueAttenuation = 18.0;

// The characteristic impedance ±1/g: the load for which Z_in = Z_L, with the sign of the limit of
// Z_in as Im(ωL/c) grows (t → i·sign Im(ωL/c) gives Z_in → −sign(Im(ωL/c))/g).
Complex matched_impedance(const SegmentWave& w) {
  const Complex z = complex_divide(1.0, w.g);
  return w.t.imag() > 0.0 ? -z : z;
}

// The tree's impedance, memoised on (α-steps, β-steps): all segments reached by the same numbers of
// steps have the same radius, hence the same subtree. The distinct segments are listed once, daughters
// before parents, so that each frequency is two passes over that list (attenuations down, impedances
// up).
class MemoisedTree {
 public:
  explicit MemoisedTree(const StructuredTreeParameters& p)
      : p_(p), n_beta_(steps_to_end(p, p.beta) + 1), impedance_(0) {
    const int n_alpha = steps_to_end(p, p.alpha) + 1;
    index_.assign(static_cast<std::size_t>(n_alpha) * static_cast<std::size_t>(n_beta_), -1);
    add(0, 0);
    impedance_.resize(segments_.size());
    waves_.resize(segments_.size());
    attenuation_above_.resize(segments_.size());
  }

  Complex root_impedance(double omega_rad_per_s) {
    if (omega_rad_per_s == 0.0) {
      for (std::size_t idx = 0; idx < segments_.size(); ++idx) {
        const Segment& s = segments_[idx];
        impedance_[idx] = s.resistance + (s.daughter_alpha < 0 ? Complex(0.0)
                                                               : parallel(impedance_[s.daughter_alpha],
                                                                          impedance_[s.daughter_beta]));
      }
      return impedance_.back();
    }
    const double sqrt_omega_over_nu =
        std::sqrt(omega_rad_per_s * p_.density_g_per_cm3 / p_.viscosity_g_per_cm_s);
    // Top-down (the list reversed puts every parent before its daughters): the least attenuation from
    // the root to each segment over the paths of the memoised tree, and each segment's wave.
    std::fill(attenuation_above_.begin(), attenuation_above_.end(), std::numeric_limits<double>::infinity());
    attenuation_above_.back() = 0.0;
    for (std::size_t idx = segments_.size(); idx-- > 0;) {
      if (attenuation_above_[idx] >= kOpaqueAttenuation) continue;  // no parent needs it
      const Segment& s = segments_[idx];
      waves_[idx] = segment_wave(s, omega_rad_per_s, sqrt_omega_over_nu);
      const double below = attenuation_above_[idx] + waves_[idx].attenuation;
      if (s.daughter_alpha < 0) continue;
      for (int daughter : {s.daughter_alpha, s.daughter_beta}) {
        double& above = attenuation_above_[static_cast<std::size_t>(daughter)];
        above = std::min(above, below);
      }
    }
    // Bottom-up over the segments evaluated above.
    for (std::size_t idx = 0; idx < segments_.size(); ++idx) {
      if (attenuation_above_[idx] >= kOpaqueAttenuation) continue;
      const Segment& s = segments_[idx];
      const SegmentWave& w = waves_[idx];
      Complex z_load = 0.0;
      if (attenuation_above_[idx] + w.attenuation >= kOpaqueAttenuation) {
        z_load = matched_impedance(w);
      } else if (s.daughter_alpha >= 0) {
        z_load = parallel(impedance_[s.daughter_alpha], impedance_[s.daughter_beta]);
      }
      impedance_[idx] = segment_impedance(w, z_load);
    }
    return impedance_.back();  // the root is listed last
  }

 private:
  // Post-order: a segment is appended after its daughters. A segment above r_min has two daughters,
  // whose step counts stay inside the table because steps_to_end bounds both.
  int add(int alpha_steps, int beta_steps) {
    int& slot =
        index_[static_cast<std::size_t>(alpha_steps) * static_cast<std::size_t>(n_beta_) + beta_steps];
    if (slot >= 0) return slot;
    const double r_cm = p_.root_radius_cm * std::pow(p_.alpha, alpha_steps) * std::pow(p_.beta, beta_steps);
    Segment s = make_segment(p_, r_cm);
    if (!ends_tree(p_, r_cm)) {
      s.daughter_alpha = add(alpha_steps + 1, beta_steps);
      s.daughter_beta = add(alpha_steps, beta_steps + 1);
    }
    segments_.push_back(s);
    slot = static_cast<int>(segments_.size()) - 1;
    return slot;
  }

  const StructuredTreeParameters& p_;
  int n_beta_;
  std::vector<int> index_;  // (α-steps, β-steps) -> segment index, −1 if not reached yet
  std::vector<Segment> segments_;
  std::vector<Complex> impedance_;
  std::vector<SegmentWave> waves_;         // per segment at the current frequency
  std::vector<double> attenuation_above_;  // least Σ attenuation from the root down to the segment
};

Complex plain_impedance(const StructuredTreeParameters& p, double r_cm, double omega_rad_per_s) {
  const Complex z_load = ends_tree(p, r_cm) ? Complex(0.0)
                                            : parallel(plain_impedance(p, p.alpha * r_cm, omega_rad_per_s),
                                                       plain_impedance(p, p.beta * r_cm, omega_rad_per_s));
  return segment_input_impedance(p, r_cm, p.lrr * r_cm, omega_rad_per_s, z_load);
}

// Evaluates `at_nonnegative` for ω ≥ 0 and uses Z(−ω) = conj Z(ω) (a real impulse response).
std::vector<Complex> over_frequencies(const std::vector<double>& omega_rad_per_s,
                                      const std::function<Complex(double)>& at_nonnegative) {
  std::vector<Complex> z;
  z.reserve(omega_rad_per_s.size());
  for (std::size_t k = 0; k < omega_rad_per_s.size(); ++k) {
    const double omega = omega_rad_per_s[k];
    require(std::isfinite(omega), "", "frequency " + std::to_string(k), "angular frequency is not finite");
    z.push_back(omega >= 0.0 ? at_nonnegative(omega) : std::conj(at_nonnegative(-omega)));
  }
  return z;
}

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

}  // namespace

void StructuredTreeParameters::check() const {
  const std::string item = "structured tree";
  auto positive = [&](double value, const char* name, const char* unit) {
    require(std::isfinite(value) && value > 0.0, "", item,
            std::string(name) + " must be positive and finite, got " + number(value) + " " + unit);
  };
  positive(root_radius_cm, "root radius", "cm");
  positive(lrr, "lrr (length/radius)", "");
  positive(r_min_cm, "r_min", "cm");
  positive(density_g_per_cm3, "rho (density)", "g/cm^3");
  positive(viscosity_g_per_cm_s, "mu (viscosity)", "g/(cm*s)");
  positive(period_s, "period", "s");
  require(std::isfinite(alpha) && alpha > 0.0 && alpha < 1.0, "", item,
          "alpha must lie in (0, 1) so that the tree ends, got " + number(alpha));
  require(std::isfinite(beta) && beta > 0.0 && beta < 1.0, "", item,
          "beta must lie in (0, 1) so that the tree ends, got " + number(beta));
  require(std::isfinite(ks1_g_per_cm_s2) && std::isfinite(ks2_per_cm) && std::isfinite(ks3_g_per_cm_s2), "",
          item, "ks1, ks2, ks3 must be finite");
  // Eh/r0 is monotone in r0, so it is positive on (0, root radius] if it is at both ends.
  // exp(ks2 r0) overflows for large ks2 (1e6 /cm at r0 = 1 mm): the impedance would be NaN.
  require(std::isfinite(stiffness_eh_over_r0(*this, root_radius_cm)), "", item,
          "Eh/r0 = ks1*exp(ks2*r0) + ks3 overflows at the root radius (ks2 = " + number(ks2_per_cm) +
              " 1/cm, r0 = " + number(root_radius_cm) + " cm); ks2 is in 1/cm");
  require(ks1_g_per_cm_s2 + ks3_g_per_cm_s2 > 0.0 && stiffness_eh_over_r0(*this, root_radius_cm) > 0.0, "",
          item,
          "Eh/r0 = ks1*exp(ks2*r0) + ks3 must be positive for all radii up to the root (got " +
              number(ks1_g_per_cm_s2 + ks3_g_per_cm_s2) + " at r0 = 0 and " +
              number(stiffness_eh_over_r0(*this, root_radius_cm)) + " g/(cm*s^2) at the root)");
  const double n_alpha = std::floor(std::log(r_min_cm / root_radius_cm) / std::log(alpha)) + 2.0;
  const double n_beta = std::floor(std::log(r_min_cm / root_radius_cm) / std::log(beta)) + 2.0;
  require(n_alpha * n_beta <= static_cast<double>(kMaxDistinctSegments), "", item,
          "the tree has too many distinct segment sizes (about " + number(n_alpha * n_beta) +
              "); raise r_min or lower alpha, beta");
}

Complex womersley_one_minus_fj(double womersley_number) {
  const Complex w0 = std::polar(womersley_number, 0.75 * std::numbers::pi);  // i^{3/2}·w
  if (womersley_number <= 6.0) {                                             // |w0| = w
    // 1 − F_J = (J0 − 2 J1/w0) / J0, with J0 − 2 J1/w0 = Σ_{k≥1} u^k k / ((k!)² (k+1)), u = −w0²/4:
    // summing that series directly avoids the cancellation in 1 − F_J at small w.
    const Complex u = -0.25 * w0 * w0;
    Complex power = 1.0;  // u^k / (k!)²
    Complex j0 = 1.0;
    Complex difference = 0.0;
    for (int k = 1; k < 100; ++k) {
      power *= u / (static_cast<double>(k) * k);
      j0 += power;
      const Complex term = power * (static_cast<double>(k) / (k + 1));
      difference += term;
      if (std::norm(power) < 1e-34 * std::norm(j0) && std::norm(term) < 1e-34 * std::norm(difference)) break;
    }
    return complex_divide(difference, j0);
  }
  return 1.0 - 2.0 * bessel_j1_over_j0(w0) / w0;
}

Complex segment_input_impedance(const StructuredTreeParameters& p, double r_cm, double length_cm,
                                double omega_rad_per_s, Complex z_load) {
  if (omega_rad_per_s == 0.0) {
    // As ω → 0: 1 − F_J → i ω r²/(8ν), so c² → i ω A0 r²/(8 μ C) and ωL/c → 0 like sqrt(ω);
    // i g^{-1} sin(ωL/c) → i ω L/(c² C) = 8 μ L/(π r^4) and i g Z_L sin(ωL/c) → i ω C L Z_L → 0.
    return 8.0 * p.viscosity_g_per_cm_s * length_cm / (std::numbers::pi * std::pow(r_cm, 4)) + z_load;
  }
  const double nu = p.viscosity_g_per_cm_s / p.density_g_per_cm3;
  const double area_cm2 = std::numbers::pi * r_cm * r_cm;
  const double compliance = 1.5 * area_cm2 / stiffness_eh_over_r0(p, r_cm);  // C = 3 A0 r0/(2 Eh)
  const Complex one_minus_fj = womersley_one_minus_fj(r_cm * std::sqrt(omega_rad_per_s / nu));
  const Complex c = std::sqrt(area_cm2 * one_minus_fj / (p.density_g_per_cm3 * compliance));
  const Complex g = c * compliance;
  // Dividing numerator and denominator by cos(ωL/c) keeps the formula finite when Im(ωL/c) is large.
  const Complex t = std::tan(omega_rad_per_s * length_cm / c);
  const Complex i(0.0, 1.0);
  return (i * t / g + z_load) / (1.0 + i * g * z_load * t);
}

std::vector<Complex> structured_tree_impedance(const StructuredTreeParameters& p,
                                               const std::vector<double>& omega_rad_per_s) {
  p.check();
  MemoisedTree tree(p);
  return over_frequencies(omega_rad_per_s, [&](double omega) { return tree.root_impedance(omega); });
}

double impulse_response_setup_bytes(const StructuredTreeParameters& p, int n_samples) {
  p.check();
  const auto n = static_cast<double>(n_samples);
  // FFTW_ESTIMATE's plan of an inverse real FFT of N, measured with mallinfo2 (FFTW 3.3): 1.1
  // doubles per sample at powers of two, 2.4 at large primes, 5.1 at N = 7816 = 8·977; 6 bounds these.
  constexpr double kPlanDoublesPerSample = 6.0;
  const double spectra = 2.0 * (n / 2.0 + 1.0) * sizeof(Complex);  // z_k and its copy
  // The memo's table and, per distinct segment at most one per table entry, its segment, impedance,
  // wave and attenuation.
  const double table = static_cast<double>(steps_to_end(p, p.alpha) + 1) * (steps_to_end(p, p.beta) + 1);
  const double memo = table * static_cast<double>(sizeof(int) + sizeof(Segment) + sizeof(Complex) +
                                                  sizeof(SegmentWave) + sizeof(double));
  return spectra + 8.0 * kPlanDoublesPerSample * n + memo;
}

std::vector<Complex> structured_tree_impedance_plain(const StructuredTreeParameters& p,
                                                     const std::vector<double>& omega_rad_per_s) {
  p.check();
  return over_frequencies(omega_rad_per_s,
                          [&](double omega) { return plain_impedance(p, p.root_radius_cm, omega); });
}

StructuredTreeSize structured_tree_size(const StructuredTreeParameters& p) {
  p.check();
  StructuredTreeSize size;
  size.max_alpha_steps = steps_to_end(p, p.alpha);
  size.max_beta_steps = steps_to_end(p, p.beta);
  const int n_beta = size.max_beta_steps + 1;
  std::vector<double> count(static_cast<std::size_t>(size.max_alpha_steps + 1) * n_beta, -1.0);
  std::function<double(int, int)> segments = [&](int i, int j) {
    double& memo = count[static_cast<std::size_t>(i) * n_beta + j];
    if (memo >= 0.0) return memo;
    ++size.n_distinct;
    const double r_cm = p.root_radius_cm * std::pow(p.alpha, i) * std::pow(p.beta, j);
    memo = ends_tree(p, r_cm) ? 1.0 : 1.0 + segments(i + 1, j) + segments(i, j + 1);
    return memo;
  };
  size.n_segments = segments(0, 0);
  return size;
}

std::vector<double> impulse_response_from_spectrum(const std::vector<Complex>& z_k, double period_s,
                                                   int n_samples) {
  require(n_samples >= 1, "", "impulse response",
          "needs at least one sample, got " + std::to_string(n_samples));
  require(std::isfinite(period_s) && period_s > 0.0, "", "impulse response", "period must be positive");
  const std::size_t n_bins = static_cast<std::size_t>(n_samples) / 2 + 1;
  require(z_k.size() == n_bins, "", "impulse response",
          "needs Z at k = 0.." + std::to_string(n_bins - 1) + " (" + std::to_string(n_bins) +
              " values), got " + std::to_string(z_k.size()));
  std::vector<Complex> spectrum(z_k);
  for (std::size_t k = 0; k < n_bins; ++k) {
    require(std::isfinite(spectrum[k].real()) && std::isfinite(spectrum[k].imag()), "", "impulse response",
            "impedance at k = " + std::to_string(k) + " is not finite");
  }
  // A real signal has a real mean, and for even N the bins +N/2 and −N/2 coincide: their sum
  // Z e^{iπj} + conj(Z) e^{−iπj}, each with weight 1/2, is Re Z·(−1)^j.
  spectrum[0] = spectrum[0].real();
  if (n_samples % 2 == 0) spectrum[n_bins - 1] = spectrum[n_bins - 1].real();
  std::vector<double> z(static_cast<std::size_t>(n_samples));
  {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    fftw_plan plan = fftw_plan_dft_c2r_1d(n_samples, reinterpret_cast<fftw_complex*>(spectrum.data()),
                                          z.data(), FFTW_ESTIMATE);
    fftw_execute(plan);
    fftw_destroy_plan(plan);
  }
  // FFTW's backward transform is Σ_k X_k e^{+2πijk/N} without normalisation; z_j carries 1/T.
  for (double& value : z) value /= period_s;
  return z;
}

namespace {

// The harmonics at which Z is evaluated: all up to exact_harmonics, then spaced by k/exact_harmonics,
// always including the last bin.
std::vector<int> evaluated_harmonics(int n_bins, int exact_harmonics) {
  std::vector<int> harmonics;
  int k = 0;
  while (k < n_bins) {
    harmonics.push_back(k);
    const int step = exact_harmonics > 0 ? std::max(1, k / exact_harmonics) : 1;
    k += step;
  }
  if (harmonics.back() != n_bins - 1) harmonics.push_back(n_bins - 1);
  return harmonics;
}

}  // namespace

std::vector<double> structured_tree_impulse_response(const StructuredTreeParameters& p, int n_samples,
                                                     int exact_harmonics) {
  require(n_samples >= 1, "", "impulse response",
          "needs at least one sample, got " + std::to_string(n_samples));
  const int n_bins = n_samples / 2 + 1;
  const std::vector<int> harmonics = evaluated_harmonics(n_bins, exact_harmonics);
  std::vector<double> omega(harmonics.size());
  for (std::size_t i = 0; i < harmonics.size(); ++i)
    omega[i] = 2.0 * std::numbers::pi * harmonics[i] / p.period_s;
  const std::vector<Complex> z_evaluated = structured_tree_impedance(p, omega);
  std::vector<Complex> z_k(static_cast<std::size_t>(n_bins));
  for (std::size_t i = 0; i + 1 < harmonics.size(); ++i) {
    const int k0 = harmonics[i], k1 = harmonics[i + 1];
    for (int k = k0; k < k1; ++k) {
      const double w = static_cast<double>(k - k0) / (k1 - k0);
      z_k[static_cast<std::size_t>(k)] = (1.0 - w) * z_evaluated[i] + w * z_evaluated[i + 1];
    }
  }
  z_k.back() = z_evaluated.back();
  return impulse_response_from_spectrum(z_k, p.period_s, n_samples);
}

}  // namespace hepaflow::solver
