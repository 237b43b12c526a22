#include "solver/parameters.h"

#include <cmath>

#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/options.h"
#include "pipeline/progress.h"

namespace hepaflow::solver {
namespace {

bool positive(double value) { return std::isfinite(value) && value > 0.0; }

// "[vessels.<id>]" / "[terminals.<id>]": each sub-table starts from `defaults` and overrides keys.
template <class P>
std::map<int, P> read_overrides(const toml::table& root, const std::string& key, const P& defaults,
                                const std::filesystem::path& file) {
  std::map<int, P> overrides;
  const toml::table& section = toml_section(root, key, file);
  for (const auto& [id_text, value] : section) {
    std::string item = key;
    item += '.';
    item += id_text;
    int id = -1;
    try {
      std::size_t used = 0;
      id = std::stoi(id_text, &used);
      if (used != id_text.size()) id = -1;
    } catch (const std::exception&) {
      id = -1;
    }
    require(id >= 0, file, item, "the key must be a vessel id (a non-negative integer)");
    require(value.is_table(), file, item, "must be a table");
    P entry = defaults;
    read_options(value.as_table(), entry, file, item, file.parent_path());
    overrides.emplace(id, entry);
  }
  return overrides;
}

// Bounds far beyond any vessel's (an order of magnitude or more past the literature's extremes): a
// value outside them is another unit or a corrupt number, which the solver carried to an overflow far
// from its key (a density or a p0 of 1e300 ended in a NaN steady pressure or a junction's Newton
// failing, naming the network, not the parameter).
void require_within(double value, double lo, double hi, const std::filesystem::path& file,
                    const std::string& key, const std::string& unit) {
  require(std::isfinite(value) && value >= lo && value <= hi, file, key,
          "must lie within [" + format_number(lo) + ", " + format_number(hi) + "] " + unit + ", got " +
              format_number(value) + " (another unit, or a corrupt number?)");
}

constexpr double kMostPressureMmHg = 500.0;  // reference, venous and tree pressures, in magnitude
// k1, k3, ks1, ks3 (Eh/r0), g/(cm s^2): arteries ~1e7; svOneDSolver's test cases make a wall nearly
// rigid with k1 = 1e15.
constexpr double kMostStiffness = 1e18;
constexpr double kMostStiffnessExponent = 1e3;  // |k2|, |ks2|, 1/cm; the literature's -22 .. -35
constexpr double kMostResistance = 1e12;        // dyn s/cm^5; a small organ's bed ~1e5
constexpr double kMostCompliance = 1.0;         // cm^5/dyn; a whole arterial tree ~1e-3

}  // namespace

void BloodParameters::check(const std::filesystem::path& file) const {
  require(positive(density_g_per_cm3), file, "blood.density_g_per_cm3", "must be positive");
  require(positive(viscosity_g_per_cm_s), file, "blood.viscosity_g_per_cm_s", "must be positive");
  require_within(density_g_per_cm3, 0.5, 2.0, file, "blood.density_g_per_cm3", "g/cm^3");
  require_within(viscosity_g_per_cm_s, 0.0, 1.0, file, "blood.viscosity_g_per_cm_s", "g/(cm s)");
}

void WallParameters::check(const std::filesystem::path& file, const std::string& item) const {
  require(std::isfinite(p0_mmHg), file, item + ".p0_mmHg", "must be finite");
  require_within(p0_mmHg, -kMostPressureMmHg, kMostPressureMmHg, file, item + ".p0_mmHg", "mmHg");
  if (law == WallLaw::kOlufsen) {
    require(std::isfinite(k1_g_per_cm_s2) && std::isfinite(k2_per_cm) && std::isfinite(k3_g_per_cm_s2), file,
            item, "k1, k2 and k3 must be finite");
    require(k1_g_per_cm_s2 >= 0.0 && k3_g_per_cm_s2 >= 0.0 && k1_g_per_cm_s2 + k3_g_per_cm_s2 > 0.0, file,
            item, "k1 and k3 must be non-negative and not both zero (Eh/r0 > 0)");
    require_within(k1_g_per_cm_s2, 0.0, kMostStiffness, file, item + ".k1_g_per_cm_s2", "g/(cm s^2)");
    require_within(k2_per_cm, -kMostStiffnessExponent, kMostStiffnessExponent, file, item + ".k2_per_cm",
                   "1/cm");
    require_within(k3_g_per_cm_s2, 0.0, kMostStiffness, file, item + ".k3_g_per_cm_s2", "g/(cm s^2)");
  } else {
    require(positive(young_modulus_g_per_cm_s2), file, item + ".young_modulus_g_per_cm_s2",
            "must be positive");
    require(positive(thickness_cm), file, item + ".thickness_cm", "must be positive");
    require_within(young_modulus_g_per_cm_s2, 0.0, 10.0 * kMostStiffness, file,
                   item + ".young_modulus_g_per_cm_s2", "g/(cm s^2)");
    require_within(thickness_cm, 0.0, 2.0, file, item + ".thickness_cm", "cm");
  }
}

double WallParameters::stiffness(double r0_cm) const {
  if (law == WallLaw::kOlufsen) {
    return (4.0 / 3.0) * (k1_g_per_cm_s2 * std::exp(k2_per_cm * r0_cm) + k3_g_per_cm_s2);
  }
  return (4.0 / 3.0) * young_modulus_g_per_cm_s2 * thickness_cm / r0_cm;
}

double WallParameters::stiffness_derivative(double r0_cm) const {
  if (law == WallLaw::kOlufsen) {
    return (4.0 / 3.0) * k1_g_per_cm_s2 * k2_per_cm * std::exp(k2_per_cm * r0_cm);
  }
  return -(4.0 / 3.0) * young_modulus_g_per_cm_s2 * thickness_cm / (r0_cm * r0_cm);
}

void FlowParameters::check(const std::filesystem::path& file) const {
  require(positive(period_s), file, "flow.period_s", "must be positive");
  require(positive(gamma), file, "flow.gamma", "must be positive");
  // A heart beats at least every 10 s; 1e9 s overflowed the impulse response's sample count.
  require_within(period_s, 0.0, 10.0, file, "flow.period_s", "s");
  require_within(gamma, 0.0, 100.0, file, "flow.gamma", "(velocity profile exponent)");
}

void OutletParameters::check(const std::filesystem::path& file, const std::string& item) const {
  require(std::isfinite(p_venous_mmHg), file, item + ".p_venous_mmHg", "must be finite");
  require_within(p_venous_mmHg, -kMostPressureMmHg, kMostPressureMmHg, file, item + ".p_venous_mmHg", "mmHg");
  switch (kind) {
    case OutletKind::kRcr:
      require(std::isfinite(r1_dyn_s_per_cm5) && r1_dyn_s_per_cm5 >= 0.0, file, item + ".r1_dyn_s_per_cm5",
              "must be non-negative");
      require(positive(r2_dyn_s_per_cm5), file, item + ".r2_dyn_s_per_cm5", "must be positive");
      require(positive(c_cm5_per_dyn), file, item + ".c_cm5_per_dyn", "must be positive");
      require_within(r1_dyn_s_per_cm5, 0.0, kMostResistance, file, item + ".r1_dyn_s_per_cm5", "dyn s/cm^5");
      require_within(r2_dyn_s_per_cm5, 0.0, kMostResistance, file, item + ".r2_dyn_s_per_cm5", "dyn s/cm^5");
      require_within(c_cm5_per_dyn, 0.0, kMostCompliance, file, item + ".c_cm5_per_dyn", "cm^5/dyn");
      break;
    case OutletKind::kResistance:
      require(std::isfinite(resistance_dyn_s_per_cm5) && resistance_dyn_s_per_cm5 >= 0.0, file,
              item + ".resistance_dyn_s_per_cm5",
              "must be zero (the outlet holds p_venous_mmHg) or positive");
      require_within(resistance_dyn_s_per_cm5, 0.0, kMostResistance, file, item + ".resistance_dyn_s_per_cm5",
                     "dyn s/cm^5");
      break;
    case OutletKind::kStructuredTree:
      require(positive(tree.alpha) && tree.alpha < 1.0, file, item + ".alpha", "must be in (0, 1)");
      require(positive(tree.beta) && tree.beta < 1.0, file, item + ".beta", "must be in (0, 1)");
      require(positive(tree.lrr), file, item + ".lrr", "must be positive");
      require(positive(tree.r_min_cm), file, item + ".r_min_cm", "must be positive");
      require(!p_ref_mmHg || std::isfinite(*p_ref_mmHg), file, item + ".p_ref_mmHg", "must be finite");
      if (p_ref_mmHg)
        require_within(*p_ref_mmHg, -kMostPressureMmHg, kMostPressureMmHg, file, item + ".p_ref_mmHg",
                       "mmHg");
      // lrr of the literature is 10 .. 60 and a tree's smallest radius some micrometres; the bounds
      // keep a tree's segment count and its stiffness law finite.
      require_within(tree.lrr, 0.0, 1e4, file, item + ".lrr", "(length / radius)");
      require_within(tree.r_min_cm, 0.0, 1.0, file, item + ".r_min_cm", "cm");
      require_within(tree.ks1_g_per_cm_s2, 0.0, kMostStiffness, file, item + ".ks1_g_per_cm_s2",
                     "g/(cm s^2)");
      require_within(tree.ks2_per_cm, -kMostStiffnessExponent, kMostStiffnessExponent, file,
                     item + ".ks2_per_cm", "1/cm");
      require_within(tree.ks3_g_per_cm_s2, 0.0, kMostStiffness, file, item + ".ks3_g_per_cm_s2",
                     "g/(cm s^2)");
      break;
  }
}

void NumericsParameters::check(const std::filesystem::path& file) const {
  require(positive(points_per_cm), file, "numerics.points_per_cm", "must be positive");
  require(harmonics >= 1, file, "numerics.harmonics", "must be at least 1");
  require(positive(points_per_wavelength), file, "numerics.points_per_wavelength", "must be positive");
  require(std::isfinite(max_taper_per_interval) && max_taper_per_interval >= 0.0, file,
          "numerics.max_taper_per_interval", "must be zero (no limit) or positive");
  require(min_points >= 3, file, "numerics.min_points", "must be at least 3");
  require(positive(cfl) && cfl < 1.0, file, "numerics.cfl", "must be in (0, 1)");
  require(impedance_harmonics >= 0, file, "numerics.impedance_harmonics", "must be at least 0");
  require(positive(periodicity_tolerance), file, "numerics.periodicity_tolerance", "must be positive");
  require(positive(storage_tolerance), file, "numerics.storage_tolerance", "must be positive");
  require(positive(pulse_floor_mmHg), file, "numerics.pulse_floor_mmHg", "must be positive");
  require(min_periods >= 1, file, "numerics.min_periods", "must be at least 1");
  require(max_periods >= min_periods, file, "numerics.max_periods", "must be at least min_periods");
  require(positive(junction_tolerance), file, "numerics.junction_tolerance", "must be positive");
  require(junction_max_iterations >= 1, file, "numerics.junction_max_iterations", "must be at least 1");
  require(positive(max_grid_points), file, "numerics.max_grid_points", "must be positive");
  require(positive(max_memory_mb), file, "numerics.max_memory_mb", "must be positive");
  require(momentum_coefficient == 1.0, file, "numerics.momentum_coefficient",
          "only 1 is supported (the characteristics assume a flat momentum flux)");
}

const WallParameters& SolverParameters::wall_of(int vessel_id) const {
  const auto found = vessel_walls.find(vessel_id);
  return found == vessel_walls.end() ? wall : found->second;
}

const OutletParameters& SolverParameters::outlet_of(int vessel_id) const {
  const auto found = terminal_outlets.find(vessel_id);
  return found == terminal_outlets.end() ? outlet : found->second;
}

void SolverParameters::check(const std::filesystem::path& file) const {
  blood.check(file);
  wall.check(file, "wall");
  flow.check(file);
  outlet.check(file, "outlet");
  numerics.check(file);
  for (const auto& [id, w] : vessel_walls) w.check(file, "vessels." + std::to_string(id));
  for (const auto& [id, o] : terminal_outlets) o.check(file, "terminals." + std::to_string(id));
}

SolverParameters read_parameters(const std::filesystem::path& file) {
  const toml::value root_value = parse_toml_file(file);
  require(root_value.is_table(), file, "", "must be a TOML table");
  const toml::table& root = root_value.as_table();
  static const std::set<std::string> kSections = {"blood",    "wall",    "flow",     "outlet",
                                                  "numerics", "vessels", "terminals"};
  for (const auto& [key, value] : root) {
    require(kSections.count(key) == 1, file, key,
            "unknown section (known: blood, wall, flow, outlet, numerics, vessels, terminals)");
  }
  // An empty file is more likely a wrong or truncated file than a request for every default.
  if (root.empty()) {
    Progress::note(file.string() +
                   ": warning: the parameter file sets nothing; every value is hepaflow's "
                   "default (docs/formats.md)");
  } else {
    // So is one that lacks a physical section (a file cut short after [blood], say): said, naming
    // them, for their defaults are another patient's values. [numerics] has defaults meant for any case.
    std::string missing;
    for (const char* section : {"blood", "wall", "flow", "outlet"}) {
      if (root.count(section) == 0) missing += std::string(missing.empty() ? "" : ", ") + "[" + section + "]";
    }
    if (!missing.empty()) {
      Progress::note(file.string() + ": warning: no " + missing +
                     " section; its values are hepaflow's defaults (docs/formats.md). Truncated?");
    }
  }
  SolverParameters p;
  const std::filesystem::path base = file.parent_path();
  read_options(toml_section(root, "blood", file), p.blood, file, "blood", base);
  read_options(toml_section(root, "wall", file), p.wall, file, "wall", base);
  read_options(toml_section(root, "flow", file), p.flow, file, "flow", base);
  read_options(toml_section(root, "outlet", file), p.outlet, file, "outlet", base);
  const toml::table& numerics = toml_section(root, "numerics", file);
  read_options(numerics, p.numerics, file, "numerics", base);
  // A points_per_cm of its own asks for that grid (the files of before the wavelength grid).
  if (numerics.count("points_per_cm") == 1 && numerics.count("grid") == 0)
    p.numerics.grid = GridSpacing::kPointsPerCm;
  p.vessel_walls = read_overrides(root, "vessels", p.wall, file);
  p.terminal_outlets = read_overrides(root, "terminals", p.outlet, file);
  p.check(file);
  return p;
}

}  // namespace hepaflow::solver
