#include "driver/task_runner.h"

#include <oneapi/tbb/flow_graph.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <iterator>
#include <memory>
#include <mutex>
#include <new>

#include "pipeline/error.h"
#include "pipeline/progress.h"

namespace hepaflow {
namespace {

std::string relative_to(const std::filesystem::path& path, const std::filesystem::path& base) {
  const std::filesystem::path relative = std::filesystem::proximate(path, base);
  return relative.lexically_normal().string();
}

// Why `task` must run, or "" when its record matches the current inputs and options.
std::string reason_to_run(const StageTask& task, const StageRecord* record,
                          const std::map<std::string, std::string>& input_hashes,
                          const std::filesystem::path& base) {
  if (record == nullptr) return "never run";
  if (record->options != task.options) return "options changed";
  for (const auto& [input, hash] : input_hashes) {
    const auto previous = record->input_sha256.find(input);
    if (previous == record->input_sha256.end()) return "new input " + input;
    if (previous->second != hash) return "input " + input + " changed";
  }
  if (record->input_sha256.size() != input_hashes.size()) return "inputs changed";
  for (const auto& output : task.outputs) {
    if (!std::filesystem::exists(output)) return "output " + relative_to(output, base) + " missing";
  }
  return "";
}

// Runs `task`, its errors prefixed with the task, as PDAL names the stage: in a run of thirty tasks
// "vessel 12: ..." alone does not say which network and scenario.
void run_one(const StageTask& task) {
  try {
    task.run();
  } catch (const Error& e) {
    throw Error(e, "task " + task.key);
  } catch (const std::bad_alloc&) {
    throw Error("task " + task.key + ": out of memory");
  } catch (const std::exception& e) {
    throw InternalError("task " + task.key + ": " + e.what());
  }
}

// One task's turn: decide whether it runs, run it, record it. `lock` guards the manifest and the
// task lines on stderr when tasks run at once; the task itself runs unlocked.
TaskOutcome decide_and_run(const StageTask& task, const RunPolicy& policy, Manifest& manifest,
                           const std::filesystem::path& manifest_file, std::mutex& lock) {
  const std::filesystem::path base = manifest_file.parent_path();
  TaskOutcome outcome;
  outcome.key = task.key;
  // Input hashes, keyed as in the manifest; taken once (the deciding hash is the recorded one).
  std::map<std::string, std::string> hashes;
  if (policy.only_stage && task.stage != *policy.only_stage) {
    outcome.decision = RunDecision::kUpToDate;
    outcome.reason = "skipped (--only " + std::string(stage_name(*policy.only_stage)) + ")";
  } else if (policy.only_stage) {
    outcome.reason = "forced (--only " + std::string(stage_name(*policy.only_stage)) + ")";
  } else if (policy.from_stage && task.stage >= *policy.from_stage) {
    outcome.reason = "forced (--from " + std::string(stage_name(*policy.from_stage)) + ")";
  } else {
    // Inputs that do not exist yet are outputs of an upstream task that a dry run did not make.
    bool pending_input = false;
    for (const auto& input : task.inputs) {
      if (!std::filesystem::exists(input)) {
        pending_input = true;
        continue;
      }
      hashes[relative_to(input, base)] = sha256_of_file(input);
    }
    const std::lock_guard<std::mutex> reading(lock);
    outcome.reason =
        pending_input ? "inputs not made yet" : reason_to_run(task, manifest.find(task.key), hashes, base);
    if (outcome.reason.empty()) {
      outcome.decision = RunDecision::kUpToDate;
      outcome.reason = "up to date";
    }
  }
  const bool run = outcome.decision == RunDecision::kRun;
  {
    const std::lock_guard<std::mutex> printing(lock);
    std::fprintf(stderr, "%-28s %s: %s\n", task.key.c_str(),
                 run ? (policy.dry_run ? "would run" : "running") : "kept", outcome.reason.c_str());
  }
  if (!run || policy.dry_run) return outcome;
  for (const auto& input : task.inputs) {
    require(std::filesystem::exists(input), input, task.key, "input missing");
  }
  const auto start = std::chrono::steady_clock::now();
  run_one(task);
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  StageRecord record;
  record.stage = task.key;
  record.options = task.options;
  for (const auto& input : task.inputs) {
    const std::string key = relative_to(input, base);
    const auto known = hashes.find(key);
    record.input_sha256[key] = known != hashes.end() ? known->second : sha256_of_file(input);
  }
  for (const auto& output : task.outputs) {
    require(std::filesystem::exists(output), output, task.key, "the stage did not write this output");
    record.outputs.push_back(relative_to(output, base));
  }
  record.wall_time_s = outcome.wall_time_s;
  const std::lock_guard<std::mutex> recording(lock);
  manifest.record(std::move(record));
  manifest.save(manifest_file);
  std::fprintf(stderr, "%-28s done in %.2f s\n", task.key.c_str(), outcome.wall_time_s);
  return outcome;
}

// `path` is `folder` or lies inside it.
bool is_within(const std::filesystem::path& path, const std::filesystem::path& folder) {
  const std::filesystem::path p = path.lexically_normal(), f = folder.lexically_normal();
  const auto f_end = std::mismatch(f.begin(), f.end(), p.begin(), p.end()).first;
  // All of the folder's components match (a trailing separator leaves one empty component).
  return f_end == f.end() || (std::next(f_end) == f.end() && f_end->empty());
}

// The tasks on oneTBB's flow graph, one node per task and an edge from each task it waits for, in
// an arena of `policy.jobs` threads. A failed task makes the ones not yet started return at once.
std::vector<TaskOutcome> run_in_parallel(const std::vector<StageTask>& tasks, const RunPolicy& policy,
                                         Manifest& manifest, const std::filesystem::path& manifest_file) {
  std::vector<TaskOutcome> outcomes(tasks.size());
  std::mutex lock;
  std::exception_ptr first_error;
  std::atomic<bool> failed{false};
  Progress::set_plain(true);
  tbb::task_arena arena(policy.jobs);
  arena.execute([&] {
    tbb::flow::graph graph;
    std::vector<std::unique_ptr<tbb::flow::continue_node<tbb::flow::continue_msg>>> nodes;
    nodes.reserve(tasks.size());
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      nodes.push_back(std::make_unique<tbb::flow::continue_node<tbb::flow::continue_msg>>(
          graph, [&, i](const tbb::flow::continue_msg&) {
            if (failed) return;
            try {
              outcomes[i] = decide_and_run(tasks[i], policy, manifest, manifest_file, lock);
            } catch (...) {
              const std::lock_guard<std::mutex> keeping(lock);
              if (!failed.exchange(true)) first_error = std::current_exception();
            }
          }));
    }
    const std::vector<std::vector<std::size_t>> dependencies = task_dependencies(tasks);
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      for (std::size_t before : dependencies[i]) tbb::flow::make_edge(*nodes[before], *nodes[i]);
    }
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      if (dependencies[i].empty()) nodes[i]->try_put(tbb::flow::continue_msg());
    }
    graph.wait_for_all();
  });
  if (first_error) std::rethrow_exception(first_error);
  return outcomes;
}

}  // namespace

std::vector<std::vector<std::size_t>> task_dependencies(const std::vector<StageTask>& tasks) {
  std::vector<std::vector<std::size_t>> dependencies(tasks.size());
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    for (std::size_t before = 0; before < i; ++before) {
      const bool writes_an_input = std::any_of(
          tasks[before].outputs.begin(), tasks[before].outputs.end(),
          [&](const std::filesystem::path& output) {
            return std::any_of(tasks[i].inputs.begin(), tasks[i].inputs.end(),
                               [&](const std::filesystem::path& input) { return is_within(output, input); });
          });
      if (writes_an_input) dependencies[i].push_back(before);
    }
  }
  return dependencies;
}

std::vector<TaskOutcome> run_tasks(const std::vector<StageTask>& tasks, const RunPolicy& policy,
                                   const std::filesystem::path& manifest_file) {
  require(policy.jobs >= 1, "", "--jobs", "must be at least 1");
  Manifest manifest = Manifest::load(manifest_file);
  if (policy.jobs > 1 && !policy.dry_run) return run_in_parallel(tasks, policy, manifest, manifest_file);
  std::mutex lock;
  std::vector<TaskOutcome> outcomes;
  for (const StageTask& task : tasks) {
    outcomes.push_back(decide_and_run(task, policy, manifest, manifest_file, lock));
  }
  return outcomes;
}

}  // namespace hepaflow
