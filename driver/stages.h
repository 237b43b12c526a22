// The pipeline's stages in the order `hepaflow run` runs them. This is the one table that names them:
// every task belongs to one, `run --from/--only` take their names, and each has a [name] section of
// options in the case file.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace hepaflow {

// Declared in pipeline order, as the table lists them: `--from` compares stages by this order.
enum class Stage { kSegment, kCenterlines, kGraph, kCalibrate, kSolve, kPerfuse, kReport };

struct PipelineStage {
  Stage stage;
  std::string_view name;     // as the user writes it (case-file section, --from, --only)
  std::string_view purpose;  // one line for --help
};

// Every stage, in pipeline order.
const std::vector<PipelineStage>& pipeline_stages();

std::string_view stage_name(Stage stage);

// The stage called `name`; an Error naming `where` (a flag or a case-file key) and the known names
// when there is none.
Stage stage_named(const std::string& name, const std::string& where);

// "segment, centerlines, ..." for help texts and messages.
std::string stage_name_list();

}  // namespace hepaflow
