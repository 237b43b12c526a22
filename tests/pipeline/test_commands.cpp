// The command line as a user meets it: `hepaflow check` tells each kind of file apart and validates it
// as the command reading it would; bad input is exit code 1 with the file named, never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "app/commands.h"
#include "graph/network.h"
#include "pipeline/atomic_file.h"
#include "pipeline/command.h"
#include "pipeline/progress.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;

int run_hepaflow(std::vector<std::string> args) {
  args.insert(args.begin(), "hepaflow");
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  return run_multi_command(static_cast<int>(argv.size()), argv.data(), all_commands());
}

class CheckCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    Progress::set_quiet(true);
    dir_ = fs::temp_directory_path() / ("hepaflow-check-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) {
    write_text_atomically(dir_ / name, text);
    return dir_ / name;
  }
  // The error a command that must refuse its input prints, run with --quiet (expects exit 1).
  static std::string stderr_of(const std::vector<std::string>& args) {
    std::vector<std::string> quiet = args;
    quiet.emplace_back("--quiet");
    testing::internal::CaptureStderr();
    const int code = run_hepaflow(quiet);
    const std::string text = testing::internal::GetCapturedStderr();
    EXPECT_EQ(code, kExitInputError) << text;
    return text;
  }
  fs::path dir_;
};

// The shipped files are valid, each as its own kind: parameter files are not case files.
TEST_F(CheckCommand, ShippedFilesAreValid) {
  EXPECT_EQ(run_hepaflow({"check", "sample_data/params/dorv/portal_vein.toml",
                          "sample_data/benchmarks/olufsen_9_vessel/params.toml",
                          "sample_data/benchmarks/olufsen_9_vessel/network.json",
                          "sample_data/benchmarks/olufsen_9_vessel/inflow.csv",
                          "sample_data/inflow/hlhs_portal_vein.csv"}),
            0);
}

TEST_F(CheckCommand, BadFilesAreInputErrors) {
  EXPECT_EQ(run_hepaflow({"check", write("one.csv", "t_s,q_ml_per_s\n0,1\n").string()}), kExitInputError);
  EXPECT_EQ(run_hepaflow({"check", write("what.toml", "[foo]\nx = 1\n").string()}), kExitInputError);
  EXPECT_EQ(run_hepaflow({"check", write("bad.toml", "[wall]\nlaw = \"cubic\"\n").string()}),
            kExitInputError);
  EXPECT_EQ(run_hepaflow({"check", write("net.json", "{\"vessels\": 5}").string()}), kExitInputError);
  EXPECT_EQ(run_hepaflow({"check", write("notes.txt", "hello").string()}), kExitInputError);
  EXPECT_EQ(run_hepaflow({"check", dir_.string()}), kExitInputError);  // no connectivity.txt
  EXPECT_EQ(run_hepaflow({"check", (dir_ / "missing.json").string()}), kExitInputError);
  // Calibration targets are a kind of their own, checked as calibrate reads them.
  const std::string target =
      "[[target]]\nvessel = 0\nlocation = \"mid\"\nquantity = \"p_mean_mmHg\"\nvalue = 10\nsd = 0.5\n";
  const std::string free = "[[free]]\nkey = \"outlet.lrr\"\nmin = 20\nmax = 100\n";
  EXPECT_EQ(run_hepaflow({"check", write("targets.toml", target + free).string()}), 0);
  EXPECT_EQ(run_hepaflow({"check", write("bad_targets.toml", free).string()}), kExitInputError);
  // --kind overrides the guess from the name.
  const fs::path params = write("params.txt", "[flow]\nperiod_s = 0.7\n");
  EXPECT_EQ(run_hepaflow({"check", "--kind", "params", params.string()}), 0);
}

// A waveform target covers one period of the parameter file's: check compares them when the
// parameter file comes first (or --period-s is given), as calibrate does, and says when it cannot.
TEST_F(CheckCommand, WaveformTargetsAreCheckedAgainstTheParameterFilesPeriod) {
  write("wave.csv", "t_s,p_mmHg\n0,9\n0.35,12\n0.7,9\n");
  const fs::path targets =
      write("targets.toml",
            "[[target]]\nvessel = 0\nlocation = \"mid\"\nwaveform = \"wave.csv\"\n"
            "sd = 0.5\npoints = 8\n[[free]]\nkey = \"outlet.lrr\"\nmin = 20\nmax = 100\n");
  const fs::path matching = write("matching.toml", "[flow]\nperiod_s = 0.7\n");
  const fs::path longer = write("longer.toml", "[flow]\nperiod_s = 0.9\n");
  EXPECT_EQ(run_hepaflow({"check", matching.string(), targets.string()}), 0);
  EXPECT_EQ(run_hepaflow({"check", "--period-s", "0.7", targets.string()}), 0);
  const std::string error = stderr_of({"check", longer.string(), targets.string()});
  EXPECT_NE(error.find("wave.csv"), std::string::npos) << error;
  EXPECT_NE(error.find("T = 0.9 s"), std::string::npos) << error;
  // Alone, the targets are valid but their period is unchecked, and check says so.
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_hepaflow({"check", targets.string()}), 0);
  const std::string summary = testing::internal::GetCapturedStdout();
  EXPECT_NE(summary.find("waveform periods not checked"), std::string::npos) << summary;
}

// A bad option value is named as the user wrote it: the flag, or the case file's key when the case
// file set it.
TEST_F(CheckCommand, BadOptionValuesAreNamedAsWritten) {
  EXPECT_EQ(stderr_of({"phantom", "--voxel-size", "9", "--output", (dir_ / "phantom").string()}),
            "hepaflow phantom: error: --voxel-size: must lie in (0.05, 5] mm\n");
  EXPECT_EQ(stderr_of({"impedance", "--harmonics", "-1"}),
            "hepaflow impedance: error: --harmonics: must be >= 0, got -1\n");
  const std::string segment =
      "[segment]\ninput = \"ct.nii.gz\"\noutput = \"out\"\n"
      "[[segment.structures]]\nname = \"liver\"\nwindow = [64, 255]\n";
  const fs::path from_flag = write("from_flag.toml", segment);
  EXPECT_EQ(stderr_of({"segment", "--case", from_flag.string(), "--tissue-step", "0"}),
            "hepaflow segment: error: --tissue-step: must be at least 1\n");
  const fs::path in_case = write("in_case.toml", "[segment]\ntissue_step = 0\n" + segment.substr(10));
  EXPECT_EQ(stderr_of({"segment", "--case", in_case.string()}),
            "hepaflow segment: error: " + in_case.string() + ": segment.tissue_step: must be at least 1\n");
}

// Issue 16, numbers: inf passes most range checks (inf > 0), so every number an option takes must be
// finite, on the command line and in a file. Found by scripts/bad_input_sweep.sh: graph accepted 13
// options at inf, phantom --margin inf was an internal error (a vector larger than max_size).
TEST_F(CheckCommand, NonFiniteOptionValuesAreRefused) {
  EXPECT_EQ(stderr_of({"impedance", "--period-s", "inf"}),
            "hepaflow impedance: error: --period-s: must be a finite number, got 'inf'\n");
  EXPECT_EQ(stderr_of({"impedance", "--lrr", "1e400"}),
            "hepaflow impedance: error: --lrr: must be a finite number, got '1e400'\n");
  EXPECT_EQ(stderr_of({"phantom", "--margin", "-inf", "--output", (dir_ / "phantom").string()}),
            "hepaflow phantom: error: --margin: must be a finite number, got '-inf'\n");
  const fs::path params = write("inf.toml", "[numerics]\ncfl = inf\n");
  EXPECT_EQ(
      stderr_of({"check", "--kind", "params", params.string()}),
      "hepaflow check: error: " + params.string() + ": numerics.cfl: must be a finite number, got inf\n");
}

// Issue 16, paths: a path the file system cannot follow is the input's fault (exit 1, the path
// named), wherever it is met; a symlink loop was exit 3 in every command.
TEST_F(CheckCommand, SymlinkLoopIsAnInputError) {
  const fs::path loop = dir_ / "loop.json";
  fs::create_symlink(loop.filename(), loop);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_hepaflow({"check", loop.string(), "--quiet"}), kExitInputError);
  const std::string text = testing::internal::GetCapturedStderr();
  EXPECT_NE(text.find(loop.string()), std::string::npos) << text;
  EXPECT_EQ(text.find("internal error"), std::string::npos) << text;
}

// A root of 10 mm and radius 5 mm with `n` daughters of 5 mm and radius 0.5 mm: a star of outlets.
Network star_network(int n) {
  Network network;
  network.name = "star";
  Vessel root;
  root.length = 10.0;
  root.radius_in = root.radius_out = 5.0;
  root.points = {{{0.0, 0.0, 0.0}, 5.0}, {{0.0, 0.0, 10.0}, 5.0}};
  for (int i = 1; i <= n; ++i) root.children.push_back(i);
  network.vessels.push_back(root);
  for (int i = 1; i <= n; ++i) {
    Vessel v;
    v.id = i;
    v.parent = 0;
    v.length = 5.0;
    v.radius_in = v.radius_out = 0.5;
    v.points = {{{0.0, 0.0, 10.0}, 0.5}, {{0.0, 3.0, 14.0}, 0.5}};
    network.vessels.push_back(v);
  }
  return network;
}

// Issue 16, unbounded work: a valid network that no run could hold (20 000 outlets: their structured
// trees' impulse responses and convolutions alone are ~11 GB at the default grid) is said by check,
// which cannot know the parameters solve will get; with a parameter file before it, check refuses it
// as solve would, naming the parameter file and the limit. A network that fits says what its run holds.
TEST_F(CheckCommand, ANetworkTooLargeToSolveIsSaidOrRefused) {
  const fs::path star = dir_ / "star.network.json";
  write_network(star, star_network(20000));
  Progress::set_quiet(false);
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_hepaflow({"check", star.string()}), 0);
  const std::string summary = testing::internal::GetCapturedStdout();
  const std::string warning = testing::internal::GetCapturedStderr();
  Progress::set_quiet(true);
  EXPECT_NE(warning.find(star.string() + ": warning: under the default parameters, `solve` would refuse it "
                                         "(numerics.max_memory_mb)"),
            std::string::npos)
      << warning;
  EXPECT_NE(summary.find("valid network 'star': 20001 vessels, 20000 terminals"), std::string::npos)
      << summary;

  const fs::path small = write("small.toml", "[numerics]\nmax_memory_mb = 100\n");
  const std::string error = stderr_of({"check", small.string(), star.string()});
  EXPECT_NE(error.find(small.string() + ": numerics.max_memory_mb: for " + star.string() +
                       ": the run would hold about "),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("more than the limit 100 MB"), std::string::npos) << error;

  // As solve does, per-vessel and per-terminal overrides must name vessels of the network.
  const fs::path missing = write("missing.toml", "[terminals.99999]\nr_min_cm = 0.02\n");
  const std::string override_error = stderr_of({"check", missing.string(), star.string()});
  EXPECT_NE(override_error.find(missing.string() + ": terminals.99999: is not a terminal vessel"),
            std::string::npos)
      << override_error;

  const fs::path small_star = dir_ / "small_star.network.json";
  write_network(small_star, star_network(3));
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_hepaflow({"check", small_star.string()}), 0);
  const std::string fits = testing::internal::GetCapturedStdout();
  EXPECT_NE(fits.find("under the default parameters a run has "), std::string::npos) << fits;
}

// Issue 16, messages: a path a case file gives for a parameter, inflow or targets file that is a
// folder is the case file's fault, named there, not in the task that later fails to read it.
TEST_F(CheckCommand, ACaseFileGivingAFolderForAParameterFileIsNamed) {
  write_network(dir_ / "net.network.json", star_network(2));
  write("inflow.csv", "t_s,q_ml_per_s\n0,1\n0.615,1\n");
  fs::create_directories(dir_ / "params_folder");
  const fs::path case_file =
      write("case.toml",
            "[case]\nname = \"c\"\nworkspace = \"ws\"\n[input]\nnetworks = { pv = \"net.network.json\" }\n"
            "[[scenario]]\nname = \"a\"\npv = { params = \"params_folder\", inflow = \"inflow.csv\" }\n");
  const std::string error = stderr_of({"check", "--kind", "case", case_file.string()});
  EXPECT_NE(error.find(case_file.string() + ": scenario"), std::string::npos) << error;
  EXPECT_NE(error.find("is a folder, not a file"), std::string::npos) << error;
}

}  // namespace
}  // namespace hepaflow
