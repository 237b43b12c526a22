#include "graph/network.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <map>
#include <set>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"

namespace hepaflow {
namespace {

constexpr int kFormatVersion = 1;
constexpr const char* kFormatName = "hepaflow-network";

std::string vessel_item(int id) { return "vessel " + std::to_string(id); }

LengthUnit parse_length_unit(const std::string& name, const std::filesystem::path& file) {
  const auto units = enum_names(LengthUnit{});
  std::string expected;
  for (std::size_t i = 0; i < units.size(); ++i) {
    if (name == units[i].second) return units[i].first;
    expected += (i == 0 ? "" : i + 1 == units.size() ? " or " : ", ") + std::string(units[i].second);
  }
  throw Error(file, "length_unit", "unknown unit '" + name + "' (expected " + expected + ")");
}

bool positive_finite(double value) { return std::isfinite(value) && value > 0.0; }

// Deeper JSON is refused while parsing: copying or printing a value recurses once per level, and a
// network file needs five (file, vessels, vessel, points, point); extra keys get the rest.
constexpr int kMaxJsonDepth = 256;

// A short excerpt of a JSON value for a message.
std::string json_excerpt(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > 40) text.replace(37, std::string::npos, "...");
  return text;
}

// An integer field (an id, a version) that fits an int. A float is refused rather than truncated
// (3.5 is no id) and a larger integer rather than wrapped.
int json_int(const nlohmann::json& value, const std::filesystem::path& file, const std::string& item,
             const std::string& what) {
  const bool fits = value.is_number_unsigned() ? value.get<std::uint64_t>() <= std::uint64_t{INT_MAX}
                    : value.is_number_integer()
                        ? value.get<std::int64_t>() >= INT_MIN && value.get<std::int64_t>() <= INT_MAX
                        : false;
  require(fits, file, item, what + " must be an integer (got " + json_excerpt(value) + ")");
  return value.get<int>();
}

// The string `key` of `json`, or `fallback` when absent.
std::string json_string(const nlohmann::json& json, const std::string& key, const std::string& fallback,
                        const std::filesystem::path& file) {
  const auto found = json.find(key);
  if (found == json.end()) return fallback;
  require(found->is_string(), file, key, "must be a string (got " + json_excerpt(*found) + ")");
  return found->get<std::string>();
}

}  // namespace

const char* length_unit_name(LengthUnit unit) {
  for (const auto& [value, name] : enum_names(LengthUnit{})) {
    if (value == unit) return name;
  }
  return "?";
}

double metres_per(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMillimetre:
      return 1e-3;
    case LengthUnit::kCentimetre:
      return 1e-2;
    case LengthUnit::kMetre:
      return 1.0;
  }
  return 1.0;
}

std::vector<int> Network::terminal_ids() const {
  std::vector<int> ids;
  for (const Vessel& vessel : vessels) {
    if (vessel.is_terminal()) ids.push_back(vessel.id);
  }
  return ids;
}

std::optional<CenterlinePoint> Network::outlet_point(int vessel_id) const {
  const Vessel& vessel = vessels.at(static_cast<std::size_t>(vessel_id));
  if (vessel.points.empty()) return std::nullopt;
  return vessel.points.back();
}

namespace {

// No blood vessel is longer than 10 m or has a radius above 1 m, whatever the unit: a larger value is
// a unit mistake or a damaged file, which would otherwise only fail later, in the solver, as a grid too
// large to allocate.
void require_vessel_size(const Vessel& v, LengthUnit unit, const std::filesystem::path& file,
                         const std::string& item) {
  constexpr double kLongestM = 10.0, kWidestRadiusM = 1.0;
  const double m = metres_per(unit);
  const std::string unit_name = length_unit_name(unit);
  const auto text = [](double x) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.4g", x);
    return std::string(buffer);
  };
  require(!(v.length * m > kLongestM), file, item,
          "length " + text(v.length) + " " + unit_name +
              " is over 10 m: no blood vessel is (wrong length_unit?)");
  for (const double r : {v.radius_in, v.radius_out}) {
    require(!(r * m > kWidestRadiusM), file, item,
            "radius " + text(r) + " " + unit_name + " is over 1 m: no blood vessel is (wrong length_unit?)");
  }
}

}  // namespace

void validate_network(const Network& network, const std::filesystem::path& file) {
  const int n_vessels = static_cast<int>(network.vessels.size());
  require(n_vessels > 0, file, "vessels", "the network has no vessels");
  require(network.frame == "LPS", file, "frame", "unknown frame '" + network.frame + "' (expected LPS)");
  for (int i = 0; i < n_vessels; ++i) {
    const Vessel& v = network.vessels[static_cast<std::size_t>(i)];
    require(v.id == i, file, "vessel at position " + std::to_string(i),
            "has id " + std::to_string(v.id) + "; ids must be 0, 1, 2, ... in file order");
  }
  int n_roots = 0;
  for (const Vessel& v : network.vessels) {
    const std::string item = vessel_item(v.id);
    if (!v.parent) {
      ++n_roots;
      require(v.id == 0, file, item, "has no parent, but only vessel 0 (the root) may have none");
    } else {
      const int parent = *v.parent;
      require(parent >= 0 && parent < n_vessels, file, item,
              "parent " + std::to_string(parent) + " does not exist");
      require(parent != v.id, file, item, "is its own parent (a cycle)");
    }
    for (int child : v.children) {
      require(child >= 0 && child < n_vessels, file, item,
              "child " + std::to_string(child) + " does not exist");
    }
    require(positive_finite(v.length), file, item,
            "length must be positive (got " + std::to_string(v.length) + ")");
    require_vessel_size(v, network.length_unit, file, item);
    require(positive_finite(v.radius_in), file, item,
            "radius_in must be positive (got " + std::to_string(v.radius_in) + ")");
    require(positive_finite(v.radius_out), file, item,
            "radius_out must be positive (got " + std::to_string(v.radius_out) + ")");
    require(std::isfinite(v.radius_sd) && v.radius_sd >= 0.0, file, item,
            "radius_sd must be zero or positive (got " + std::to_string(v.radius_sd) + ")");
    for (std::size_t p = 0; p < v.points.size(); ++p) {
      const auto& point = v.points[p];
      const bool finite = std::isfinite(point.position[0]) && std::isfinite(point.position[1]) &&
                          std::isfinite(point.position[2]) && std::isfinite(point.radius);
      require(finite && point.radius > 0.0, file, item + ", point " + std::to_string(p),
              "must have finite coordinates and a positive radius");
    }
  }
  // Parent and child links must agree; checked after every vessel's own fields so that the message
  // names the vessel whose link is wrong, not its neighbour.
  for (const Vessel& v : network.vessels) {
    if (v.parent) {
      const auto& siblings = network.vessels[static_cast<std::size_t>(*v.parent)].children;
      require(std::find(siblings.begin(), siblings.end(), v.id) != siblings.end(), file, vessel_item(v.id),
              "names parent " + std::to_string(*v.parent) + ", which does not list it as a child");
    }
  }
  for (const Vessel& v : network.vessels) {
    for (int child : v.children) {
      const Vessel& c = network.vessels[static_cast<std::size_t>(child)];
      require(c.parent && *c.parent == v.id, file, vessel_item(v.id),
              "lists child " + std::to_string(child) + ", whose parent is not " + std::to_string(v.id));
    }
  }
  require(n_roots == 1, file, "vessels",
          "the network has " + std::to_string(n_roots) + " roots; exactly one (vessel 0) is allowed");

  // Every vessel reachable from the root exactly once: otherwise there is a cycle or a detached part.
  std::vector<int> n_visits(static_cast<std::size_t>(n_vessels), 0);
  std::deque<int> queue{0};
  while (!queue.empty()) {
    const int id = queue.front();
    queue.pop_front();
    if (++n_visits[static_cast<std::size_t>(id)] > 1) {
      throw Error(file, vessel_item(id), "is reached twice from the root (the vessels form a cycle)");
    }
    for (int child : network.vessels[static_cast<std::size_t>(id)].children) queue.push_back(child);
  }
  for (int id = 0; id < n_vessels; ++id) {
    require(n_visits[static_cast<std::size_t>(id)] == 1, file, vessel_item(id),
            "cannot be reached from the root (its ancestors form a cycle)");
  }
}

Network network_from_json(const nlohmann::json& json, const std::filesystem::path& file) {
  Network network;
  require(json.is_object(), file, "", "not a network file (top level is not an object)");
  require(json_string(json, "format", "", file) == kFormatName, file, "format",
          std::string("expected \"") + kFormatName + "\"");
  require(
      json.contains("version") && json_int(json["version"], file, "version", "the version") <= kFormatVersion,
      file, "version", "missing or newer than this hepaflow reads (" + std::to_string(kFormatVersion) + ")");
  require(json.contains("length_unit") && json["length_unit"].is_string(), file, "length_unit",
          "missing (expected \"mm\", \"cm\" or \"m\")");
  network.length_unit = parse_length_unit(json["length_unit"].get<std::string>(), file);
  network.name = json_string(json, "name", "", file);
  network.frame = json_string(json, "frame", "LPS", file);
  require(json.contains("vessels") && json["vessels"].is_array(), file, "vessels", "missing or not an array");
  for (const auto& [key, value] : json.items()) {
    static const std::set<std::string> kKnown = {"format",      "version", "name",
                                                 "length_unit", "frame",   "vessels"};
    if (kKnown.count(key) == 0) network.extra[key] = value;
  }
  std::size_t position = 0;
  for (const nlohmann::json& j : json["vessels"]) {
    const std::string item = j.contains("id") && j["id"].is_number_integer()
                                 ? vessel_item(j["id"].get<int>())
                                 : "vessel at position " + std::to_string(position);
    ++position;
    try {
      Vessel v;
      v.id = json_int(j.at("id"), file, item, "id");
      if (!j.at("parent").is_null()) v.parent = json_int(j.at("parent"), file, item, "parent");
      require(j.at("children").is_array(), file, item, "children must be an array of ids");
      for (const nlohmann::json& child : j.at("children"))
        v.children.push_back(json_int(child, file, item, "a child"));
      v.length = j.at("length").get<double>();
      v.radius_in = j.at("radius_in").get<double>();
      v.radius_out = j.at("radius_out").get<double>();
      v.radius_sd = j.value("radius_sd", 0.0);
      if (j.contains("points")) {
        for (const auto& p : j["points"]) {
          require(p.is_array() && p.size() == 4, file, item, "each point must be [x, y, z, r]");
          v.points.push_back(
              {{p[0].get<double>(), p[1].get<double>(), p[2].get<double>()}, p[3].get<double>()});
        }
      }
      static const std::set<std::string> kKnownVessel = {"id",        "parent",     "children",  "length",
                                                         "radius_in", "radius_out", "radius_sd", "points"};
      for (const auto& [key, value] : j.items()) {
        if (kKnownVessel.count(key) == 0) v.extra[key] = value;
      }
      network.vessels.push_back(std::move(v));
    } catch (const nlohmann::json::exception& e) {
      throw Error(file, item, std::string("missing or malformed field: ") + e.what());
    }
  }
  validate_network(network, file);
  return network;
}

Network read_network(const std::filesystem::path& file) {
  nlohmann::json json;
  const auto limit_depth = [&file](int depth, nlohmann::json::parse_event_t event,
                                   nlohmann::json& /*value*/) {
    const bool opens = event == nlohmann::json::parse_event_t::object_start ||
                       event == nlohmann::json::parse_event_t::array_start;
    require(!opens || depth < kMaxJsonDepth, file, "",
            "nested more than " + std::to_string(kMaxJsonDepth) + " levels deep (not a network file)");
    return true;
  };
  try {
    json = nlohmann::json::parse(read_text_file(file), limit_depth);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number beyond double (1e400).
    throw Error(file, "", std::string("not valid JSON: ") + e.what());
  }
  return network_from_json(json, file);
}

nlohmann::json network_to_json(const Network& network) {
  nlohmann::json json = network.extra;
  json["format"] = kFormatName;
  json["version"] = kFormatVersion;
  json["name"] = network.name;
  json["length_unit"] = length_unit_name(network.length_unit);
  json["frame"] = network.frame;
  nlohmann::json vessels = nlohmann::json::array();
  for (const Vessel& v : network.vessels) {
    nlohmann::json j = v.extra;
    j["id"] = v.id;
    j["parent"] = v.parent ? nlohmann::json(*v.parent) : nlohmann::json(nullptr);
    j["children"] = v.children;
    j["length"] = v.length;
    j["radius_in"] = v.radius_in;
    j["radius_out"] = v.radius_out;
    j["radius_sd"] = v.radius_sd;
    nlohmann::json points = nlohmann::json::array();
    for (const auto& p : v.points) {
      points.push_back({p.position[0], p.position[1], p.position[2], p.radius});
    }
    j["points"] = points;
    vessels.push_back(std::move(j));
  }
  json["vessels"] = vessels;
  return json;
}

void write_network(const std::filesystem::path& file, const Network& network) {
  validate_network(network, file);
  write_text_atomically(file, network_to_json(network).dump(1) + "\n");
}

Network convert_length_unit(const Network& network, LengthUnit unit) {
  Network converted = network;
  const double scale = metres_per(network.length_unit) / metres_per(unit);
  converted.length_unit = unit;
  for (Vessel& v : converted.vessels) {
    v.length *= scale;
    v.radius_in *= scale;
    v.radius_out *= scale;
    v.radius_sd *= scale;
    for (auto& p : v.points) {
      for (double& coordinate : p.position) coordinate *= scale;
      p.radius *= scale;
    }
  }
  return converted;
}

Network renumber_breadth_first(const Network& network, const std::filesystem::path& file) {
  std::map<int, std::size_t> position_of_id;
  std::vector<std::size_t> roots;
  for (std::size_t i = 0; i < network.vessels.size(); ++i) {
    const Vessel& v = network.vessels[i];
    require(position_of_id.emplace(v.id, i).second, file, vessel_item(v.id), "id used twice");
    if (!v.parent) roots.push_back(i);
  }
  require(roots.size() == 1, file, "vessels",
          "the network has " + std::to_string(roots.size()) + " roots; exactly one is allowed");
  std::map<int, int> new_id_of;
  std::vector<std::size_t> order;
  std::deque<std::size_t> queue{roots.front()};
  while (!queue.empty()) {
    const std::size_t position = queue.front();
    queue.pop_front();
    const Vessel& v = network.vessels[position];
    require(new_id_of.emplace(v.id, static_cast<int>(order.size())).second, file, vessel_item(v.id),
            "is reached twice from the root (the vessels form a cycle)");
    order.push_back(position);
    for (int child : v.children) {
      const auto found = position_of_id.find(child);
      require(found != position_of_id.end(), file, vessel_item(v.id),
              "child " + std::to_string(child) + " does not exist");
      queue.push_back(found->second);
    }
  }
  require(order.size() == network.vessels.size(), file, "vessels",
          "some vessels cannot be reached from the root");
  Network renumbered = network;
  renumbered.vessels.clear();
  for (std::size_t position : order) {
    Vessel v = network.vessels[position];
    v.id = new_id_of.at(v.id);
    if (v.parent) v.parent = new_id_of.at(*v.parent);
    for (int& child : v.children) child = new_id_of.at(child);
    renumbered.vessels.push_back(std::move(v));
  }
  return renumbered;
}

}  // namespace hepaflow
