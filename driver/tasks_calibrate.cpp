#include "driver/stage_tasks.h"
#include "inference/calibrate.h"

namespace hepaflow {

StageTask calibrate_task(const CaseFile& c, const std::string& network,
                         const std::filesystem::path& network_file, const ScenarioNetwork& inputs,
                         const std::filesystem::path& output) {
  auto options = read_stage_options<inference::CalibrateOptions>(c, "calibrate", network, {}, false);
  options.network = network_file;
  options.params = inputs.params;
  options.inflow = inputs.inflow;
  options.targets = inputs.targets;
  options.output = output;
  check_in_case_sections(
      options, c, [&](const std::string& key) { return stage_section_of(c, "calibrate", network, key); });
  StageTask task;
  task.stage = Stage::kCalibrate;
  task.inputs = {options.network, options.params, options.inflow, options.targets};
  task.outputs = {output / "params.toml", output / "residuals.csv", output / "parameters.csv"};
  task.options = options_to_json(options);
  // The paths are inputs (hashed) or the workspace layout; only the fit's options decide reruns.
  for (const char* key : {"network", "params", "inflow", "targets", "output"}) task.options.erase(key);
  task.run = [options] { inference::calibrate(options); };
  return task;
}

}  // namespace hepaflow
