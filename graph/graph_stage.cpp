#include "graph/graph_stage.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "graph/centerline_io.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

constexpr const char* kNetworkSuffix = ".network.json";

std::string network_stem(const std::filesystem::path& network_file) {
  const std::string name = network_file.filename().string();
  const std::string suffix = kNetworkSuffix;
  if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
    return name.substr(0, name.size() - suffix.size());
  }
  return network_file.stem().string();
}

}  // namespace

void GraphOptions::check() const {
  tree.check();
  junctions.check();
  radii.check();
  cleaning.check();
  scaling.check();
}

GraphResult build_network(const std::vector<CenterlinePolyline>& paths, LengthUnit length_unit,
                          const GraphOptions& options, const std::filesystem::path& file) {
  options.check();
  TreeBuildOptions tree_options = options.tree;
  tree_options.max_daughters = options.junctions.max_daughters;
  BuiltTree built = build_tree(paths, length_unit, tree_options, file);
  GraphResult result;
  result.network = std::move(built.network);
  result.network.name = options.name;
  result.removals = std::move(built.removals);
  // Spurious branches are judged on the centerlines as traced, before the junction correction gives
  // the shared lumen to the parents: a narrow fork's daughter can lose much of its length to its
  // sibling there, yet it is a vessel, while a bump's centerline barely reaches past the wall.
  measure_vessels(result.network, options.radii);
  for (std::string& line : clean_network(result.network, options.cleaning, options.radii)) {
    result.removals.push_back(std::move(line));
  }
  if (options.correct_junctions) {
    CorrectedJunctions corrected = correct_and_merge_junctions(result.network, options.junctions);
    result.junction_shifts = std::move(corrected.shifts);
    for (std::string& line : corrected.merges) result.removals.push_back(std::move(line));
    measure_vessels(result.network, options.radii);
  }
  if (options.scaling.enabled()) result.network = scale_network(result.network, options.scaling);
  validate_network(result.network, file);
  return result;
}

GraphOutputs graph_output_paths(const std::filesystem::path& network_file) {
  const std::filesystem::path folder = network_file.parent_path();
  const std::string stem = network_stem(network_file);
  return {network_file, folder / (stem + ".vtp"), folder / (stem + ".vessels.csv")};
}

void write_vessel_table(const std::filesystem::path& file, const Network& network) {
  const std::string unit = length_unit_name(network.length_unit);
  std::size_t max_daughters = 0;
  for (const Vessel& v : network.vessels) max_daughters = std::max(max_daughters, v.children.size());
  CsvTable table;
  table.header = {"id", "parent", "n_daughters"};
  for (std::size_t d = 0; d < max_daughters; ++d) table.header.push_back("daughter_" + std::to_string(d + 1));
  for (const char* column : {"length_", "r_in_", "r_out_", "r_sd_"}) table.header.push_back(column + unit);
  for (const Vessel& v : network.vessels) {
    std::vector<double> row{static_cast<double>(v.id), v.parent ? static_cast<double>(*v.parent) : -1.0,
                            static_cast<double>(v.children.size())};
    for (std::size_t d = 0; d < max_daughters; ++d) {
      row.push_back(d < v.children.size() ? static_cast<double>(v.children[d]) : -1.0);
    }
    row.insert(row.end(), {v.length, v.radius_in, v.radius_out, v.radius_sd});
    table.rows.push_back(std::move(row));
  }
  write_csv(file, table,
            {"vessels of network '" + network.name + "' (hepaflow graph); lengths and radii in " + unit,
             "parent -1: the root; daughter_k -1: none"});
}

GraphResult run_graph_stage(const std::filesystem::path& centerlines_file,
                            const std::filesystem::path& network_file, const GraphOptions& options_in) {
  const auto start = std::chrono::steady_clock::now();
  GraphOptions options = options_in;
  if (options.name.empty()) options.name = network_stem(network_file);
  options.check();
  const GraphOutputs outputs = graph_output_paths(network_file);
  std::error_code ignored;
  require(!std::filesystem::equivalent(outputs.vtp, centerlines_file, ignored), outputs.vtp, "",
          "the network view would overwrite the input centerlines; write the network to another folder");

  const Centerlines centerlines = read_centerlines(centerlines_file);
  const std::vector<CenterlinePolyline> paths = paths_from_inlet(centerlines, centerlines_file);
  GraphResult result = build_network(paths, centerlines.length_unit, options, centerlines_file);

  write_network(outputs.network, result.network);
  write_network_vtp(outputs.vtp, result.network);
  write_vessel_table(outputs.table, result.network);

  for (const std::string& line : result.removals) std::printf("graph: %s\n", line.c_str());
  double mean_shift = 0.0;
  for (const JunctionShift& shift : result.junction_shifts) mean_shift += shift.shift;
  if (!result.junction_shifts.empty()) mean_shift /= static_cast<double>(result.junction_shifts.size());
  const char* unit = length_unit_name(result.network.length_unit);
  std::printf(
      "graph: %zu centerlines -> network '%s': %zu vessels, %zu terminals; %zu junctions corrected "
      "(mean shift %.3g %s); %zu removals\n",
      paths.size(), result.network.name.c_str(), result.network.vessels.size(),
      result.network.terminal_ids().size(), result.junction_shifts.size(), mean_shift, unit,
      result.removals.size());
  std::printf("graph: wrote %s, %s, %s\n", outputs.network.c_str(), outputs.vtp.c_str(),
              outputs.table.c_str());

  StageRecord record;
  record.stage = "graph/" + options.name;
  record.options = options_to_json(options);
  record.input_sha256 = hash_inputs({centerlines_file});
  for (const auto& path : {outputs.network, outputs.vtp, outputs.table}) {
    record.outputs.push_back(path.filename().string());
  }
  record.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  record_standalone_stage(network_file.parent_path().empty() ? "." : network_file.parent_path(), record);
  return result;
}

}  // namespace hepaflow
