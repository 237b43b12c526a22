// The case file: a valid case reads back, and each promised rejection names the item at fault.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "driver/case_file.h"
#include "driver/run.h"
#include "driver/stage_tasks.h"
#include "pipeline/atomic_file.h"
#include "pipeline/error.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;

class CaseFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hepaflow-case-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    for (const char* name : {"ct.nii.gz", "pv.toml", "pv.csv"}) write_text_atomically(dir_ / name, "x");
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write_case(const std::string& text) {
    write_text_atomically(dir_ / "case.toml", text);
    return dir_ / "case.toml";
  }

  // Expects the case to be rejected with `item` named.
  void expect_rejected(const std::string& text, const std::string& item) {
    try {
      read_case_file(write_case(text));
      FAIL() << "accepted a case that should be rejected (" << item << ")";
    } catch (const Error& e) {
      EXPECT_EQ(e.item(), item) << e.what();
    }
  }

  const std::string valid_ =
      "[case]\nname = \"demo\"\n[input]\nct = \"ct.nii.gz\"\n[networks]\nnames = [\"portal_vein\"]\n"
      "[graph]\nmin_length = 2.0\n[graph.portal_vein]\nx = 1\n"
      "[[scenario]]\nname = \"dorv\"\nheight_cm = 154.3\nweight_kg = 59.6\n"
      "portal_vein = { params = \"pv.toml\", inflow = \"pv.csv\" }\n"
      "[[scenario]]\nname = \"hlhs\"\nportal_vein = { params = \"pv.toml\", inflow = \"pv.csv\" }\n"
      "[[kl]]\na = \"dorv\"\nb = \"hlhs\"\n";
  fs::path dir_;
};

struct StepOptions {
  double step_mm = 0.5;
  double max_step_mm = 1.0;
  template <class Fields>
  void fields(Fields& f) {
    f("step_mm", step_mm, "step (mm)");
    f("max_step_mm", max_step_mm, "largest step (mm)");
  }
  void check() const { require_option(step_mm <= max_step_mm, "step_mm", "must not exceed {max_step_mm}"); }
};

// A bad value in a case file is named as the key the user wrote, in the section that set it.
TEST_F(CaseFileTest, BadStageOptionsNameTheSectionThatSetThem) {
  const std::string head = "[input]\nct = \"ct.nii.gz\"\n[networks]\nnames = [\"portal_vein\"]\n";
  const CaseFile general = read_case_file(write_case(head + "[graph]\nstep_mm = 2.0\n"));
  try {
    read_stage_options<StepOptions>(general, "graph", "portal_vein");
    FAIL() << "accepted step_mm > max_step_mm";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "graph.step_mm") << e.what();
    EXPECT_NE(std::string(e.what()).find("must not exceed graph.max_step_mm"), std::string::npos) << e.what();
  }
  const CaseFile per_network = read_case_file(write_case(head + "[graph.portal_vein]\nstep_mm = 2.0\n"));
  try {
    read_stage_options<StepOptions>(per_network, "graph", "portal_vein");
    FAIL() << "accepted step_mm > max_step_mm";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "graph.portal_vein.step_mm") << e.what();
    EXPECT_EQ(e.file(), per_network.file);
  }
}

// Names become workspace folders: a path would write outside the workspace.
TEST_F(CaseFileTest, NamesThatArePathsAreRefused) {
  const std::string head = "[input]\nct = \"ct.nii.gz\"\n";
  expect_rejected(head + "[networks]\nnames = [\"../pv\"]\n", "networks.names");
  // A network of networks.names with no file of its own under a per-network entry point.
  expect_rejected("[input]\nsurfaces = { pv = \"pv.csv\" }\n[networks]\nnames = [\"pv\", \"ha\"]\n",
                  "input.surfaces");
  expect_rejected(head +
                      "[networks]\nnames = [\"pv\"]\n[[scenario]]\nname = \"../../x\"\n"
                      "pv = { params = \"pv.toml\", inflow = \"pv.csv\" }\n",
                  "scenario.name");
  expect_rejected(head +
                      "[networks]\nnames = [\"pv\"]\n[[scenario]]\nname = \"/tmp/x\"\n"
                      "pv = { params = \"pv.toml\", inflow = \"pv.csv\" }\n",
                  "scenario.name");
}

// Two runs in one workspace would mix their results under one manifest: the second is refused,
// naming the holder, and nothing is written.
TEST_F(CaseFileTest, BusyWorkspaceIsRefused) {
  const fs::path network = fs::absolute("sample_data/benchmarks/olufsen_9_vessel/network.json");
  const fs::path workspace = dir_ / "ws";
  fs::create_directories(workspace);
  const fs::path case_file =
      write_case("[input]\nnetworks = { pv = \"" + network.string() + "\" }\n[case]\nworkspace = \"ws\"\n");
  const int fd = ::open((workspace / ".hepaflow.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  ASSERT_GT(::write(fd, "pid 1, case other.toml", 22), 0);
  RunOptions options;
  options.case_file = case_file;
  try {
    run_case(options);
    FAIL() << "a second run was let into a busy workspace";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another hepaflow run (pid 1, case other.toml)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(workspace / "manifest.json"));
  ::close(fd);  // released: the run may go ahead
  EXPECT_NO_THROW(run_case(options));
  EXPECT_TRUE(fs::exists(workspace / "manifest.json"));
}

// A scenario network with targets is calibrated before it is solved: the plan has a calibrate task
// whose params.toml the solve reads, and a run makes both ([calibrate] options apply).
TEST_F(CaseFileTest, ScenarioWithTargetsIsCalibratedBeforeItIsSolved) {
  const fs::path bench = fs::absolute("sample_data/benchmarks/olufsen_9_vessel");
  write_text_atomically(
      dir_ / "targets.toml",
      "[[target]]\nvessel = 0\nlocation = \"prox\"\nquantity = \"p_mean_mmHg\"\nvalue = 80.0\n"
      "sd = 1.0\n\n[[free]]\nkey = \"outlet.lrr\"\nmin = 20\nmax = 80\nscale = \"log\"\n");
  const fs::path case_file = write_case(
      "[input]\nnetworks = { pv = \"" + (bench / "network.json").string() +
      "\" }\n[case]\nworkspace = \"ws\"\n[calibrate]\nmax_evaluations = 3\n[[scenario]]\nname = \"s\"\n"
      "pv = { params = \"" +
      (bench / "params.toml").string() + "\", inflow = \"" + (bench / "inflow.csv").string() +
      "\", targets = \"targets.toml\" }\n");
  const CaseFile c = read_case_file(case_file);
  const std::vector<StageTask> tasks = plan_case(c);
  const auto at = [&](const std::string& key) {
    return std::find_if(tasks.begin(), tasks.end(), [&](const StageTask& t) { return t.key == key; });
  };
  const auto calibrate = at("calibrate/s/pv"), solve = at("solve/s/pv");
  ASSERT_NE(calibrate, tasks.end());
  ASSERT_NE(solve, tasks.end());
  EXPECT_LT(calibrate - tasks.begin(), solve - tasks.begin());
  const fs::path calibrated = c.workspace / "calibrate" / "s" / "pv" / "params.toml";
  EXPECT_NE(std::find(solve->inputs.begin(), solve->inputs.end(), calibrated), solve->inputs.end());
  EXPECT_EQ(calibrate->options.at("max_evaluations"), 3);

  RunOptions options;
  options.case_file = case_file;
  options.policy.only_stage = Stage::kCalibrate;
  run_case(options);
  EXPECT_TRUE(fs::exists(calibrated));
  EXPECT_FALSE(fs::exists(c.workspace / "solve" / "s" / "pv" / "summary.csv"));
  // The rest of the run solves with the calibrated file, and the report shows the fit.
  options.policy.only_stage.reset();
  run_case(options);
  EXPECT_TRUE(fs::exists(c.workspace / "solve" / "s" / "pv" / "summary.csv"));
  const std::string report = read_text_file(c.workspace / "report.md");
  EXPECT_NE(report.find("## Calibration"), std::string::npos);
  EXPECT_NE(report.find("| outlet.lrr |"), std::string::npos);
  EXPECT_NE(report.find("p_mean_mmHg"), std::string::npos);
}

TEST_F(CaseFileTest, ValidCaseReadsBack) {
  const CaseFile c = read_case_file(write_case(valid_));
  EXPECT_EQ(c.name, "demo");
  EXPECT_EQ(c.entry, EntryPoint::kCt);
  EXPECT_EQ(c.volumes, std::vector<std::filesystem::path>{(dir_ / "ct.nii.gz").lexically_normal()});
  EXPECT_EQ(c.workspace, (dir_ / "workspace").lexically_normal());
  ASSERT_EQ(c.scenarios.size(), 2U);
  EXPECT_DOUBLE_EQ(*c.scenarios[0].height_cm, 154.3);
  EXPECT_FALSE(c.scenarios[1].height_cm.has_value());
  EXPECT_EQ(c.scenarios[0].networks.at("portal_vein").inflow, (dir_ / "pv.csv").lexically_normal());
  ASSERT_EQ(c.kl.size(), 1U);
  // Per-network tables are separated from the stage's own options.
  EXPECT_EQ(c.stage_options("graph").count("portal_vein"), 0U);
  EXPECT_EQ(c.network_section("graph", "portal_vein").count("x"), 1U);
}

TEST_F(CaseFileTest, Rejections) {
  expect_rejected(valid_ + "[extra]\n", "extra");
  expect_rejected("[input]\nct = \"ct.nii.gz\"\nlabel_map = \"ct.nii.gz\"\n[networks]\nnames=[\"a\"]\n",
                  "input");
  expect_rejected("[input]\nct = \"missing.nii.gz\"\n[networks]\nnames=[\"a\"]\n", "input.ct");
  expect_rejected("[input]\nct = \"ct.nii.gz\"\n", "networks.names");
  expect_rejected(
      "[input]\nct = \"ct.nii.gz\"\n[networks]\nnames=[\"a\"]\n[[scenario]]\nname=\"s\"\n"
      "b = { params = \"pv.toml\", inflow = \"pv.csv\" }\n",
      "scenario s.b");
  expect_rejected(
      "[input]\nct = \"ct.nii.gz\"\n[networks]\nnames=[\"a\"]\n[[scenario]]\nname=\"s\"\n"
      "height_cm = 150\na = { params = \"pv.toml\", inflow = \"pv.csv\" }\n",
      "scenario s");
  expect_rejected(
      "[input]\nct = \"ct.nii.gz\"\n[networks]\nnames=[\"a\"]\n[[scenario]]\nname=\"s\"\n"
      "a = { params = \"pv.toml\", inflow = \"pv.csv\" }\n[[kl]]\na=\"s\"\nb=\"t\"\n",
      "kl s vs t");
  EXPECT_THROW(read_case_file(dir_ / "absent.toml"), Error);
  EXPECT_THROW(read_case_file(write_case("[case\nname=")), Error);
}

}  // namespace
}  // namespace hepaflow
