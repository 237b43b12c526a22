// The driver's scheduler: runs a list of stage tasks in order over a workspace, rerunning a task only
// when its inputs or options changed since the manifest recorded it (judged by SHA-256 and resolved
// options, never by "the output exists"), or when the user forces it (--from, --only). With jobs > 1
// independent tasks run at once (oneTBB's flow graph over the tasks' file dependencies: a task waits
// for every earlier task that writes one of its inputs, or a file inside an input folder).
#pragma once

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "driver/stages.h"
#include "pipeline/manifest.h"

namespace hepaflow {

struct StageTask {
  std::string key;                // unique manifest key: "segment", "centerlines/portal_vein", "solve/dorv"
  Stage stage = Stage::kSegment;  // the stage it belongs to (--from and --only select by stage)
  std::vector<std::filesystem::path> inputs;          // files (or folders) it reads
  std::vector<std::filesystem::path> outputs;         // files it writes (all must exist afterwards)
  nlohmann::json options = nlohmann::json::object();  // resolved options
  std::function<void()> run;
};

enum class RunDecision { kRun, kUpToDate };

struct TaskOutcome {
  std::string key;
  RunDecision decision = RunDecision::kRun;
  std::string reason;  // "options changed", "input ct.nii.gz changed", "forced (--from graph)", ...
  double wall_time_s = 0.0;
};

struct RunPolicy {
  std::optional<Stage> from_stage;  // this stage and every later one run regardless
  std::optional<Stage> only_stage;  // run this stage's tasks (forced) and no others
  bool dry_run = false;             // decide and report, run nothing
  int jobs = 1;                     // tasks run at once (1: one after the other, in order)
};

// Runs `tasks` (already in dependency order) and records each run in the manifest at `manifest_file`
// (saved after every task, so an interrupted run keeps what finished). Paths in the manifest are
// relative to the manifest's folder. Returns what happened to each task, in the tasks' order; prints
// one line per task. With jobs > 1 the first error stops new tasks from starting, the running ones
// finish (and are recorded), and that error is thrown.
std::vector<TaskOutcome> run_tasks(const std::vector<StageTask>& tasks, const RunPolicy& policy,
                                   const std::filesystem::path& manifest_file);

// For each task, the earlier tasks it must wait for: those that write one of its inputs or a file
// inside one of its input folders.
std::vector<std::vector<std::size_t>> task_dependencies(const std::vector<StageTask>& tasks);

}  // namespace hepaflow
