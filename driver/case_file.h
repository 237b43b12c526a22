// The case file (`case.toml`): the inputs of one study and every stage's options, as `hepaflow run`
// reads it. Stage sections are kept as TOML tables and read by each stage's own option struct
// (pipeline/options.h), so a key is declared once, by the stage that uses it.
//
//   [case]      name = "phantom-demo"            workspace = "workspace" (relative to the case file)
//   [input]     exactly one entry point:
//               ct = "ct.nii.gz"  |  label_map = "labels.nii.gz" (or ["vessels.nii.gz", "liver.nii.gz"]) |
//               surfaces = { portal_vein = "pv.stl", ... }  |  centerlines = { ... }  |
//               networks = { portal_vein = "pv.network.json", ... }
//   [networks]  names = ["portal_vein", "hepatic_artery"]   (the trees the case builds and solves)
//   [segment] [centerlines] [graph] [solve] [perfuse]        options of each stage
//   [centerlines.<network>] [graph.<network>]               per-network options (e.g. inlet seed)
//   [[scenario]] name = "dorv", height_cm = 154.3, weight_kg = 59.6 (optional: allometric scaling),
//               [scenario.<network>] params = "...toml", inflow = "...csv", period_s = T (optional)
//               tissue = "tissue.ply" (optional: liver tissue points when the entry is not a CT)
//   [[kl]]      a = "dorv", b = "healthy_hlhs"              (perfusion comparisons, D_KL(a‖b))
//   [report]    what the report shows (e.g. wss_vessels = { portal_vein = [0, 54] })
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <toml.hpp>
#include <vector>

namespace hepaflow {

enum class EntryPoint { kCt, kLabelMap, kSurfaces, kCenterlines, kNetworks };
const char* entry_point_name(EntryPoint entry);

struct ScenarioNetwork {
  std::filesystem::path params;    // solver parameter file (TOML)
  std::filesystem::path inflow;    // inflow waveform (CSV t_s,q_ml_per_s)
  std::optional<double> period_s;  // cardiac period overriding the parameter file's (the inflow's own)
  // Targets and free parameters (docs/inference.md): when set, `run` calibrates params to them first
  // and the scenario is solved with the calibrated file.
  std::filesystem::path targets;
};

struct Scenario {
  std::string name;
  std::optional<double> height_cm;  // with weight_kg: scale the networks to this patient
  std::optional<double> weight_kg;
  std::map<std::string, ScenarioNetwork> networks;  // by network name
};

struct KlComparison {
  std::string a;  // the "true" distribution
  std::string b;
};

struct CaseFile {
  std::filesystem::path file;      // the case file itself
  std::filesystem::path base_dir;  // its folder: relative paths are taken from here
  std::string name;
  std::filesystem::path workspace;
  EntryPoint entry = EntryPoint::kCt;
  std::vector<std::filesystem::path> volumes;                // ct or label_map (label maps: one or more)
  std::map<std::string, std::filesystem::path> per_network;  // surfaces, centerlines or networks
  std::filesystem::path tissue;  // tissue points given with the input (else segment's tissue.ply)
  std::vector<std::string> network_names;
  std::vector<Scenario> scenarios;
  std::vector<KlComparison> kl;
  toml::value root;  // the whole file, for the stage sections

  // The stage section `stage` (empty table when absent) and its per-network sub-table.
  const toml::table& section(const std::string& stage) const;
  const toml::table& network_section(const std::string& stage, const std::string& network) const;
  // `section(stage)` without the per-network sub-tables (what the stage's own option struct reads).
  toml::table stage_options(const std::string& stage) const;
};

// Reads and validates the case: unknown top-level sections and keys, a missing or double entry
// point, scenarios naming unknown networks, missing files, unknown scenarios in [[kl]] are Errors
// naming the case file and the item.
CaseFile read_case_file(const std::filesystem::path& file);

}  // namespace hepaflow
