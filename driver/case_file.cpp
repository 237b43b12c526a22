#include "driver/case_file.h"

#include <algorithm>
#include <cctype>
#include <set>

#include "driver/stages.h"
#include "pipeline/error.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

std::string list_of(const std::set<std::string>& names) {
  std::string text;
  for (const auto& name : names) text += (text.empty() ? "" : ", ") + name;
  return text;
}

std::string string_at(const toml::table& table, const std::string& key, const std::filesystem::path& file,
                      const std::string& item) {
  const auto found = table.find(key);
  require(found != table.end(), file, item, "missing key '" + key + "'");
  require(found->second.is_string(), file, item + "." + key, "must be a string");
  return found->second.as_string().str;
}

std::filesystem::path existing_path(const std::string& text, const CaseFile& c, const std::string& item) {
  std::filesystem::path path = text;
  if (path.is_relative()) path = c.base_dir / path;
  require(std::filesystem::exists(path), c.file, item, "no such file: " + path.string());
  return path.lexically_normal();
}

// A path that must name a file (a parameter, inflow or targets file): a folder there fails only when
// its task runs, naming the folder but not the case file that put it there.
std::filesystem::path existing_file(const std::string& text, const CaseFile& c, const std::string& item) {
  std::filesystem::path path = existing_path(text, c, item);
  require(!std::filesystem::is_directory(path), c.file, item, "is a folder, not a file: " + path.string());
  return path;
}

std::optional<double> optional_number(const toml::table& table, const std::string& key,
                                      const std::filesystem::path& file, const std::string& item) {
  const auto found = table.find(key);
  if (found == table.end()) return std::nullopt;
  require(found->second.is_floating() || found->second.is_integer(), file, item + "." + key,
          "must be a number");
  const double value = found->second.is_integer() ? static_cast<double>(found->second.as_integer())
                                                  : found->second.as_floating();
  require(value > 0.0, file, item + "." + key, "must be positive");
  return value;
}

void read_entry_point(CaseFile& c, const toml::table& input) {
  require_known_keys(input, {"ct", "label_map", "surfaces", "centerlines", "networks", "tissue"}, c.file,
                     "input");
  if (input.count("tissue")) {
    require(input.at("tissue").is_string(), c.file, "input.tissue", "must be a file path");
    c.tissue = existing_path(input.at("tissue").as_string().str, c, "input.tissue");
  }
  const std::size_t n_entries = input.size() - (input.count("tissue") ? 1 : 0);
  require(n_entries == 1, c.file, "input",
          "name exactly one entry point (ct, label_map, surfaces, centerlines or networks); found " +
              std::to_string(n_entries));
  auto entry = input.begin();
  if (entry->first == "tissue") ++entry;
  const auto& [key, value] = *entry;
  if (key == "ct" || key == "label_map") {
    c.entry = key == "ct" ? EntryPoint::kCt : EntryPoint::kLabelMap;
    if (value.is_array() && key == "label_map") {
      // Several label maps (a liver and its vessels apart): [[segment.structures]] say which with input = K.
      std::size_t k = 0;
      for (const toml::value& path : value.as_array()) {
        const std::string item = "input.label_map[" + std::to_string(k++) + "]";
        require(path.is_string(), c.file, item, "must be a file path");
        c.volumes.push_back(existing_path(path.as_string().str, c, item));
      }
      require(!c.volumes.empty(), c.file, "input.label_map", "names no file");
      return;
    }
    require(value.is_string(), c.file, "input." + key,
            key == "ct" ? "must be a file path" : "must be a file path or an array of them");
    c.volumes = {existing_path(value.as_string().str, c, "input." + key)};
    return;
  }
  c.entry = key == "surfaces"      ? EntryPoint::kSurfaces
            : key == "centerlines" ? EntryPoint::kCenterlines
                                   : EntryPoint::kNetworks;
  require(value.is_table(), c.file, "input." + key, "must be a table {network = \"file\", ...}");
  for (const auto& [network, path] : value.as_table()) {
    std::string item = "input.";
    item += key;
    item += '.';
    item += network;
    require(path.is_string(), c.file, item, "must be a file path");
    c.per_network[network] = existing_path(path.as_string().str, c, item);
  }
}

// Names become folder and file names in the workspace (solve/<scenario>/<network>/): a name that is a
// path ("../../x", "/tmp/x") would write outside it.
void require_plain_name(const std::string& name, const std::filesystem::path& file, const std::string& item) {
  const bool plain =
      !name.empty() && name.size() <= 100 && std::isalnum(static_cast<unsigned char>(name[0])) &&
      std::all_of(name.begin(), name.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
      });
  require(plain, file, item,
          "'" + name +
              "' is not a plain name: use letters, digits, '_', '-' and '.', starting with a letter or digit "
              "(it names folders in the workspace)");
}

bool seen_scenario(const CaseFile& c, const std::string& name) {
  return std::any_of(c.scenarios.begin(), c.scenarios.end(),
                     [&](const Scenario& scenario) { return scenario.name == name; });
}

}  // namespace

const char* entry_point_name(EntryPoint entry) {
  switch (entry) {
    case EntryPoint::kCt:
      return "ct";
    case EntryPoint::kLabelMap:
      return "label_map";
    case EntryPoint::kSurfaces:
      return "surfaces";
    case EntryPoint::kCenterlines:
      return "centerlines";
    case EntryPoint::kNetworks:
      return "networks";
  }
  return "?";
}

const toml::table& CaseFile::section(const std::string& stage) const {
  return toml_section(root.as_table(), stage, file);
}

const toml::table& CaseFile::network_section(const std::string& stage, const std::string& network) const {
  return toml_section(section(stage), network, file);
}

toml::table CaseFile::stage_options(const std::string& stage) const {
  toml::table options = section(stage);
  for (const auto& network : network_names) options.erase(network);
  return options;
}

CaseFile read_case_file(const std::filesystem::path& file) {
  CaseFile c;
  c.file = file;
  c.base_dir = file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path();
  c.root = parse_toml_file(file);
  const toml::table& root = c.root.as_table();
  std::set<std::string> known = {"case", "input", "networks", "scenario", "kl"};
  for (const PipelineStage& stage : pipeline_stages()) known.emplace(stage.name);
  require_known_keys(root, known, file, "");

  const toml::table& header = toml_section(root, "case", file);
  require_known_keys(header, {"name", "workspace"}, file, "case");
  c.name = header.count("name") ? string_at(header, "name", file, "case") : file.stem().string();
  const std::string workspace =
      header.count("workspace") ? string_at(header, "workspace", file, "case") : "workspace";
  c.workspace = std::filesystem::path(workspace).is_relative() ? c.base_dir / workspace
                                                               : std::filesystem::path(workspace);
  c.workspace = c.workspace.lexically_normal();

  read_entry_point(c, toml_section(root, "input", file));

  const toml::table& networks = toml_section(root, "networks", file);
  require_known_keys(networks, {"names"}, file, "networks");
  if (networks.count("names")) {
    require(networks.at("names").is_array(), file, "networks.names", "must be an array of names");
    for (const auto& name : networks.at("names").as_array()) {
      require(name.is_string(), file, "networks.names", "must be an array of names");
      require_plain_name(name.as_string().str, file, "networks.names");
      c.network_names.push_back(name.as_string().str);
    }
  } else {
    for (const auto& [name, path] : c.per_network) {
      require_plain_name(name, file, "input." + std::string(entry_point_name(c.entry)));
      c.network_names.push_back(name);
    }
  }
  require(!c.network_names.empty(), file, "networks.names", "the case names no network");
  for (const auto& [name, path] : c.per_network) {
    require(std::find(c.network_names.begin(), c.network_names.end(), name) != c.network_names.end(), file,
            "input." + std::string(entry_point_name(c.entry)) + "." + name, "is not in networks.names");
  }
  // Surfaces, centerlines and networks are given per network: each network the case builds needs one.
  if (c.entry != EntryPoint::kCt && c.entry != EntryPoint::kLabelMap) {
    for (const std::string& name : c.network_names) {
      require(c.per_network.count(name) > 0, file, "input." + std::string(entry_point_name(c.entry)),
              "names no file for network '" + name + "' of networks.names");
    }
  }

  const std::set<std::string> network_set(c.network_names.begin(), c.network_names.end());
  if (root.count("scenario")) {
    require(root.at("scenario").is_array(), file, "scenario", "must be an array of tables ([[scenario]])");
    std::set<std::string> seen;
    for (const auto& entry : root.at("scenario").as_array()) {
      require(entry.is_table(), file, "scenario", "must be an array of tables ([[scenario]])");
      const toml::table& table = entry.as_table();
      Scenario scenario;
      scenario.name = string_at(table, "name", file, "scenario");
      require_plain_name(scenario.name, file, "scenario.name");
      const std::string item = "scenario " + scenario.name;
      require(seen.insert(scenario.name).second, file, item, "named twice");
      scenario.height_cm = optional_number(table, "height_cm", file, item);
      scenario.weight_kg = optional_number(table, "weight_kg", file, item);
      require(scenario.height_cm.has_value() == scenario.weight_kg.has_value(), file, item,
              "give both height_cm and weight_kg, or neither");
      for (const auto& [key, value] : table) {
        if (key == "name" || key == "height_cm" || key == "weight_kg") continue;
        std::string key_item = item;
        key_item += '.';
        key_item += key;
        require(
            network_set.count(key) > 0, file, key_item,
            "unknown key (expected name, height_cm, weight_kg or a network: " + list_of(network_set) + ")");
        require(value.is_table(), file, key_item, "must be a table {params = ..., inflow = ...}");
        require_known_keys(value.as_table(), {"params", "inflow", "period_s", "targets"}, file, key_item);
        ScenarioNetwork sn;
        sn.params =
            existing_file(string_at(value.as_table(), "params", file, key_item), c, key_item + ".params");
        sn.inflow =
            existing_file(string_at(value.as_table(), "inflow", file, key_item), c, key_item + ".inflow");
        sn.period_s = optional_number(value.as_table(), "period_s", file, key_item);
        if (value.as_table().count("targets") != 0) {
          sn.targets =
              existing_file(string_at(value.as_table(), "targets", file, key_item), c, key_item + ".targets");
        }
        scenario.networks[key] = sn;
      }
      require(!scenario.networks.empty(), file, item, "names no network to solve");
      c.scenarios.push_back(std::move(scenario));
    }
  }

  if (root.count("kl")) {
    require(root.at("kl").is_array(), file, "kl", "must be an array of tables ([[kl]])");
    for (const auto& entry : root.at("kl").as_array()) {
      require(entry.is_table(), file, "kl", "must be an array of tables ([[kl]])");
      require_known_keys(entry.as_table(), {"a", "b"}, file, "kl");
      KlComparison comparison{string_at(entry.as_table(), "a", file, "kl"),
                              string_at(entry.as_table(), "b", file, "kl")};
      for (const auto& name : {comparison.a, comparison.b}) {
        require(seen_scenario(c, name), file, "kl " + comparison.a + " vs " + comparison.b,
                "unknown scenario '" + name + "'");
      }
      c.kl.push_back(comparison);
    }
  }
  return c;
}

}  // namespace hepaflow
