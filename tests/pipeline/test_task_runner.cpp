// The driver's rerun rule: a task runs when its options or inputs changed (by hash), and then so do
// the tasks that read its outputs; --from and --only force runs; --dry-run runs nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <stdexcept>

#include "driver/task_runner.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"
#include "pipeline/progress.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;

// A chain input.txt -> segment -> a.txt -> graph -> b.txt -> solve -> c.txt, where each task copies
// its input and appends its option value, so that outputs change exactly when inputs or options do.
class TaskChain : public ::testing::Test {
 protected:
  void SetUp() override {
    Progress::set_quiet(true);
    dir_ = fs::temp_directory_path() / ("hepaflow-runner-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    write_text_atomically(dir_ / "input.txt", "ct");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<StageTask> tasks() {
    auto step = [this](Stage stage_id, const std::string& in, const std::string& out) {
      StageTask task;
      const std::string stage(stage_name(stage_id));
      task.key = stage;
      task.stage = stage_id;
      task.inputs = {dir_ / in};
      task.outputs = {dir_ / out};
      task.options = {{"value", option_[stage]}};
      task.run = [this, stage, in, out] {
        ++n_runs_[stage];
        write_text_atomically(dir_ / out, read_text_file(dir_ / in) + "+" + std::to_string(option_[stage]));
      };
      return task;
    };
    return {step(Stage::kSegment, "input.txt", "a.txt"), step(Stage::kGraph, "a.txt", "b.txt"),
            step(Stage::kSolve, "b.txt", "c.txt")};
  }

  std::vector<TaskOutcome> run(const RunPolicy& policy = {}) {
    return run_tasks(tasks(), policy, dir_ / "manifest.json");
  }

  fs::path dir_;
  std::map<std::string, int> option_{{"segment", 1}, {"graph", 1}, {"solve", 1}};
  std::map<std::string, int> n_runs_;
};

TEST_F(TaskChain, FirstRunRunsAllSecondRunNothing) {
  run();
  EXPECT_EQ(n_runs_, (std::map<std::string, int>{{"segment", 1}, {"graph", 1}, {"solve", 1}}));
  const auto outcomes = run();
  for (const auto& outcome : outcomes) EXPECT_EQ(outcome.decision, RunDecision::kUpToDate) << outcome.key;
  EXPECT_EQ(n_runs_["solve"], 1);
  EXPECT_EQ(read_text_file(dir_ / "c.txt"), "ct+1+1+1");
}

TEST_F(TaskChain, ChangedOptionRerunsThatStageAndLaterOnly) {
  run();
  option_["graph"] = 2;
  run();
  EXPECT_EQ(n_runs_["segment"], 1);
  EXPECT_EQ(n_runs_["graph"], 2);
  EXPECT_EQ(n_runs_["solve"], 2);
  EXPECT_EQ(read_text_file(dir_ / "c.txt"), "ct+1+2+1");
}

TEST_F(TaskChain, ChangedInputRerunsEverythingDownstream) {
  run();
  write_text_atomically(dir_ / "input.txt", "ct2");
  run();
  EXPECT_EQ(n_runs_["segment"], 2);
  EXPECT_EQ(n_runs_["solve"], 2);
}

TEST_F(TaskChain, MissingOutputReruns) {
  run();
  fs::remove(dir_ / "b.txt");
  run();
  EXPECT_EQ(n_runs_["segment"], 1);
  EXPECT_EQ(n_runs_["graph"], 2);
  // graph rewrote b.txt with the same bytes, so solve's input hash is unchanged.
  EXPECT_EQ(n_runs_["solve"], 1);
}

TEST_F(TaskChain, FromAndOnlyForceRuns) {
  run();
  RunPolicy from;
  from.from_stage = Stage::kGraph;
  run(from);
  EXPECT_EQ(n_runs_["segment"], 1);
  EXPECT_EQ(n_runs_["graph"], 2);
  EXPECT_EQ(n_runs_["solve"], 2);
  RunPolicy only;
  only.only_stage = Stage::kSegment;
  run(only);
  EXPECT_EQ(n_runs_["segment"], 2);
  EXPECT_EQ(n_runs_["graph"], 2);
  EXPECT_EQ(stage_named("perfuse", "--from"), Stage::kPerfuse);
  EXPECT_THROW(stage_named("segmentation", "--from"), Error);
}

TEST_F(TaskChain, DryRunRunsNothing) {
  RunPolicy dry;
  dry.dry_run = true;
  const auto outcomes = run(dry);
  EXPECT_TRUE(n_runs_.empty());
  ASSERT_EQ(outcomes.size(), 3U);
  EXPECT_EQ(outcomes[0].reason, "never run");
  EXPECT_EQ(outcomes[1].reason, "inputs not made yet");
  EXPECT_FALSE(fs::exists(dir_ / "manifest.json"));
}

// In a run of many tasks an error must say which task failed; a broken invariant stays an internal
// error (exit 3), not bad input.
TEST_F(TaskChain, ErrorsNameTheTaskThatFailed) {
  std::vector<StageTask> chain = tasks();
  chain[1].run = [] { throw Error("net.json", "vessel 3", "negative radius"); };
  try {
    run_tasks(chain, {}, dir_ / "manifest.json");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "task graph: net.json: vessel 3: negative radius");
    EXPECT_EQ(e.file(), "net.json");
    EXPECT_EQ(e.item(), "vessel 3");
  }
  chain[1].run = [] { throw std::out_of_range("map::at"); };
  EXPECT_THROW(run_tasks(chain, {}, dir_ / "manifest.json"), InternalError);
  // The failed task is not recorded: the next run tries it again.
  EXPECT_EQ(Manifest::load(dir_ / "manifest.json").find("graph"), nullptr);
}

// Dependencies come from files: a task waits for the earlier tasks that write one of its inputs or a
// file inside an input folder, and for no others.
TEST(TaskDependencies, FollowFilesAndFolders) {
  auto task = [](std::vector<fs::path> inputs, std::vector<fs::path> outputs) {
    StageTask t;
    t.inputs = std::move(inputs);
    t.outputs = std::move(outputs);
    return t;
  };
  const fs::path w = "/w";
  const std::vector<StageTask> tasks{
      task({w / "ct.nii.gz"}, {w / "segment/pv.stl", w / "segment/ha.stl"}),  // 0
      task({w / "segment/pv.stl"}, {w / "centerlines/pv.vtp"}),               // 1
      task({w / "segment/ha.stl"}, {w / "centerlines/ha.vtp"}),               // 2
      task({w / "centerlines/pv.vtp"}, {w / "networks/pv.json"}),             // 3
      task({w / "networks"}, {w / "solve/x"}),                                // 4: reads the folder
      task({w / "segmentation"}, {w / "other"}),  // 5: a folder whose name only starts like one
  };
  const std::vector<std::vector<std::size_t>> d = task_dependencies(tasks);
  EXPECT_TRUE(d[0].empty());
  EXPECT_EQ(d[1], std::vector<std::size_t>{0});
  EXPECT_EQ(d[2], std::vector<std::size_t>{0});
  EXPECT_EQ(d[3], std::vector<std::size_t>{1});
  EXPECT_EQ(d[4], std::vector<std::size_t>{3});
  EXPECT_TRUE(d[5].empty());
}

// With jobs > 1 the same chain gives the same outputs and manifest decisions; independent tasks of a
// diamond all run, and a failure still names its task and leaves it unrecorded.
TEST_F(TaskChain, ParallelRunsGiveTheSameResults) {
  RunPolicy parallel;
  parallel.jobs = 2;
  const std::vector<TaskOutcome> first = run(parallel);
  ASSERT_EQ(first.size(), 3u);
  for (const TaskOutcome& o : first) EXPECT_EQ(o.decision, RunDecision::kRun) << o.key;
  EXPECT_EQ(read_text_file(dir_ / "c.txt"), "ct+1+1+1");
  for (const TaskOutcome& o : run(parallel)) EXPECT_EQ(o.decision, RunDecision::kUpToDate) << o.key;
  option_["graph"] = 2;
  const std::vector<TaskOutcome> again = run(parallel);
  EXPECT_EQ(again[0].decision, RunDecision::kUpToDate);
  EXPECT_EQ(again[1].decision, RunDecision::kRun);
  EXPECT_EQ(again[2].decision, RunDecision::kRun);
  EXPECT_EQ(read_text_file(dir_ / "c.txt"), "ct+1+2+1");

  option_["graph"] = 3;
  std::vector<StageTask> chain = tasks();
  chain[1].run = [] { throw Error("net.json", "vessel 3", "negative radius"); };
  try {
    run_tasks(chain, parallel, dir_ / "manifest.json");
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "task graph: net.json: vessel 3: negative radius");
  }
  EXPECT_EQ(Manifest::load(dir_ / "manifest.json").find("graph")->options["value"], 2);
}

}  // namespace
}  // namespace hepaflow
