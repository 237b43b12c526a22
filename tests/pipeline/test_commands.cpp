// The command line as a user meets it: `hepaflow check` tells each kind of file apart and validates it
// as the command reading it would; bad input is exit code 1 with the file named, never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "app/commands.h"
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

}  // namespace
}  // namespace hepaflow
