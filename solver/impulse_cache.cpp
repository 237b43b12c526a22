#include "solver/impulse_cache.h"

#include <sstream>
#include <utility>

namespace hepaflow::solver {
namespace {

// Every number the response is computed from, exactly (hexadecimal floating point): the tree's own
// parameters and what it hangs from (root radius, blood, period), then the grid in time. A field added
// to StructuredTreeParameters must be added here too, or runs would share responses they must not.
static_assert(sizeof(StructuredTreeParameters) == 11 * sizeof(double),
              "StructuredTreeParameters changed: add the new field to response_key");
std::string response_key(const StructuredTreeParameters& t, int n_steps_per_period, int impedance_harmonics) {
  std::ostringstream key;
  key << std::hexfloat;
  for (double value : {t.alpha, t.beta, t.lrr, t.r_min_cm, t.ks1_g_per_cm_s2, t.ks2_per_cm, t.ks3_g_per_cm_s2,
                       t.root_radius_cm, t.density_g_per_cm3, t.viscosity_g_per_cm_s, t.period_s})
    key << value << ' ';
  key << n_steps_per_period << ' ' << impedance_harmonics;
  return key.str();
}

}  // namespace

std::shared_ptr<const std::vector<double>> ImpulseResponseCache::response(
    const StructuredTreeParameters& tree, int n_steps_per_period, int impedance_harmonics) {
  const std::string key = response_key(tree, n_steps_per_period, impedance_harmonics);
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto found = responses_.find(key);
    if (found != responses_.end()) {
      ++hits_;
      return found->second;
    }
  }
  // Computed outside the lock: outlets are built on several threads at once.
  auto computed = std::make_shared<const std::vector<double>>(
      structured_tree_impulse_response(tree, n_steps_per_period, impedance_harmonics));
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto [where, inserted] = responses_.emplace(key, computed);
  if (!inserted) return where->second;  // another thread was first: the same values
  order_.push_back(key);
  while (order_.size() > capacity_) {
    responses_.erase(order_.front());
    order_.pop_front();
  }
  return computed;
}

std::size_t ImpulseResponseCache::hits() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return hits_;
}

std::size_t ImpulseResponseCache::size() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return responses_.size();
}

}  // namespace hepaflow::solver
