#include "interop/format_openbf.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/progress.h"
#include "solver/outlets.h"
#include "solver/parameter_writer.h"

namespace hepaflow::interop {
namespace {

namespace fs = std::filesystem;
using solver::exact_number;
using solver::OutletKind;
using solver::OutletParameters;
using solver::WallLaw;
using solver::WallParameters;

// SI (openBF) to CGS (hepaflow).
constexpr double kCmPerM = 100.0;
constexpr double kDynPerCm2PerPa = 10.0;
constexpr double kGPerCm3PerKgPerM3 = 1e-3;
constexpr double kPoisePerPaS = 10.0;
constexpr double kCgsResistancePerSi = 1e-5;  // (dyn s/cm^5) per (Pa s/m^3)
constexpr double kCgsCompliancePerSi = 1e5;   // (cm^5/dyn) per (m^3/Pa)
constexpr double kMlPerM3 = 1e6;
constexpr double kPaPerMmHg = solver::kDynPerCm2PerMmHg / kDynPerCm2PerPa;

// The characteristic impedance ρc0/A0 of openBF's wall at radius r (SI in, Pa s/m^3 out):
// c0² = β/(2ρ) with β = (4/3)·E·h0/r0.
double characteristic_impedance_si(double rho, double e_pa, double h0_m, double r0_m) {
  const double beta = (4.0 / 3.0) * e_pa * h0_m / r0_m;
  const double area = std::numbers::pi * r0_m * r0_m;
  return rho * std::sqrt(beta / (2.0 * rho)) / area;
}

// --- reading ----------------------------------------------------------------------------------------

class YamlReader {
 public:
  explicit YamlReader(fs::path file) : file_(std::move(file)) {}

  const fs::path& file() const { return file_; }

  // The first of `keys` that `map` has (openBF has spelt several keys with a space and with '_').
  static YAML::Node lookup(const YAML::Node& map, std::initializer_list<const char*> keys) {
    for (const char* key : keys) {
      if (map[key]) return map[key];
    }
    return YAML::Node(YAML::NodeType::Undefined);
  }

  std::string where(const YAML::Node& node) const {
    return node.Mark().is_null() ? std::string() : " (line " + std::to_string(node.Mark().line + 1) + ")";
  }

  double number(const YAML::Node& node, const std::string& item) const {
    if (node.IsScalar()) {
      const std::string& text = node.Scalar();
      double value = 0.0;
      const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
      if (result.ec == std::errc() && result.ptr == text.data() + text.size() && std::isfinite(value)) {
        return value;
      }
    }
    throw Error(file_, item, "is not a finite number" + where(node));
  }
  std::optional<double> optional_number(const YAML::Node& map, std::initializer_list<const char*> keys,
                                        const std::string& item) const {
    const YAML::Node node = lookup(map, keys);
    if (!node) return std::nullopt;
    return number(node, item + "." + *keys.begin());
  }
  double required_number(const YAML::Node& map, const char* key, const std::string& item) const {
    const YAML::Node node = map[key];
    if (!node) throw Error(file_, item, std::string("has no ") + key + where(map));
    return number(node, item + "." + key);
  }
  double positive(const YAML::Node& map, const char* key, const std::string& item) const {
    const double value = required_number(map, key, item);
    if (!(value > 0.0)) throw Error(file_, item + "." + key, "must be positive" + where(map[key]));
    return value;
  }
  int integer(const YAML::Node& map, const char* key, const std::string& item) const {
    const double value = required_number(map, key, item);
    if (value != std::floor(value) || std::abs(value) > 1e9) {
      throw Error(file_, item + "." + key, "must be a whole number" + where(map[key]));
    }
    return static_cast<int>(value);
  }

 private:
  fs::path file_;
};

// One entry of `network:` as openBF reads it, in SI units.
struct OpenbfVessel {
  std::string label;
  std::string item;  // "vessel <label>" for messages
  int sn = 0;
  int tn = 0;
  double length_m = 0.0;
  double rp_m = 0.0;
  double rd_m = 0.0;
  double e_pa = 0.0;
  std::optional<double> h0_m;
  double pext_pa = 0.0;
  double gamma_profile = 2.0;  // openBF's default
  bool declares_inlet = false;
  YAML::Node node;
};

OpenbfVessel read_vessel(const YamlReader& reader, const YAML::Node& node, std::size_t index) {
  OpenbfVessel v;
  v.node = node;
  v.item = "network[" + std::to_string(index) + "]";
  if (!node.IsMap())
    throw Error(reader.file(), v.item, "is not a mapping of vessel keys" + reader.where(node));
  if (node["label"] && node["label"].IsScalar()) {
    v.label = node["label"].Scalar();
    v.item = "vessel " + v.label;
  } else {
    v.label = "vessel_" + std::to_string(index + 1);
  }
  v.sn = reader.integer(node, "sn", v.item);
  v.tn = reader.integer(node, "tn", v.item);
  if (v.sn == v.tn) throw Error(reader.file(), v.item, "starts and ends at node " + std::to_string(v.sn));
  v.length_m = reader.positive(node, "L", v.item);
  const std::optional<double> r0 = reader.optional_number(node, {"R0"}, v.item);
  const std::optional<double> rp = reader.optional_number(node, {"Rp"}, v.item);
  if (!r0 && !rp) throw Error(reader.file(), v.item, "has no radius (R0, or Rp and Rd)" + reader.where(node));
  v.rp_m = rp ? *rp : *r0;
  v.rd_m = reader.optional_number(node, {"Rd"}, v.item).value_or(v.rp_m);
  if (!(v.rp_m > 0.0) || !(v.rd_m > 0.0)) throw Error(reader.file(), v.item, "radii must be positive");
  v.e_pa = reader.positive(node, "E", v.item);
  v.h0_m = reader.optional_number(node, {"h0"}, v.item);
  if (v.h0_m && !(*v.h0_m > 0.0)) throw Error(reader.file(), v.item + ".h0", "must be positive");
  v.pext_pa = reader.optional_number(node, {"Pext"}, v.item).value_or(0.0);
  v.gamma_profile = reader.optional_number(node, {"gamma_profile", "gamma profile"}, v.item).value_or(2.0);
  if (!(v.gamma_profile > 0.0)) throw Error(reader.file(), v.item + ".gamma_profile", "must be positive");
  if (node["inlet"]) {
    v.declares_inlet = true;
    const std::string kind = node["inlet"].IsScalar() ? node["inlet"].Scalar() : "";
    if (kind != "Q") {
      throw Error(reader.file(), v.item + ".inlet",
                  "is '" + kind + "'; hepaflow prescribes a flow at the inlet (inlet: Q)");
    }
  }
  return v;
}

// The vessels' parent (index into `vessels`, none for the root) from the sn/tn node numbers.
std::vector<std::optional<std::size_t>> parents_from_nodes(const YamlReader& reader,
                                                           const std::vector<OpenbfVessel>& vessels,
                                                           std::size_t& root) {
  std::map<int, std::vector<std::size_t>> ending_at;
  for (std::size_t i = 0; i < vessels.size(); ++i) ending_at[vessels[i].tn].push_back(i);
  for (const auto& [node, into] : ending_at) {
    if (into.size() > 1) {
      std::string labels;
      for (std::size_t i : into) labels += (labels.empty() ? "" : ", ") + vessels[i].label;
      throw Error(reader.file(), "node " + std::to_string(node),
                  "vessels " + labels +
                      " all end here (a merging junction, anastomosis or loop, as in the Circle of "
                      "Willis); hepaflow solves trees, where every vessel has one parent");
    }
  }
  std::vector<std::size_t> declared;
  std::vector<std::size_t> at_node_1;
  for (std::size_t i = 0; i < vessels.size(); ++i) {
    if (vessels[i].declares_inlet) declared.push_back(i);
    if (vessels[i].sn == 1) at_node_1.push_back(i);
  }
  const std::vector<std::size_t>& inlets = declared.empty() ? at_node_1 : declared;
  if (inlets.size() != 1) {
    throw Error(reader.file(), "network",
                inlets.empty() ? "has no inlet vessel (none has `inlet:` and none starts at node 1)"
                               : "has " + std::to_string(inlets.size()) +
                                     " inlet vessels; hepaflow has one inlet (the root of a tree)");
  }
  root = inlets.front();
  std::vector<std::optional<std::size_t>> parent(vessels.size());
  for (std::size_t i = 0; i < vessels.size(); ++i) {
    const auto found = ending_at.find(vessels[i].sn);
    if (i == root) {
      if (found != ending_at.end()) {
        throw Error(reader.file(), vessels[i].item,
                    "is the inlet but starts where " + vessels[found->second.front()].label + " ends");
      }
      continue;
    }
    if (found == ending_at.end()) {
      throw Error(reader.file(), vessels[i].item,
                  "starts at node " + std::to_string(vessels[i].sn) +
                      ", where no vessel ends: a second inlet; hepaflow has one inlet (the root)");
    }
    parent[i] = found->second.front();
  }
  return parent;
}

// Where openBF finds an inlet file: relative to the working folder, then beside the YAML file.
fs::path locate(const fs::path& yaml_file, const std::string& name) {
  fs::path given(name);
  if (given.is_absolute() || fs::exists(given)) return given;
  return yaml_file.parent_path() / given;
}

solver::InflowSamples read_inlet(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file, "", "cannot be opened (the openBF inlet file)");
  solver::InflowSamples samples;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    std::string t_text;
    std::string q_text;
    if (!(fields >> t_text)) continue;
    if (t_text.front() == '#') continue;
    double t = 0.0;
    double q = 0.0;
    const auto parse = [](const std::string& text, double& value) {
      const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
      return result.ec == std::errc() && result.ptr == text.data() + text.size() && std::isfinite(value);
    };
    std::string rest;
    if (!(fields >> q_text) || !parse(t_text, t) || !parse(q_text, q) || (fields >> rest)) {
      throw Error(file, "line " + std::to_string(line_number), "is not two numbers `t Q` (s, m^3/s)");
    }
    samples.t_s.push_back(t);
    samples.q_ml_per_s.push_back(q * kMlPerM3);
  }
  if (samples.t_s.size() < 2) throw Error(file, "", "has fewer than two `t Q` rows");
  for (std::size_t i = 1; i < samples.t_s.size(); ++i) {
    if (!(samples.t_s[i] > samples.t_s[i - 1])) {
      throw Error(file, "row " + std::to_string(i + 1), "time does not increase");
    }
  }
  return samples;
}

bool same_wall(const WallParameters& a, const WallParameters& b) {
  return a.law == b.law && a.young_modulus_g_per_cm_s2 == b.young_modulus_g_per_cm_s2 &&
         a.thickness_cm == b.thickness_cm && a.p0_mmHg == b.p0_mmHg && a.k1_g_per_cm_s2 == b.k1_g_per_cm_s2 &&
         a.k2_per_cm == b.k2_per_cm && a.k3_g_per_cm_s2 == b.k3_g_per_cm_s2;
}

bool same_outlet(const OutletParameters& a, const OutletParameters& b) {
  return a.kind == b.kind && a.r1_dyn_s_per_cm5 == b.r1_dyn_s_per_cm5 &&
         a.r2_dyn_s_per_cm5 == b.r2_dyn_s_per_cm5 && a.c_cm5_per_dyn == b.c_cm5_per_dyn &&
         a.resistance_dyn_s_per_cm5 == b.resistance_dyn_s_per_cm5 && a.p_venous_mmHg == b.p_venous_mmHg;
}

// The terminal's outlet, CGS, from openBF's R1/R2/Cc/Pout or Rt.
OutletParameters read_outlet(const YamlReader& reader, const OpenbfVessel& v, double zc_si, bool& defaulted) {
  OutletParameters outlet;
  const std::optional<double> r1 = reader.optional_number(v.node, {"R1"}, v.item);
  const std::optional<double> r2 = reader.optional_number(v.node, {"R2"}, v.item);
  const std::optional<double> cc = reader.optional_number(v.node, {"Cc"}, v.item);
  const std::optional<double> rt = reader.optional_number(v.node, {"Rt"}, v.item);
  const std::optional<double> pout = reader.optional_number(v.node, {"Pout"}, v.item);
  defaulted = false;
  if (r1 || r2 || cc) {
    if (!r1 || !cc) throw Error(reader.file(), v.item, "a windkessel outlet needs R1 and Cc (and R2)");
    double r2_si = r2.value_or(0.0);
    if (r2_si == 0.0) r2_si = *r1 - zc_si;  // openBF: R1 alone is the total resistance's split
    if (!(*r1 > 0.0) || !(r2_si > 0.0) || !(*cc > 0.0)) {
      throw Error(reader.file(), v.item,
                  "windkessel R1, R2 (R1 − Zc when R2 is missing) and Cc must be positive; R1 = " +
                      format_number(*r1) + ", R2 = " + format_number(r2_si) +
                      " Pa s/m^3, Cc = " + format_number(*cc) + " m^3/Pa");
    }
    outlet.kind = OutletKind::kRcr;
    outlet.r1_dyn_s_per_cm5 = *r1 * kCgsResistancePerSi;
    outlet.r2_dyn_s_per_cm5 = r2_si * kCgsResistancePerSi;
    outlet.c_cm5_per_dyn = *cc * kCgsCompliancePerSi;
    outlet.p_venous_mmHg = pout.value_or(0.0) / kPaPerMmHg;
    return outlet;
  }
  const double reflection = rt.value_or(0.0);
  defaulted = !rt;
  if (!(reflection > -1.0 && reflection < 1.0)) {
    throw Error(reader.file(), v.item + ".Rt",
                "must lie in (-1, 1) for hepaflow's resistance outlet (1 is a closed end); it is " +
                    format_number(reflection));
  }
  outlet.kind = OutletKind::kResistance;
  outlet.resistance_dyn_s_per_cm5 = zc_si * (1.0 + reflection) / (1.0 - reflection) * kCgsResistancePerSi;
  return outlet;
}

// --- writing ----------------------------------------------------------------------------------------

// A float that every YAML reader takes for a number (YAML 1.1 wants a '.' in "1.0e-05").
std::string yaml_float(double value) {
  std::string text = exact_number(value);
  if (text.find_first_of(".ni") != std::string::npos) return text;
  const std::size_t e = text.find('e');
  if (e == std::string::npos) return text + ".0";
  return text.insert(e, ".0");
}

std::string project_name_of(const Network& network) {
  std::string name;
  for (char c : network.name) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') name += c;
  }
  return name.empty() ? "hepaflow" : name;
}

// The wall exported as openBF's linear elastic wall: E (Pa), h0 (m), Pext (Pa).
struct ExportedWall {
  double e_pa;
  double h0_m;
  double pext_pa;
};

ExportedWall export_wall(const WallParameters& wall, const Vessel& v, std::set<int>& approximated) {
  ExportedWall w{};
  w.pext_pa = wall.p0_mmHg * kPaPerMmHg;
  if (wall.law == WallLaw::kSqrtArea) {
    w.e_pa = wall.young_modulus_g_per_cm_s2 / kDynPerCm2PerPa;
    w.h0_m = wall.thickness_cm / kCmPerM;
  } else {
    // Same (4/3)Eh/r0 (so the same wave speed at A0) at the mean radius, keeping h.
    const double r_mean_cm = 0.5 * (v.radius_in + v.radius_out);
    const double eh_over_r = 0.75 * wall.stiffness(r_mean_cm);
    w.h0_m = wall.thickness_cm / kCmPerM;
    w.e_pa = eh_over_r * r_mean_cm / wall.thickness_cm / kDynPerCm2PerPa;
    approximated.insert(v.id);
  }
  return w;
}

}  // namespace

double openbf_wall_thickness_m(double r0_m) {
  constexpr double a = 0.2802;
  constexpr double b = -5.053e2;  // 1/m
  constexpr double c = 0.1324;
  constexpr double d = -0.1114e2;  // 1/m
  return r0_m * (a * std::exp(b * r0_m) + c * std::exp(d * r0_m));
}

Model read_openbf(const fs::path& yaml_file) {
  // yaml-cpp opens a folder and then fails inside the stream (an exception with no file in it).
  require(!fs::is_directory(yaml_file), yaml_file, "", "is a folder; give the openBF YAML file in it");
  YamlReader reader(yaml_file);
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_file.string());
  } catch (const YAML::BadFile&) {
    throw Error(yaml_file, "", "cannot be opened");
  } catch (const YAML::ParserException& e) {
    throw Error(yaml_file, "line " + std::to_string(e.mark.line + 1), "is not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw Error(yaml_file, "", "is not an openBF configuration (a YAML mapping)");
  const YAML::Node network_node = root["network"];
  if (!network_node || !network_node.IsSequence() || network_node.size() == 0) {
    throw Error(yaml_file, "network", "is missing or not a list of vessels");
  }

  Model model;
  model.has_params = true;
  solver::SolverParameters& params = model.params;
  const YAML::Node blood = root["blood"];
  if (!blood || !blood.IsMap()) throw Error(yaml_file, "blood", "is missing (rho, mu)");
  const double rho_si = reader.positive(blood, "rho", "blood");
  params.blood.density_g_per_cm3 = rho_si * kGPerCm3PerKgPerM3;
  params.blood.viscosity_g_per_cm_s = reader.positive(blood, "mu", "blood") * kPoisePerPaS;
  if (const YAML::Node solver_node = root["solver"]; solver_node && solver_node.IsMap()) {
    if (auto cfl = reader.optional_number(solver_node, {"Ccfl"}, "solver")) params.numerics.cfl = *cfl;
    if (solver_node["cycles"]) params.numerics.max_periods = reader.integer(solver_node, "cycles", "solver");
    params.numerics.min_periods = std::min(params.numerics.min_periods, params.numerics.max_periods);
    if (YamlReader::lookup(solver_node, {"convergence_tolerance", "convergence tolerance"})) {
      model.notes.emplace_back(
          "openBF's convergence_tolerance (RMS change of P between cycles) is not carried; hepaflow stops on "
          "numerics.periodicity_tolerance");
    }
    if (solver_node["jump"])
      model.notes.emplace_back("openBF's jump (samples saved per cycle) is not carried");
  }

  std::vector<OpenbfVessel> vessels;
  for (std::size_t i = 0; i < network_node.size(); ++i)
    vessels.push_back(read_vessel(reader, network_node[i], i));
  std::set<std::string> labels;
  for (const OpenbfVessel& v : vessels) {
    if (!labels.insert(v.label).second) throw Error(yaml_file, v.item, "label used twice");
  }
  std::size_t root_index = 0;
  const std::vector<std::optional<std::size_t>> parent = parents_from_nodes(reader, vessels, root_index);

  Network network;
  network.name = YamlReader::lookup(root, {"project_name", "project name"}).as<std::string>("openbf");
  network.length_unit = LengthUnit::kCentimetre;
  network.extra["source"] = "openBF " + yaml_file.filename().string();
  for (std::size_t i = 0; i < vessels.size(); ++i) {
    Vessel v;
    v.id = static_cast<int>(i);
    if (parent[i]) v.parent = static_cast<int>(*parent[i]);
    for (std::size_t j = 0; j < vessels.size(); ++j) {
      if (parent[j] == i) v.children.push_back(static_cast<int>(j));
    }
    v.length = vessels[i].length_m * kCmPerM;
    v.radius_in = vessels[i].rp_m * kCmPerM;
    v.radius_out = vessels[i].rd_m * kCmPerM;
    v.extra["label"] = vessels[i].label;
    v.extra["openbf_index"] = i;
    network.vessels.push_back(std::move(v));
  }
  network = renumber_breadth_first(network, yaml_file);
  std::vector<std::size_t> index_of_id(network.vessels.size());
  for (Vessel& v : network.vessels) {
    index_of_id[static_cast<std::size_t>(v.id)] = v.extra["openbf_index"].get<std::size_t>();
    v.extra.erase("openbf_index");
  }

  // Walls, profile and outlets, per vessel id.
  std::map<double, int> gamma_count;
  int n_computed_h0 = 0;
  int n_tapered_computed_h0 = 0;
  int n_default_outlets = 0;
  std::vector<std::string> ignored_outlets;
  std::map<int, WallParameters> walls;
  std::map<int, OutletParameters> outlets;
  for (const Vessel& v : network.vessels) {
    const OpenbfVessel& o = vessels[index_of_id[static_cast<std::size_t>(v.id)]];
    WallParameters wall;
    wall.law = WallLaw::kSqrtArea;
    wall.young_modulus_g_per_cm_s2 = o.e_pa * kDynPerCm2PerPa;
    double h_distal_m = 0.0;
    if (o.h0_m) {
      wall.thickness_cm = *o.h0_m * kCmPerM;
      h_distal_m = *o.h0_m;
    } else {
      ++n_computed_h0;
      if (o.rp_m != o.rd_m) ++n_tapered_computed_h0;
      wall.thickness_cm = openbf_wall_thickness_m(0.5 * (o.rp_m + o.rd_m)) * kCmPerM;
      h_distal_m = openbf_wall_thickness_m(o.rd_m);
    }
    wall.p0_mmHg = o.pext_pa / kPaPerMmHg;
    walls[v.id] = wall;
    ++gamma_count[o.gamma_profile];
    const bool has_outlet_keys = o.node["R1"] || o.node["R2"] || o.node["Cc"] || o.node["Rt"];
    if (!v.is_terminal()) {
      if (has_outlet_keys) ignored_outlets.push_back(o.label);
      continue;
    }
    bool defaulted = false;
    outlets[v.id] =
        read_outlet(reader, o, characteristic_impedance_si(rho_si, o.e_pa, h_distal_m, o.rd_m), defaulted);
    if (defaulted) ++n_default_outlets;
  }
  params.wall = walls.at(0);
  for (const auto& [id, wall] : walls) {
    if (!same_wall(wall, params.wall)) params.vessel_walls[id] = wall;
  }
  const std::vector<int> terminals = network.terminal_ids();
  params.outlet = outlets.at(terminals.front());
  for (const auto& [id, outlet] : outlets) {
    if (!same_outlet(outlet, params.outlet)) params.terminal_outlets[id] = outlet;
  }
  const auto most_common = std::max_element(gamma_count.begin(), gamma_count.end(),
                                            [](const auto& a, const auto& b) { return a.second < b.second; });
  params.flow.profile = solver::VelocityProfile::kPowerLaw;
  params.flow.gamma = most_common->first;
  if (gamma_count.size() > 1) {
    model.notes.push_back("vessels have different gamma_profile values; hepaflow has one profile: gamma = " +
                          format_number(params.flow.gamma) + " (the most common) for all");
  }
  if (n_computed_h0 > 0) {
    model.notes.push_back(std::to_string(n_computed_h0) +
                          " vessel(s) have no h0: the wall thickness is openBF's h0(R0) at the mean radius" +
                          (n_tapered_computed_h0 > 0 ? " (" + std::to_string(n_tapered_computed_h0) +
                                                           " tapered: openBF varies h0 along them)"
                                                     : std::string()));
  }
  const std::size_t n_terminals = network.terminal_ids().size();
  if (n_default_outlets > 0 && static_cast<std::size_t>(n_default_outlets) < n_terminals) {
    // Some terminals with outlet keys and some without is how a file cut at a vessel boundary (or a
    // tree with its last branches deleted) looks: the vessels that lost their daughters end open.
    Progress::note(yaml_file.string() + ": warning: " + std::to_string(n_default_outlets) + " of " +
                   std::to_string(n_terminals) +
                   " terminals have no outlet keys while the others do: was the file cut short, or branches "
                   "left out? They get openBF's Rt = 0");
  }
  if (n_default_outlets > 0) {
    model.notes.push_back(
        std::to_string(n_default_outlets) +
        " terminal(s) have no outlet keys: openBF's Rt = 0 (no reflection), a resistance Zc");
  }
  if (!ignored_outlets.empty()) {
    model.notes.push_back("outlet keys of non-terminal vessels are ignored (" + ignored_outlets.front() +
                          (ignored_outlets.size() > 1 ? ", ..." : "") + ")");
  }
  bool tapered = false;
  for (const OpenbfVessel& o : vessels) tapered = tapered || o.rp_m != o.rd_m;
  if (tapered) {
    model.notes.emplace_back(
        "openBF tapers radii linearly from Rp to Rd; hepaflow exponentially between the same ends");
  }
  for (const char* key : {"visco-elastic", "inlet_impedance_matching"}) {
    for (const OpenbfVessel& o : vessels) {
      if (o.node[key] && o.node[key].as<std::string>("false") != "false") {
        model.notes.push_back(std::string("openBF's ") + key + " is not carried (vessel " + o.label + ")");
        break;
      }
    }
  }

  // The inlet: the root's `inlet file` (openBF 1) or the top-level inlet_file (default
  // <project_name>_inlet.dat).
  const OpenbfVessel& inlet_vessel = vessels[root_index];
  YAML::Node inlet_name = YamlReader::lookup(inlet_vessel.node, {"inlet file", "inlet_file"});
  if (!inlet_name) inlet_name = YamlReader::lookup(root, {"inlet_file", "inlet file"});
  if (inlet_name) {
    const fs::path inlet_file = locate(yaml_file, inlet_name.as<std::string>(""));
    if (!fs::exists(inlet_file))
      throw Error(yaml_file, "inlet_file", inlet_file.string() + " does not exist");
    model.inflow = read_inlet(inlet_file);
  } else {
    const fs::path inlet_file = locate(yaml_file, network.name + "_inlet.dat");
    if (fs::exists(inlet_file)) {
      model.inflow = read_inlet(inlet_file);
    } else {
      model.notes.push_back("no inlet file (" + inlet_file.string() + "): the model has no inflow");
    }
  }
  if (model.inflow) params.flow.period_s = model.inflow->t_s.back();  // openBF: the inlet file's last time

  model.network = std::move(network);
  validate_network(model.network, yaml_file);
  params.check(yaml_file);
  return model;
}

std::vector<fs::path> write_openbf(const Model& model, const fs::path& output_dir,
                                   std::vector<std::string>& notes) {
  const Network network = convert_length_unit(model.network, LengthUnit::kMetre);
  const Network network_cm = convert_length_unit(model.network, LengthUnit::kCentimetre);
  const solver::SolverParameters& params = model.params;
  const std::string project = project_name_of(network);
  const fs::path yaml_file = output_dir / (project + ".yaml");
  const fs::path inlet_file = output_dir / (project + "_inlet.dat");
  const double rho_si = params.blood.density_g_per_cm3 / kGPerCm3PerKgPerM3;

  double gamma = params.flow.gamma;
  if (params.flow.profile == solver::VelocityProfile::kStokes) {
    gamma = 9.0;
    notes.emplace_back(
        "hepaflow's Stokes-layer profile has no openBF form: written as gamma_profile 9 (a flat profile)");
  } else if (gamma != std::round(gamma)) {
    notes.push_back("openBF's gamma_profile is a whole number: gamma " + format_number(gamma) +
                    " written as " + format_number(std::round(gamma)));
    gamma = std::round(gamma);
  }

  std::set<std::string> used_labels;
  std::vector<std::string> labels;
  for (const Vessel& v : network.vessels) {
    std::string label =
        v.extra.contains("label") && v.extra["label"].is_string() ? v.extra["label"].get<std::string>() : "";
    if (label.empty() || used_labels.count(label) > 0) label = "vessel_" + std::to_string(v.id);
    used_labels.insert(label);
    labels.push_back(label);
  }

  std::set<int> approximated_walls;
  int n_resistance_outlets = 0;
  int n_tree_outlets = 0;
  int n_dropped_venous = 0;
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "project_name" << YAML::Value << project;
  out << YAML::Key << "inlet_file" << YAML::Value << inlet_file.filename().string();
  out << YAML::Key << "write_results" << YAML::Value << YAML::Flow << YAML::BeginSeq << "P"
      << "Q"
      << "u" << YAML::EndSeq;
  out << YAML::Key << "blood" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rho" << YAML::Value << yaml_float(rho_si);
  out << YAML::Key << "mu" << YAML::Value << yaml_float(params.blood.viscosity_g_per_cm_s / kPoisePerPaS);
  out << YAML::EndMap;
  out << YAML::Key << "solver" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "Ccfl" << YAML::Value << yaml_float(params.numerics.cfl);
  out << YAML::Key << "cycles" << YAML::Value << params.numerics.max_periods;
  out << YAML::Key << "jump" << YAML::Value << 100;
  out << YAML::Key << "convergence_tolerance" << YAML::Value << "1.0";
  out << YAML::EndMap;
  out << YAML::Key << "network" << YAML::Value << YAML::BeginSeq;
  for (const Vessel& v : network.vessels) {
    const Vessel& v_cm = network_cm.vessels[static_cast<std::size_t>(v.id)];
    const ExportedWall wall = export_wall(params.wall_of(v.id), v_cm, approximated_walls);
    out << YAML::BeginMap;
    out << YAML::Key << "label" << YAML::Value << labels[static_cast<std::size_t>(v.id)];
    out << YAML::Key << "sn" << YAML::Value << (v.parent ? *v.parent + 2 : 1);
    out << YAML::Key << "tn" << YAML::Value << v.id + 2;
    out << YAML::Key << "L" << YAML::Value << yaml_float(v.length);
    out << YAML::Key << "Rp" << YAML::Value << yaml_float(v.radius_in);
    out << YAML::Key << "Rd" << YAML::Value << yaml_float(v.radius_out);
    out << YAML::Key << "E" << YAML::Value << yaml_float(wall.e_pa);
    out << YAML::Key << "h0" << YAML::Value << yaml_float(wall.h0_m);
    if (wall.pext_pa != 0.0) out << YAML::Key << "Pext" << YAML::Value << yaml_float(wall.pext_pa);
    out << YAML::Key << "M" << YAML::Value
        << std::max(5L, std::lround(v_cm.length * params.numerics.points_per_cm));
    out << YAML::Key << "gamma_profile" << YAML::Value << static_cast<int>(gamma);
    if (v.is_terminal()) {
      const OutletParameters& outlet = params.outlet_of(v.id);
      if (outlet.kind == OutletKind::kRcr) {
        out << YAML::Key << "outlet" << YAML::Value << "wk3";
        out << YAML::Key << "R1" << YAML::Value << yaml_float(outlet.r1_dyn_s_per_cm5 / kCgsResistancePerSi);
        out << YAML::Key << "R2" << YAML::Value << yaml_float(outlet.r2_dyn_s_per_cm5 / kCgsResistancePerSi);
        out << YAML::Key << "Cc" << YAML::Value << yaml_float(outlet.c_cm5_per_dyn / kCgsCompliancePerSi);
        if (outlet.p_venous_mmHg != 0.0) {
          out << YAML::Key << "Pout" << YAML::Value << yaml_float(outlet.p_venous_mmHg * kPaPerMmHg);
        }
      } else {
        double resistance = outlet.resistance_dyn_s_per_cm5;
        if (outlet.kind == OutletKind::kStructuredTree) {
          resistance = solver::outlet_steady_resistance(outlet, params, v_cm.radius_out);
          ++n_tree_outlets;
        } else {
          ++n_resistance_outlets;
        }
        const double r_si = resistance / kCgsResistancePerSi;
        const double zc = characteristic_impedance_si(rho_si, wall.e_pa, wall.h0_m, v.radius_out);
        out << YAML::Key << "Rt" << YAML::Value << yaml_float((r_si - zc) / (r_si + zc));
        if (outlet.p_venous_mmHg != 0.0) n_dropped_venous++;
      }
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  if (!out.good()) throw InternalError("openBF export: YAML emitter: " + out.GetLastError());

  if (!approximated_walls.empty()) {
    notes.push_back(
        std::to_string(approximated_walls.size()) +
        " vessel(s) with the olufsen wall law written as openBF's linear elastic wall with the same "
        "Eh/r0 at the mean radius (the same wave speed at A0; the laws differ away from A0)");
  }
  if (n_resistance_outlets > 0) {
    notes.push_back(
        std::to_string(n_resistance_outlets) +
        " resistance outlet(s) written as openBF's reflection coefficient Rt = (R - Zc)/(R + Zc)");
  }
  if (n_tree_outlets > 0) {
    notes.push_back(
        std::to_string(n_tree_outlets) +
        " structured-tree outlet(s) written as the Rt of their steady resistance (no compliance)");
  }
  if (n_dropped_venous > 0) {
    notes.push_back(
        std::to_string(n_dropped_venous) +
        " resistance outlet(s) have p_venous != 0, which openBF's reflection outlet cannot hold (dropped)");
  }
  notes.emplace_back(
      "hepaflow's numerics (points_per_cm, periodicity and storage tolerances) have no openBF form");
  if (!model.inflow) {
    notes.push_back("the model has no inflow: write " + inlet_file.filename().string() +
                    " (t in s, Q in m^3/s)");
  }

  std::string text = "# openBF network written by hepaflow convert (SI units: m, Pa, kg/m^3, Pa s).\n";
  text += notes_as_comment(notes, "# note: ");
  text += out.c_str();
  text += "\n";
  std::vector<fs::path> written;
  write_text_atomically(yaml_file, text);
  written.push_back(yaml_file);

  if (model.inflow) {
    solver::InflowSamples samples = *model.inflow;
    const double period = params.flow.period_s;
    if (samples.t_s.back() < period) {
      // openBF's period is the inlet file's last time: close the waveform as hepaflow wraps it.
      samples.t_s.push_back(period);
      samples.q_ml_per_s.push_back(samples.q_ml_per_s.front());
    }
    std::string rows;
    for (std::size_t i = 0; i < samples.t_s.size(); ++i) {
      rows += exact_number(samples.t_s[i]) + " " + exact_number(samples.q_ml_per_s[i] / kMlPerM3) + "\n";
    }
    write_text_atomically(inlet_file, rows);
    written.push_back(inlet_file);
  }
  return written;
}

Format openbf_format() {
  return {"openbf", "openBF's YAML network (sn/tn nodes, SI units) and its inlet file", read_openbf,
          write_openbf};
}

}  // namespace hepaflow::interop
