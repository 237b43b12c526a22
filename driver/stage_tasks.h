// One function per stage that turns the case's options for one item (a network, a scenario) into a
// StageTask: what the task reads, writes, which options decide a rerun, and the call that runs it.
// Each lives in its own file (tasks_<stage>.cpp), so that a stage's headers are seen only there.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "driver/case_file.h"
#include "driver/task_runner.h"
#include "pipeline/error.h"
#include "pipeline/options.h"

namespace hepaflow {

// The section that set `key` of a stage's options: [stage.<network>] when it holds the key, else [stage].
inline std::string stage_section_of(const CaseFile& c, const std::string& stage, const std::string& network,
                                    const std::string& key) {
  const bool per_network = !network.empty() && c.network_section(stage, network).count(key) > 0;
  return per_network ? stage + "." + network : stage;
}

// options.check(), with a bad value named as the key the user wrote in the case file: in the section
// `section_of(key)` returns.
template <class Options, class SectionOf>
void check_in_case_sections(const Options& options, const CaseFile& c, SectionOf section_of) {
  try {
    options.check();
  } catch (const OptionError& e) {
    throw e.in_file(c.file, section_of(e.key()));
  }
}

template <class Options>
void check_in_case(const Options& options, const CaseFile& c, const std::string& section) {
  check_in_case_sections(options, c, [&section](const std::string&) { return section; });
}

// A stage's options: its [stage] section (less the listed sub-tables), then its [stage.<network>]
// overrides; check() unless `check` is false (when the caller fills in paths first).
template <class Options>
Options read_stage_options(const CaseFile& c, const std::string& stage, const std::string& network,
                           const std::vector<std::string>& other_subtables = {}, bool check = true) {
  Options options;
  toml::table table = c.stage_options(stage);
  for (const auto& key : other_subtables) table.erase(key);
  read_options(table, options, c.file, stage, c.base_dir);
  if (!network.empty()) {
    read_options(c.network_section(stage, network), options, c.file, stage + "." + network, c.base_dir);
  }
  if (check)
    check_in_case_sections(options, c,
                           [&](const std::string& key) { return stage_section_of(c, stage, network, key); });
  return options;
}

// segment: the volume into <workspace>/segmentation; `tissue` is set to the tissue points it writes
// (empty when the case names no tissue structure). Every network must be a structure.
StageTask segment_task(const CaseFile& c, std::filesystem::path& tissue);

StageTask centerlines_task(const CaseFile& c, const std::string& network,
                           const std::filesystem::path& surface, const std::filesystem::path& output);

StageTask graph_task(const CaseFile& c, const std::string& network, const std::filesystem::path& centerlines,
                     const std::filesystem::path& output);

// The network scaled to the scenario's patient (height and weight).
StageTask scaled_network_task(const CaseFile& c, const Scenario& scenario, const std::string& network,
                              const std::filesystem::path& input, const std::filesystem::path& output);

// calibrate: the scenario's parameter file fitted to its targets ([calibrate] options); writes
// output/params.toml, which the scenario's solve then reads.
StageTask calibrate_task(const CaseFile& c, const std::string& network,
                         const std::filesystem::path& network_file, const ScenarioNetwork& inputs,
                         const std::filesystem::path& output);

StageTask solve_task(const CaseFile& c, const std::string& network, const std::filesystem::path& network_file,
                     const ScenarioNetwork& inputs, const std::filesystem::path& output);

// perfuse: the scenario's terminals (one file per network) onto the tissue.
StageTask perfuse_task(const CaseFile& c, const Scenario& scenario, const std::filesystem::path& tissue,
                       const std::filesystem::path& output);

// kl: the case's [[kl]] comparisons of the scenarios' perfusion maps.
StageTask kl_task(const CaseFile& c);

}  // namespace hepaflow
