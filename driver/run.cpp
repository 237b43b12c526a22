#include "driver/run.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <set>

#include "driver/report.h"
#include "driver/stage_tasks.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;

class Planner {
 public:
  explicit Planner(const CaseFile& c) : c_(c), ws_(c.workspace) {}

  std::vector<StageTask> plan() {
    const bool from_volume = c_.entry == EntryPoint::kCt || c_.entry == EntryPoint::kLabelMap;
    fs::path tissue = c_.tissue;
    if (from_volume) {
      fs::path segment_tissue;
      tasks_.push_back(segment_task(c_, segment_tissue));
      if (tissue.empty()) tissue = segment_tissue;
    }
    for (const std::string& network : c_.network_names) {
      const fs::path centerlines = c_.entry == EntryPoint::kCenterlines
                                       ? c_.per_network.at(network)
                                       : ws_ / "centerlines" / (network + ".vtp");
      if (from_volume || c_.entry == EntryPoint::kSurfaces) {
        const fs::path surface = c_.entry == EntryPoint::kSurfaces
                                     ? c_.per_network.at(network)
                                     : ws_ / "segmentation" / (network + ".stl");
        tasks_.push_back(centerlines_task(c_, network, surface, centerlines));
      }
      if (c_.entry != EntryPoint::kNetworks) {
        tasks_.push_back(graph_task(c_, network, centerlines, base_network(network)));
      }
    }
    for (const Scenario& scenario : c_.scenarios) {
      for (const auto& [network, inputs] : scenario.networks) add_solve(scenario, network, inputs);
    }
    if (!tissue.empty()) {
      for (const Scenario& scenario : c_.scenarios) {
        tasks_.push_back(perfuse_task(c_, scenario, tissue, ws_ / "perfuse" / scenario.name));
      }
      if (!c_.kl.empty()) tasks_.push_back(kl_task(c_));
    } else if (!c_.scenarios.empty()) {
      std::fprintf(stderr,
                   "run: no tissue points (no [segment] tissue structure nor input.tissue): "
                   "perfusion is skipped\n");
    }
    add_report();
    return std::move(tasks_);
  }

 private:
  fs::path base_network(const std::string& network) const {
    if (c_.entry == EntryPoint::kNetworks) return c_.per_network.at(network);
    return ws_ / "graph" / (network + ".network.json");
  }

  // The paper scales the adult liver network to each child's height and weight: one scaled copy of a
  // network per patient scenario.
  fs::path scenario_network(const Scenario& scenario, const std::string& network) {
    if (!scenario.height_cm) return base_network(network);
    fs::path scaled = ws_ / "graph" / scenario.name / (network + ".network.json");
    if (scaled_.insert(scaled.string()).second) {
      tasks_.push_back(scaled_network_task(c_, scenario, network, base_network(network), scaled));
    }
    return scaled;
  }

  // A scenario network with targets is calibrated first, and solved with the calibrated parameters.
  void add_solve(const Scenario& scenario, const std::string& network, const ScenarioNetwork& inputs) {
    const fs::path network_file = scenario_network(scenario, network);
    ScenarioNetwork solved = inputs;
    if (!inputs.targets.empty()) {
      const fs::path calibrated = ws_ / "calibrate" / scenario.name / network;
      StageTask calibrate = calibrate_task(c_, network, network_file, inputs, calibrated);
      calibrate.key = "calibrate/" + scenario.name + "/" + network;
      tasks_.push_back(std::move(calibrate));
      solved.params = calibrated / "params.toml";
    }
    StageTask task = solve_task(c_, network, network_file, solved, ws_ / "solve" / scenario.name / network);
    task.key = "solve/" + scenario.name + "/" + network;
    tasks_.push_back(std::move(task));
  }

  void add_report() {
    StageTask task;
    task.stage = Stage::kReport;
    task.key = stage_name(task.stage);
    for (const StageTask& earlier : tasks_) {
      for (const fs::path& output : earlier.outputs) task.inputs.push_back(output);
    }
    task.outputs = {ws_ / "report.md"};
    task.options = report_options_json(c_);
    const CaseFile& c = c_;
    task.run = [&c] { write_report(c); };
    tasks_.push_back(std::move(task));
  }

  const CaseFile& c_;
  fs::path ws_;
  std::set<std::string> scaled_;
  std::vector<StageTask> tasks_;
};

// `path` relative to the workspace, so that the same case gives the same bytes in any folder.
std::string in_workspace(const fs::path& path, const fs::path& workspace) {
  return fs::absolute(path)
      .lexically_normal()
      .lexically_proximate(fs::absolute(workspace).lexically_normal())
      .string();
}

// The case as the driver resolved it: every task's inputs and options, for provenance. Paths are
// relative to the workspace.
void write_resolved_case(const CaseFile& c, const std::vector<StageTask>& tasks) {
  nlohmann::json json;
  json["case_file"] = in_workspace(c.file, c.workspace);
  json["name"] = c.name;
  json["entry_point"] = entry_point_name(c.entry);
  json["networks"] = c.network_names;
  for (const StageTask& task : tasks) {
    nlohmann::json& entry = json["tasks"][task.key];
    entry["stage"] = stage_name(task.stage);
    entry["options"] = task.options;
    for (const fs::path& input : task.inputs) entry["inputs"].push_back(in_workspace(input, c.workspace));
    for (const fs::path& output : task.outputs) entry["outputs"].push_back(in_workspace(output, c.workspace));
  }
  write_text_atomically(c.workspace / "case.resolved.json", json.dump(2) + "\n");
  write_text_atomically(c.workspace / "case.toml", read_text_file(c.file));
}

// One run at a time per workspace: two runs would interleave their results under one manifest. The
// lock is flock(2) on <workspace>/.hepaflow.lock, so a killed run releases it; the file names the
// holder for the message the next run gives.
class WorkspaceLock {
 public:
  WorkspaceLock(const fs::path& workspace, const CaseFile& c) {
    const fs::path file = workspace / ".hepaflow.lock";
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    require(fd_ >= 0, file, "", std::string("cannot open the workspace lock: ") + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const std::string holder = read_holder();
      ::close(fd_);
      throw Error(workspace, "",
                  "is in use by another hepaflow run (" + (holder.empty() ? std::string("unknown") : holder) +
                      "); wait for it to finish, or give another --workspace");
    }
    const std::string holder = "pid " + std::to_string(::getpid()) + ", case " +
                               fs::absolute(c.file).string() + ", since " +
                               std::to_string(std::time(nullptr)) + " s (Unix time)";
    if (::ftruncate(fd_, 0) == 0) {
      const ssize_t written = ::pwrite(fd_, holder.data(), holder.size(), 0);
      static_cast<void>(written);  // the holder line is for messages only
    }
  }
  ~WorkspaceLock() { ::close(fd_); }
  WorkspaceLock(const WorkspaceLock&) = delete;
  WorkspaceLock& operator=(const WorkspaceLock&) = delete;

 private:
  std::string read_holder() const {
    char text[512] = {};
    const ssize_t n = ::pread(fd_, text, sizeof(text) - 1, 0);
    return n > 0 ? std::string(text, static_cast<std::size_t>(n)) : std::string();
  }
  int fd_ = -1;
};

}  // namespace

std::vector<StageTask> plan_case(const CaseFile& c) { return Planner(c).plan(); }

std::vector<TaskOutcome> run_case(const RunOptions& options) {
  CaseFile c = read_case_file(options.case_file);
  if (options.workspace) c.workspace = *options.workspace;
  const std::vector<StageTask> tasks = plan_case(c);
  std::fprintf(stderr, "run: case '%s', %zu tasks, workspace %s\n", c.name.c_str(), tasks.size(),
               c.workspace.c_str());
  if (options.policy.dry_run) return run_tasks(tasks, options.policy, c.workspace / "manifest.json");
  std::error_code ec;
  fs::create_directories(c.workspace, ec);
  require(
      !ec && fs::is_directory(c.workspace), c.workspace, "",
      "cannot be used as the workspace folder" + (ec ? ": " + ec.message() : std::string(" (not a folder)")));
  const WorkspaceLock lock(c.workspace, c);
  write_resolved_case(c, tasks);
  return run_tasks(tasks, options.policy, c.workspace / "manifest.json");
}

}  // namespace hepaflow
