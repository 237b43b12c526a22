#include "driver/stages.h"

#include <algorithm>

#include "pipeline/error.h"

namespace hepaflow {

const std::vector<PipelineStage>& pipeline_stages() {
  static const std::vector<PipelineStage> kStages = {
      {Stage::kSegment, "segment", "CT or label map -> masks, surfaces, tissue points"},
      {Stage::kCenterlines, "centerlines", "surface -> Voronoi centerlines"},
      {Stage::kGraph, "graph", "centerlines -> directed vessel tree (and its scaled copies)"},
      {Stage::kCalibrate, "calibrate", "fit the free parameters of a scenario's network to its targets"},
      {Stage::kSolve, "solve", "1D blood flow in each scenario's networks"},
      {Stage::kPerfuse, "perfuse", "terminal flows onto the tissue; KL comparisons"},
      {Stage::kReport, "report", "report.md with tables, plots and provenance"},
  };
  return kStages;
}

std::string_view stage_name(Stage stage) {
  const auto& stages = pipeline_stages();
  const auto found = std::find_if(stages.begin(), stages.end(),
                                  [stage](const PipelineStage& s) { return s.stage == stage; });
  if (found == stages.end()) throw InternalError("stage_name: a stage missing from the stage table");
  return found->name;
}

Stage stage_named(const std::string& name, const std::string& where) {
  const auto& stages = pipeline_stages();
  const auto found =
      std::find_if(stages.begin(), stages.end(), [&name](const PipelineStage& s) { return s.name == name; });
  if (found == stages.end()) {
    throw Error(where + ": unknown stage '" + name + "' (stages: " + stage_name_list() + ")");
  }
  return found->stage;
}

std::string stage_name_list() {
  std::string list;
  for (const PipelineStage& s : pipeline_stages()) {
    if (!list.empty()) list += ", ";
    list += s.name;
  }
  return list;
}

}  // namespace hepaflow
