#include "interop/format_svonedsolver.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/options.h"
#include "solver/outlets.h"
#include "solver/parameter_writer.h"

namespace hepaflow::interop {
namespace {

using solver::exact_number;
using solver::kDynPerCm2PerMmHg;

// --- reading ---------------------------------------------------------------------------------------

struct Where {
  std::filesystem::path file;
  std::size_t line = 0;
  std::string item() const { return "line " + std::to_string(line); }
};

struct Card {
  Where where;
  std::vector<std::string> fields;  // fields[0] is the keyword, upper-cased
};

struct Material {
  Where where;
  std::string type;  // OLUFSEN or LINEAR
  double density = 0, viscosity = 0, p_ref_dyn_per_cm2 = 0, exponent = 0, k1 = 0, k2 = 0, k3 = 0;
};

struct Table {
  Where where;
  std::vector<double> numbers;  // time, value, time, value, ...
};

struct Segment {
  Where where;
  std::string name;
  int id = 0;
  double length_cm = 0, area_in_cm2 = 0, area_out_cm2 = 0;
  int n_elements = 0, in_node = 0, out_node = 0;
  std::string material, loss, bc, table;
};

struct Deck {
  std::string model_name;
  std::vector<Card> cards;
  std::map<std::string, Material> materials;
  std::map<std::string, Table> tables;
  std::map<std::string, std::pair<Where, std::vector<int>>> inlet_lists, outlet_lists;
  std::vector<Segment> segments;
  std::vector<Card> joints;
  std::optional<Card> solver_options;
};

std::string upper(std::string text) {
  for (char& c : text) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return text;
}

std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> out;
  std::string token;
  for (char c : line) {
    if (c == ' ' || c == ',' || c == '\t' || c == '\r') {
      if (!token.empty()) out.push_back(token);
      token.clear();
    } else {
      token += c;
    }
  }
  if (!token.empty()) out.push_back(token);
  return out;
}

double number(const std::string& text, const Where& where, const std::string& what) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  require(end != text.c_str() && *end == '\0' && std::isfinite(value), where.file, where.item(),
          what + ": '" + text + "' is not a number");
  return value;
}

int integer(const std::string& text, const Where& where, const std::string& what) {
  const double value = number(text, where, what);
  require(value == std::floor(value) && std::abs(value) < 1e9, where.file, where.item(),
          what + ": '" + text + "' is not an integer");
  return static_cast<int>(value);
}

void require_fields(const Card& card, std::size_t min_n, std::size_t max_n, const std::string& layout) {
  const std::size_t n = card.fields.size() - 1;
  require(n >= min_n && n <= max_n, card.where.file, card.where.item(),
          card.fields[0] + " expects " + layout + " (" + std::to_string(n) + " fields given)");
}

void read_cards(const std::filesystem::path& file, Deck& deck, std::set<std::filesystem::path>& open_files) {
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(file);
  require(open_files.insert(canonical).second, file, "", "is included from itself");
  std::istringstream in(read_text_file(file));
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::vector<std::string> fields = tokens(line);
    if (fields.empty() || fields[0][0] == '#') continue;
    const Where where{file, line_number};
    fields[0] = upper(fields[0]);
    if (fields[0] == "DATATABLE") {
      require(fields.size() == 3, file, where.item(), "DATATABLE expects a name and a type (LIST)");
      require(upper(fields[2]) == "LIST", file, where.item(),
              "data table type '" + fields[2] + "' is not supported (only LIST)");
      Table table{where, {}};
      bool ended = false;
      while (!ended && std::getline(in, line)) {
        ++line_number;
        const std::vector<std::string> values = tokens(line);
        if (values.empty() || values[0][0] == '#') continue;
        if (upper(values[0]) == "ENDDATATABLE") {
          ended = true;
          break;
        }
        for (const std::string& value : values) {
          table.numbers.push_back(number(value, Where{file, line_number}, "data table " + fields[1]));
        }
      }
      require(ended, file, where.item(), "DATATABLE " + fields[1] + " has no ENDDATATABLE");
      require(!table.numbers.empty() && table.numbers.size() % 2 == 0, file, where.item(),
              "DATATABLE " + fields[1] + " must hold time-value pairs");
      require(deck.tables.emplace(fields[1], table).second, file, where.item(),
              "DATATABLE " + fields[1] + " is defined twice");
      continue;
    }
    if (fields[0] == "INCLUDE") {
      const Card card{where, fields};
      require_fields(card, 2, 2, "a file name and TRUE or FALSE");
      if (upper(fields[2]) == "TRUE") read_cards(file.parent_path() / fields[1], deck, open_files);
      continue;
    }
    deck.cards.push_back(Card{where, fields});
  }
  open_files.erase(canonical);
}

Deck read_deck(const std::filesystem::path& file) {
  Deck deck;
  std::set<std::filesystem::path> open_files;
  read_cards(file, deck, open_files);
  static const std::set<std::string> kIgnored = {"NODE", "OUTPUT", "COUPLING"};
  for (const Card& card : deck.cards) {
    const std::string& keyword = card.fields[0];
    const Where& w = card.where;
    if (keyword == "MODEL") {
      require_fields(card, 1, 1, "a model name");
      deck.model_name = card.fields[1];
    } else if (keyword == "SEGMENT") {
      require_fields(card, 16, 16,
                     "name id length elements in_node out_node area_in area_out flow material loss angle "
                     "upstream branch bc table");
      Segment s;
      s.where = w;
      s.name = card.fields[1];
      s.id = integer(card.fields[2], w, "segment id");
      s.length_cm = number(card.fields[3], w, "segment length");
      s.n_elements = integer(card.fields[4], w, "number of elements");
      s.in_node = integer(card.fields[5], w, "inlet node");
      s.out_node = integer(card.fields[6], w, "outlet node");
      s.area_in_cm2 = number(card.fields[7], w, "inlet area");
      s.area_out_cm2 = number(card.fields[8], w, "outlet area");
      s.material = card.fields[10];
      s.loss = upper(card.fields[11]);
      s.bc = upper(card.fields[15]);
      s.table = card.fields[16];
      require(s.length_cm > 0 && s.area_in_cm2 > 0 && s.area_out_cm2 > 0, w.file, w.item(),
              "segment " + s.name + ": length and areas must be positive (cm, cm^2)");
      deck.segments.push_back(s);
    } else if (keyword == "MATERIAL") {
      require_fields(card, 7, 9, "name type density viscosity p_ref exponent k1 [k2 k3]");
      Material m;
      m.where = w;
      m.type = upper(card.fields[2]);
      m.density = number(card.fields[3], w, "density");
      m.viscosity = number(card.fields[4], w, "viscosity");
      m.p_ref_dyn_per_cm2 = number(card.fields[5], w, "reference pressure");
      m.exponent = number(card.fields[6], w, "exponent");
      m.k1 = number(card.fields[7], w, "k1");
      if (m.type == "OLUFSEN") {
        require(card.fields.size() == 10, w.file, w.item(), "an OLUFSEN material needs k1, k2 and k3");
        m.k2 = number(card.fields[8], w, "k2");
        m.k3 = number(card.fields[9], w, "k3");
      } else {
        require(m.type == "LINEAR", w.file, w.item(),
                "material type '" + card.fields[2] + "' is not supported (LINEAR or OLUFSEN)");
      }
      require(m.density > 0 && m.viscosity > 0, w.file, w.item(), "density and viscosity must be positive");
      require(m.exponent > 0, w.file, w.item(), "the velocity profile exponent must be positive");
      require(deck.materials.emplace(card.fields[1], m).second, w.file, w.item(),
              "material " + card.fields[1] + " is defined twice");
    } else if (keyword == "JOINT") {
      require_fields(card, 4, 4, "name node inlet_list outlet_list");
      deck.joints.push_back(card);
    } else if (keyword == "JOINTINLET" || keyword == "JOINTOUTLET") {
      require_fields(card, 2, 10000, "a name, a count and that many segment ids");
      const int count = integer(card.fields[2], w, "count");
      require(count >= 0 && static_cast<std::size_t>(count) == card.fields.size() - 3, w.file, w.item(),
              "says " + card.fields[2] + " segments but lists " + std::to_string(card.fields.size() - 3));
      std::vector<int> ids;
      for (std::size_t k = 3; k < card.fields.size(); ++k)
        ids.push_back(integer(card.fields[k], w, "segment id"));
      auto& lists = keyword == "JOINTINLET" ? deck.inlet_lists : deck.outlet_lists;
      require(lists.emplace(card.fields[1], std::make_pair(w, ids)).second, w.file, w.item(),
              keyword + " " + card.fields[1] + " is defined twice");
    } else if (keyword == "SOLVEROPTIONS") {
      require_fields(card, 9, 9,
                     "time_step save_every max_steps quadrature_points inlet_table inlet_type tolerance "
                     "formulation stabilization");
      require(!deck.solver_options, w.file, w.item(), "SOLVEROPTIONS is given twice");
      deck.solver_options = card;
    } else if (keyword == "NODE") {
      // Not kept (the vessels' geometry is their SEGMENT lengths), but svOneDSolver draws its results
      // at these points: a node that is not a place is a damaged deck.
      require_fields(card, 4, 4, "id x y z");
      integer(card.fields[1], w, "node id");
      for (std::size_t k = 2; k <= 4; ++k) number(card.fields[k], w, std::string("node ") + "xyz"[k - 2]);
    } else {
      require(kIgnored.count(keyword) == 1, w.file, w.item(), "unknown card '" + card.fields[0] + "'");
    }
  }
  return deck;
}

const Table& table_named(const Deck& deck, const std::string& name, const Where& where) {
  const auto found = deck.tables.find(name);
  require(found != deck.tables.end(), where.file, where.item(), "data table '" + name + "' is not defined");
  return found->second;
}

// The values of a LIST table of constants (the times are placeholders).
std::vector<double> table_values(const Table& table) {
  std::vector<double> values;
  for (std::size_t k = 1; k < table.numbers.size(); k += 2) values.push_back(table.numbers[k]);
  return values;
}

solver::WallParameters wall_of_material(const Material& m) {
  solver::WallParameters wall;
  wall.law = solver::WallLaw::kOlufsen;
  wall.p0_mmHg = m.p_ref_dyn_per_cm2 / kDynPerCm2PerMmHg;
  if (m.type == "OLUFSEN") {
    wall.k1_g_per_cm_s2 = m.k1;
    wall.k2_per_cm = m.k2;
    wall.k3_g_per_cm_s2 = m.k3;
  } else {  // LINEAR: a constant Eh/r0 = k1
    wall.k1_g_per_cm_s2 = 0.0;
    wall.k2_per_cm = 0.0;
    wall.k3_g_per_cm_s2 = m.k1;
  }
  return wall;
}

solver::OutletParameters outlet_of_segment(const Deck& deck, const Segment& s) {
  const Table& table = table_named(deck, s.table, s.where);
  const std::vector<double> v = table_values(table);
  solver::OutletParameters outlet;
  const std::string what = "segment " + s.name + ": " + s.bc + " table " + s.table;
  if (s.bc == "RCR") {
    require(v.size() == 3 || v.size() == 4, table.where.file, table.where.item(),
            what + " must hold Rp, C, Rd [, Pd] (dyn s/cm^5, cm^5/dyn, dyn s/cm^5, dyn/cm^2)");
    outlet.kind = solver::OutletKind::kRcr;
    outlet.r1_dyn_s_per_cm5 = v[0];
    outlet.c_cm5_per_dyn = v[1];
    outlet.r2_dyn_s_per_cm5 = v[2];
    outlet.p_venous_mmHg = v.size() == 4 ? v[3] / kDynPerCm2PerMmHg : 0.0;
  } else if (s.bc == "RESISTANCE") {
    require(v.size() == 1 || v.size() == 2, table.where.file, table.where.item(),
            what + " must hold R [, Pd] (dyn s/cm^5, dyn/cm^2)");
    outlet.kind = solver::OutletKind::kResistance;
    outlet.resistance_dyn_s_per_cm5 = v[0];
    outlet.p_venous_mmHg = v.size() == 2 ? v[1] / kDynPerCm2PerMmHg : 0.0;
  } else if (s.bc == "PRESSURE") {
    // A prescribed outlet pressure is hepaflow's resistance outlet of R = 0 to that pressure. Only a
    // constant one: every row of the table holds the same pressure.
    require(!v.empty() && std::all_of(v.begin(), v.end(), [&](double p) { return p == v.front(); }),
            table.where.file, table.where.item(),
            what +
                " must hold one constant pressure (dyn/cm^2); a time-varying outlet pressure is not "
                "supported");
    outlet.kind = solver::OutletKind::kResistance;
    outlet.resistance_dyn_s_per_cm5 = 0.0;
    outlet.p_venous_mmHg = v.front() / kDynPerCm2PerMmHg;
  } else {
    throw Error(s.where.file, s.where.item(),
                "segment " + s.name + ": outlet condition '" + s.bc +
                    "' is not supported at a terminal (hepaflow reads RCR, RESISTANCE and a constant "
                    "PRESSURE; a prescribed outlet flow has no hepaflow counterpart)");
  }
  try {
    outlet.check(s.where.file, s.where.item());
  } catch (const Error& e) {
    throw Error(table.where.file, table.where.item(), what + ": " + e.problem());
  }
  return outlet;
}

bool same_outlet(const solver::OutletParameters& a, const solver::OutletParameters& b) {
  return options_to_json(a) == options_to_json(b);
}

Model model_of_deck(const Deck& deck, const std::filesystem::path& file) {
  require(!deck.segments.empty(), file, "", "holds no SEGMENT card");
  require(deck.solver_options.has_value(), file, "", "holds no SOLVEROPTIONS card");
  Model model;
  model.network.name = deck.model_name.empty() ? file.stem().string() : deck.model_name;
  model.network.length_unit = LengthUnit::kCentimetre;
  std::map<int, std::size_t> index_of_id;
  for (std::size_t i = 0; i < deck.segments.size(); ++i) {
    const Segment& s = deck.segments[i];
    require(index_of_id.emplace(s.id, i).second, s.where.file, s.where.item(),
            "segment id " + std::to_string(s.id) + " is used twice");
    Vessel v;
    v.id = s.id;
    v.length = s.length_cm;
    v.radius_in = std::sqrt(s.area_in_cm2 / std::numbers::pi);
    v.radius_out = std::sqrt(s.area_out_cm2 / std::numbers::pi);
    v.extra["deck_index"] = i;
    model.network.vessels.push_back(v);
  }
  // The joints give the tree: one inlet segment, its daughters in the outlet list's order.
  for (const Card& joint : deck.joints) {
    const Where& w = joint.where;
    const auto inlets = deck.inlet_lists.find(joint.fields[3]);
    const auto outlets = deck.outlet_lists.find(joint.fields[4]);
    require(inlets != deck.inlet_lists.end(), w.file, w.item(),
            "JOINTINLET " + joint.fields[3] + " is not defined");
    require(outlets != deck.outlet_lists.end(), w.file, w.item(),
            "JOINTOUTLET " + joint.fields[4] + " is not defined");
    const std::vector<int>& in_ids = inlets->second.second;
    require(in_ids.size() == 1, w.file, w.item(),
            "joint " + joint.fields[1] + " has " + std::to_string(in_ids.size()) +
                " inlet segments; hepaflow networks are trees (exactly one)");
    require(!outlets->second.second.empty(), w.file, w.item(),
            "joint " + joint.fields[1] + " has no outlet segment");
    auto vessel = [&](int id, const Where& list_where) -> Vessel& {
      const auto found = index_of_id.find(id);
      require(found != index_of_id.end(), list_where.file, list_where.item(),
              "segment " + std::to_string(id) + " is not defined");
      return model.network.vessels[found->second];
    };
    Vessel& parent = vessel(in_ids.front(), inlets->second.first);
    require(parent.children.empty(), w.file, w.item(),
            "segment " + std::to_string(parent.id) + " is the inlet of two joints");
    for (int id : outlets->second.second) {
      Vessel& child = vessel(id, outlets->second.first);
      require(!child.parent && id != parent.id, w.file, w.item(),
              "segment " + std::to_string(id) + " is the outlet of two joints");
      child.parent = parent.id;
      parent.children.push_back(id);
    }
  }
  Network renumbered = renumber_breadth_first(model.network, file);
  std::vector<int> new_id_of_index(deck.segments.size());
  for (Vessel& v : renumbered.vessels) {
    new_id_of_index[v.extra["deck_index"].get<std::size_t>()] = v.id;
    v.extra.erase("deck_index");
  }
  model.network = renumbered;
  validate_network(model.network, file);

  // Blood, wall and profile from the root segment's material; other materials become per-vessel walls.
  const std::size_t root_index = static_cast<std::size_t>(
      std::find(new_id_of_index.begin(), new_id_of_index.end(), 0) - new_id_of_index.begin());
  auto material_of = [&](const Segment& s) -> const Material& {
    const auto found = deck.materials.find(s.material);
    require(found != deck.materials.end(), s.where.file, s.where.item(),
            "material '" + s.material + "' is not defined");
    return found->second;
  };
  const Material& root_material = material_of(deck.segments[root_index]);
  solver::SolverParameters& p = model.params;
  model.has_params = true;
  p.blood.density_g_per_cm3 = root_material.density;
  p.blood.viscosity_g_per_cm_s = root_material.viscosity;
  p.flow.profile = solver::VelocityProfile::kPowerLaw;
  p.flow.gamma = root_material.exponent;
  p.wall = wall_of_material(root_material);
  bool linear = false;
  std::vector<int> terminal_indices;
  for (std::size_t i = 0; i < deck.segments.size(); ++i) {
    const Segment& s = deck.segments[i];
    const Material& m = material_of(s);
    const int id = new_id_of_index[i];
    linear = linear || m.type == "LINEAR";
    if (m.density != root_material.density || m.viscosity != root_material.viscosity ||
        m.exponent != root_material.exponent) {
      model.notes.push_back(
          "material " + s.material + " of segment " + s.name +
          " has its own density, viscosity or profile exponent; hepaflow has one blood and one "
          "profile: those of the inlet segment's material");
    }
    const solver::WallParameters wall = wall_of_material(m);
    if (options_to_json(wall) != options_to_json(p.wall)) p.vessel_walls[id] = wall;
    if (s.loss != "NONE")
      model.notes.push_back("segment " + s.name + ": minor loss " + s.loss + " is ignored");
    if (model.network.vessels[static_cast<std::size_t>(id)].is_terminal()) {
      terminal_indices.push_back(i);
    } else if (s.bc != "NOBOUND") {
      model.notes.push_back("segment " + s.name + " is not a terminal: its outlet condition " + s.bc +
                            " is ignored");
    }
  }
  if (linear) {
    model.notes.emplace_back(
        "LINEAR materials (constant Eh/r0 = k1) are read as the olufsen wall law with k1 = 0, k3 = Eh/r0: "
        "p - p0 = (4/3) k3 (1 - sqrt(A0/A)), as svOneDSolver has computed it since November 2023 (earlier "
        "versions left out the 4/3)");
  }
  // Outlets: [outlet] is the lowest-id terminal's, the others overrides where they differ.
  std::sort(terminal_indices.begin(), terminal_indices.end(),
            [&](std::size_t a, std::size_t b) { return new_id_of_index[a] < new_id_of_index[b]; });
  for (std::size_t k = 0; k < terminal_indices.size(); ++k) {
    const std::size_t i = terminal_indices[k];
    const solver::OutletParameters outlet = outlet_of_segment(deck, deck.segments[i]);
    if (k == 0) {
      p.outlet = outlet;
    } else if (!same_outlet(outlet, p.outlet)) {
      p.terminal_outlets[new_id_of_index[i]] = outlet;
    }
  }

  // The inlet: a FLOW table, one period long (svOneDSolver repeats nothing; its last time is taken as T).
  const Card& options = *deck.solver_options;
  const Where& w = options.where;
  require(upper(options.fields[6]) == "FLOW", w.file, w.item(),
          "inlet condition '" + options.fields[6] +
              "' is not supported (hepaflow prescribes the inlet flow: FLOW)");
  const Table& inflow_table = table_named(deck, options.fields[5], w);
  solver::InflowSamples inflow;
  for (std::size_t k = 0; k + 1 < inflow_table.numbers.size(); k += 2) {
    inflow.t_s.push_back(inflow_table.numbers[k]);
    inflow.q_ml_per_s.push_back(inflow_table.numbers[k + 1]);
  }
  const Where& tw = inflow_table.where;
  require(inflow.t_s.size() >= 2, tw.file, tw.item(), "the inflow table needs at least two time-flow pairs");
  require(inflow.t_s.front() == 0.0, tw.file, tw.item(), "the inflow table must start at t = 0");
  for (std::size_t k = 1; k < inflow.t_s.size(); ++k) {
    require(inflow.t_s[k] > inflow.t_s[k - 1], tw.file, tw.item(), "the inflow table's times must increase");
  }
  p.flow.period_s = inflow.t_s.back();
  model.inflow = inflow;
  const double dt = number(options.fields[1], w, "time step");
  const double n_steps = number(options.fields[3], w, "maximum number of steps");
  std::ostringstream run;
  run << "svOneDSolver's time step " << dt << " s, " << n_steps << " steps ("
      << dt * n_steps / p.flow.period_s << " periods of T = " << p.flow.period_s
      << " s, the inflow table's length), element counts, quadrature, formulation and stabilization are not "
         "kept: "
         "hepaflow chooses its step by [numerics].cfl and runs to periodicity";
  model.notes.push_back(run.str());
  model.notes.push_back(
      "the velocity profile is svOneDSolver's power law u ~ 1 - (r/R)^n with gamma = n = " +
      exact_number(p.flow.gamma) +
      "; hepaflow keeps the flat-profile momentum flux (alpha = 1) where svOneDSolver uses " +
      "1 + 1/(n + 1)");
  model.notes.emplace_back(
      "NODE coordinates and segment names are not kept (the vessels have no centerline points)");
  p.check(file);
  return model;
}

Model read_svonedsolver(const std::filesystem::path& input) {
  require(!std::filesystem::is_directory(input), input, "",
          "expected an svOneDSolver input deck (a .in file)");
  return model_of_deck(read_deck(input), input);
}

// --- writing ---------------------------------------------------------------------------------------

std::string name_without_spaces(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' ? c : '_';
  return out.empty() ? "hepaflow" : out;
}

// Node coordinates, cm: the centerline's ends where the network has points, else a drawing that
// spreads the daughters of each joint (svOneDSolver draws its VTK output from them).
std::vector<std::array<double, 3>> node_positions(const Network& network) {
  std::vector<std::array<double, 3>> nodes(network.vessels.size() + 1);
  std::vector<std::array<double, 3>> direction(network.vessels.size(), {0.0, 0.0, -1.0});
  for (const Vessel& v : network.vessels) {
    const std::array<double, 3> start = v.parent ? nodes[static_cast<std::size_t>(*v.parent) + 1] : nodes[0];
    std::array<double, 3> end{};
    if (!v.points.empty()) {
      if (!v.parent) nodes[0] = v.points.front().position;
      end = v.points.back().position;
    } else {
      const std::array<double, 3>& d = direction[static_cast<std::size_t>(v.id)];
      for (int a = 0; a < 3; ++a) end[a] = start[a] + v.length * d[a];
    }
    nodes[static_cast<std::size_t>(v.id) + 1] = end;
    const std::size_t n = v.children.size();
    for (std::size_t k = 0; k < n; ++k) {
      const double angle = (static_cast<double>(k) - 0.5 * static_cast<double>(n - 1)) * 0.6;
      const std::array<double, 3>& d = direction[static_cast<std::size_t>(v.id)];
      direction[static_cast<std::size_t>(v.children[k])] = {d[0] * std::cos(angle) - d[2] * std::sin(angle),
                                                            0.0,
                                                            d[0] * std::sin(angle) + d[2] * std::cos(angle)};
    }
  }
  return nodes;
}

std::string material_card(const std::string& name, const solver::WallParameters& wall,
                          const solver::SolverParameters& p, double r0_cm, std::vector<std::string>& notes,
                          const std::string& whose) {
  std::ostringstream card;
  const double exponent = p.flow.gamma;
  card << "MATERIAL " << name << ' ';
  const std::string common = exact_number(p.blood.density_g_per_cm3) + ' ' +
                             exact_number(p.blood.viscosity_g_per_cm_s) + ' ' +
                             exact_number(wall.p0_mmHg * kDynPerCm2PerMmHg) + ' ' + exact_number(exponent);
  if (wall.law == solver::WallLaw::kOlufsen) {
    card << "OLUFSEN " << common << ' ' << exact_number(wall.k1_g_per_cm_s2) << ' '
         << exact_number(wall.k2_per_cm) << ' ' << exact_number(wall.k3_g_per_cm_s2);
  } else {
    const double ehr = wall.young_modulus_g_per_cm_s2 * wall.thickness_cm / r0_cm;
    card << "LINEAR " << common << ' ' << exact_number(ehr);
    notes.push_back(
        whose +
        ": the sqrt_area wall law is written as a LINEAR material with Eh/r0 at the mean radius r0 = " +
        exact_number(r0_cm) +
        " cm (same compliance at A0, a different curve away from it: svOneDSolver has no sqrt(A) law)");
  }
  return card.str();
}

std::vector<std::filesystem::path> write_svonedsolver(const Model& model,
                                                      const std::filesystem::path& output_dir,
                                                      std::vector<std::string>& notes) {
  require(model.inflow.has_value(),
          "convert --to svonedsolver: the input carries no inflow; give one with --inflow");
  const Network network = convert_length_unit(model.network, LengthUnit::kCentimetre);
  const solver::SolverParameters& p = model.params;
  const std::string name = name_without_spaces(network.name);
  std::vector<std::string> deck_notes;
  std::ostringstream cards;

  // Materials: one for [wall], one per vessel override; a sqrt_area wall needs one per vessel.
  std::map<int, std::string> material_of_vessel;
  std::ostringstream materials;
  bool base_written = false;
  for (const Vessel& v : network.vessels) {
    const solver::WallParameters& wall = p.wall_of(v.id);
    const bool own = p.vessel_walls.count(v.id) == 1 || wall.law == solver::WallLaw::kSqrtArea;
    material_of_vessel[v.id] = own ? "MAT_V" + std::to_string(v.id) : "MAT0";
    if (!own && base_written) continue;
    base_written = base_written || !own;
    materials << material_card(material_of_vessel[v.id], wall, p, 0.5 * (v.radius_in + v.radius_out),
                               deck_notes, "vessel " + std::to_string(v.id))
              << '\n';
  }
  if (p.flow.profile == solver::VelocityProfile::kStokes) {
    deck_notes.push_back(
        "svOneDSolver has power-law velocity profiles only: the stokes profile is written as the "
        "exponent gamma = " +
        exact_number(p.flow.gamma));
  }

  const std::vector<std::array<double, 3>> nodes = node_positions(network);
  cards << "MODEL " << name
        << "\n\n# NODE id x y z (cm): node 0 is the inlet, node k+1 the outlet of segment k\n";
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    cards << "NODE " << k << ' ' << exact_number(nodes[k][0]) << ' ' << exact_number(nodes[k][1]) << ' '
          << exact_number(nodes[k][2]) << '\n';
  }
  if (network.vessels.front().points.empty())
    deck_notes.emplace_back("NODE coordinates are a drawing (the network has no centerline points)");
  cards << "\n# JOINT name node inlet_list outlet_list, one per branching vessel\n";
  for (const Vessel& v : network.vessels) {
    if (v.is_terminal()) continue;
    const std::string id = std::to_string(v.id);
    cards << "JOINT J" << id << ' ' << v.id + 1 << " IN" << id << " OUT" << id << '\n';
    cards << "JOINTINLET IN" << id << " 1 " << id << '\n';
    cards << "JOINTOUTLET OUT" << id << ' ' << v.children.size();
    for (int child : v.children) cards << ' ' << child;
    cards << '\n';
  }
  cards << "\n# SEGMENT name id length(cm) elements in_node out_node area_in(cm^2) area_out(cm^2) flow "
           "material "
           "loss angle upstream branch bc table\n";
  std::ostringstream tables;
  for (const Vessel& v : network.vessels) {
    const int n_elements = std::max(1, static_cast<int>(std::lround(v.length * p.numerics.points_per_cm)));
    std::string bc = "NOBOUND";
    std::string table = "NONE";
    if (v.is_terminal()) {
      const solver::OutletParameters& outlet = p.outlet_of(v.id);
      table = "OUTLET" + std::to_string(v.id);
      tables << "DATATABLE " << table << " LIST\n";
      switch (outlet.kind) {
        case solver::OutletKind::kRcr:
          bc = "RCR";
          tables << "0.0 " << exact_number(outlet.r1_dyn_s_per_cm5) << "\n0.0 "
                 << exact_number(outlet.c_cm5_per_dyn) << "\n0.0 " << exact_number(outlet.r2_dyn_s_per_cm5)
                 << '\n';
          break;
        case solver::OutletKind::kResistance:
          if (outlet.resistance_dyn_s_per_cm5 == 0.0) {  // a prescribed pressure: the table below holds it
            bc = "PRESSURE";
            break;
          }
          bc = "RESISTANCE";
          tables << "0.0 " << exact_number(outlet.resistance_dyn_s_per_cm5) << '\n';
          break;
        case solver::OutletKind::kStructuredTree: {
          bc = "RESISTANCE";
          const double r = solver::outlet_steady_resistance(outlet, p, v.radius_out);
          tables << "0.0 " << exact_number(r) << '\n';
          deck_notes.push_back("terminal " + std::to_string(v.id) +
                               ": the structured tree is written as its steady (zero-frequency) resistance " +
                               exact_number(r) +
                               " dyn s/cm^5 to its reference pressure; its wave reflections are lost");
          break;
        }
      }
      const double p_distal = solver::outlet_reference_pressure(outlet, p);
      if (p_distal != 0.0 || bc == "PRESSURE") tables << "0.0 " << exact_number(p_distal) << '\n';
      tables << "ENDDATATABLE\n\n";
    }
    cards << "SEGMENT seg" << v.id << ' ' << v.id << ' ' << exact_number(v.length) << ' ' << n_elements << ' '
          << (v.parent ? *v.parent + 1 : 0) << ' ' << v.id + 1 << ' '
          << exact_number(std::numbers::pi * v.radius_in * v.radius_in) << ' '
          << exact_number(std::numbers::pi * v.radius_out * v.radius_out) << " 0.0 "
          << material_of_vessel[v.id] << " NONE 0.0 0 0 " << bc << ' ' << table << '\n';
  }

  // The inflow, one period; hepaflow wraps from the last sample to the first at T, so that sample is added.
  solver::InflowSamples inflow = *model.inflow;
  const double period = p.flow.period_s;
  if (inflow.t_s.back() < period) {
    inflow.t_s.push_back(period);
    inflow.q_ml_per_s.push_back(inflow.q_ml_per_s.front());
    deck_notes.push_back("the inflow table gets a last row at T = " + exact_number(period) +
                         " s repeating the first flow (hepaflow's wrap)");
  }
  tables << "# inflow: t (s), q (mL/s), one period\nDATATABLE INFLOW LIST\n";
  for (std::size_t k = 0; k < inflow.t_s.size(); ++k) {
    tables << exact_number(inflow.t_s[k]) << ' ' << exact_number(inflow.q_ml_per_s[k]) << '\n';
  }
  tables << "ENDDATATABLE\n";
  constexpr int kStepsPerPeriod = 1000;
  constexpr int kPeriods = 5;
  deck_notes.push_back("SOLVEROPTIONS: time step T/" + std::to_string(kStepsPerPeriod) + ", " +
                       std::to_string(kPeriods) +
                       " periods, saved every 10 steps (hepaflow's own step is CFL-chosen)");
  if (p.numerics.junction_pressure == solver::JunctionPressure::kTotal) {
    deck_notes.emplace_back(
        "junctions conserve total pressure in hepaflow ([numerics].junction_pressure); svOneDSolver's "
        "joints impose one static pressure");
  }

  std::ostringstream deck;
  deck << "# svOneDSolver input deck written by hepaflow convert (docs/interop.md). UNITS IN CGS: cm, g, s,\n"
          "# dyn/cm^2, mL/s; resistances dyn s/cm^5, compliances cm^5/dyn.\n";
  for (const std::string& note : deck_notes) deck << "# note: " << note << '\n';
  deck << '\n'
       << cards.str() << "\n# MATERIAL name type density viscosity p_ref(dyn/cm^2) exponent k1 [k2 k3]\n"
       << materials.str() << "\n# outlets: RCR tables Rp C Rd [Pd]; RESISTANCE tables R [Pd]\n"
       << tables.str()
       << "\n# SOLVEROPTIONS dt save_every max_steps quadrature inlet_table inlet_type tolerance "
          "formulation stabilization\n"
       << "SOLVEROPTIONS " << exact_number(period / kStepsPerPeriod) << " 10 " << kStepsPerPeriod * kPeriods
       << " 2 INFLOW FLOW 1.0e-8 1 1\n\nOUTPUT TEXT\n";
  const std::filesystem::path file = output_dir / (name + ".in");
  write_text_atomically(file, deck.str());
  for (const std::string& note : deck_notes) notes.push_back(note);
  return {file};
}

}  // namespace

Format svonedsolver_format() {
  return {"svonedsolver", "an svOneDSolver input deck (.in, CGS; export: DIR/<model>.in)", read_svonedsolver,
          write_svonedsolver};
}

}  // namespace hepaflow::interop
