#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pipeline/atomic_file.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

class TempDir {
 public:
  TempDir()
      : path_(std::filesystem::temp_directory_path() /
              ("hepaflow-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++))) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

TEST(Error, NamesFileItemAndProblem) {
  const Error error("net.json", "vessel 3", "radius_in must be positive");
  EXPECT_STREQ(error.what(), "net.json: vessel 3: radius_in must be positive");
  EXPECT_STREQ(Error("bad value").what(), "bad value");
}

TEST(AtomicFile, WritesAndLeavesNothingBehindOnFailure) {
  TempDir dir;
  const auto file = dir.path() / "sub" / "out.csv";
  write_text_atomically(file, "a,b\n1,2\n");
  EXPECT_EQ(read_text_file(file), "a,b\n1,2\n");
  EXPECT_THROW(write_stream_atomically(file,
                                       [](std::ostream& out) {
                                         out << "half";
                                         throw Error("writer failed");
                                       }),
               Error);
  // The old content survives and no temporary file is left.
  EXPECT_EQ(read_text_file(file), "a,b\n1,2\n");
  int n_files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(file.parent_path()))
    ++n_files;
  EXPECT_EQ(n_files, 1);
}

TEST(AtomicFile, TemporaryNameKeepsExtensions) {
  TempDir dir;
  std::filesystem::path seen;
  write_atomically(dir.path() / "mask.nii.gz", [&](const std::filesystem::path& temporary) {
    seen = temporary;
    std::ofstream(temporary) << "x";
  });
  EXPECT_TRUE(seen.string().ends_with(".nii.gz"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "mask.nii.gz"));
}

TEST(Csv, RoundTripAndErrorsNameTheLine) {
  TempDir dir;
  const auto file = dir.path() / "q.csv";
  write_csv(file, {{"t_s", "q_ml_per_s"}, {{0.0, 1.5}, {0.1, 2.5}}}, {"flow in mL/s"});
  const CsvTable table = read_csv(file);
  ASSERT_EQ(table.rows.size(), 2U);
  EXPECT_DOUBLE_EQ(table.column_values("q_ml_per_s", file)[1], 2.5);
  EXPECT_THROW(table.column("missing", file), Error);

  write_text_atomically(file, "t_s,q\n0,1\n0.1,abc\n");
  try {
    read_csv(file);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3, column q"), std::string::npos) << e.what();
  }
  write_text_atomically(file, "t_s,q\n");
  EXPECT_THROW(read_csv(file), Error);
}

// The Error read_csv throws on `file`; a failed expectation (and an empty Error) if it reads it.
Error csv_error_of(const std::filesystem::path& file) {
  try {
    read_csv(file);
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << file << " was read";
  return Error(file, "", "");
}

// Issue 16: a table that write_csv wrote and that lost rows at a line boundary (a copy cut short, half
// a terminal file) read as a whole one. write_csv declares its rows; read_csv holds the file to them.
TEST(Csv, ATableCutShortAtALineIsRefused) {
  TempDir dir;
  const auto file = dir.path() / "terminals.csv";
  write_csv(file, {{"vessel_id", "q"}, {{1, 0.5}, {2, 0.25}, {3, 0.25}}}, {"flow in mL/s"});
  std::string text = read_text_file(file);
  EXPECT_NE(text.find("# rows: 3\n"), std::string::npos) << text;
  EXPECT_EQ(read_csv(file).rows.size(), 3U);
  text.erase(text.rfind("3,0.25\n"));  // the last row gone
  write_text_atomically(file, text);
  const Error short_of_a_row = csv_error_of(file);
  EXPECT_EQ(short_of_a_row.item(), "rows");
  EXPECT_NE(short_of_a_row.problem().find("declares 3 data rows"), std::string::npos)
      << short_of_a_row.what();
  EXPECT_NE(short_of_a_row.problem().find("holds 2"), std::string::npos) << short_of_a_row.what();
  // Tables from elsewhere declare nothing and are read as they are.
  write_text_atomically(file, "vessel_id,q\n1,0.5\n");
  EXPECT_EQ(read_csv(file).rows.size(), 1U);
}

// Issue 16: a file whose end a crash left as a run of NUL bytes read as valid: strtod stopped at the
// NUL inside "0.1908\0\0...2" and took 0.1908. No text hepaflow reads holds a NUL byte.
TEST(Csv, NulBytesAreRefusedNamingTheLine) {
  TempDir dir;
  const auto file = dir.path() / "inflow.csv";
  write_text_atomically(file, std::string("t_s,q_ml_per_s\n0,1\n0.19") + std::string(4, '\0') + "2,3\n");
  const Error nul = csv_error_of(file);
  EXPECT_EQ(nul.item(), "line 3 (byte 24)");
  EXPECT_NE(nul.problem().find("NUL byte"), std::string::npos) << nul.what();
  EXPECT_EQ(read_file_bytes(file).size(), 31U);  // binary reads take them as they are
}

// strtod reads "nan", "inf", "-Infinity" in any case as numbers; a table cell must be finite.
TEST(Csv, NonFiniteCellsAreRefusedNamingLineAndColumn) {
  TempDir dir;
  const auto file = dir.path() / "inflow.csv";
  for (const std::string cell : {"nan", "NaN", "inf", "-inf", "-Infinity", "+INF", "nan(0x1)"}) {
    write_text_atomically(file, "# t in s\nt_s,q_ml_per_s\n0,1\n0.5," + cell + "\n");
    try {
      read_csv(file);
      ADD_FAILURE() << "'" << cell << "' accepted as a number";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.item(), "line 4, column q_ml_per_s") << e.what();
      EXPECT_NE(e.problem().find("'" + cell + "' is not finite"), std::string::npos) << e.what();
    }
  }
}

enum class Law { kLinear, kExponential };
inline std::array<std::pair<Law, const char*>, 2> enum_names(Law) {
  return {{{Law::kLinear, "linear"}, {Law::kExponential, "exponential"}}};
}

struct DemoOptions {
  double step_mm = 0.5;
  int n_iterations = 10;
  bool verbose = false;
  Law law = Law::kLinear;
  std::filesystem::path input;
  std::vector<double> window = {1.0, 2.0};
  template <class Fields>
  void fields(Fields& f) {
    f("step_mm", step_mm, "step (mm)");
    f("n_iterations", n_iterations, "iterations");
    f("verbose", verbose, "talk");
    f("law", law, "wall law");
    f("input", input, "input file");
    f("window", window, "window");
  }
};

TEST(Options, ReadFromTomlWithRelativePathsAndUnknownKeys) {
  TempDir dir;
  const auto file = dir.path() / "case.toml";
  write_text_atomically(file,
                        "[demo]\nstep_mm = 2\nlaw = \"exponential\"\ninput = \"ct.nii.gz\"\n"
                        "window = [3.0, 4.5]\n");
  const toml::value root = parse_toml_file(file);
  DemoOptions options;
  read_options(toml_section(root.as_table(), "demo", file), options, file, "demo", dir.path());
  EXPECT_DOUBLE_EQ(options.step_mm, 2.0);
  EXPECT_EQ(options.law, Law::kExponential);
  EXPECT_EQ(options.input, dir.path() / "ct.nii.gz");
  EXPECT_EQ(options.window, (std::vector<double>{3.0, 4.5}));
  EXPECT_EQ(options_to_json(options)["law"], "exponential");

  write_text_atomically(file, "[demo]\nstepmm = 2\n");
  const toml::value bad = parse_toml_file(file);
  try {
    read_options(toml_section(bad.as_table(), "demo", file), options, file, "demo", dir.path());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "demo.stepmm");
  }
  write_text_atomically(file, "[demo]\nlaw = \"cubic\"\n");
  const toml::value bad_enum = parse_toml_file(file);
  EXPECT_THROW(
      read_options(toml_section(bad_enum.as_table(), "demo", file), options, file, "demo", dir.path()),
      Error);
  write_text_atomically(file, "[demo]\nstep_mm = \"big\"\n");
  const toml::value bad_type = parse_toml_file(file);
  EXPECT_THROW(
      read_options(toml_section(bad_type.as_table(), "demo", file), options, file, "demo", dir.path()),
      Error);
}

// Issue 16: inf passes most range checks (inf > 0) and then overflows a size far from the option, so
// no declared number may be NaN or infinite, in a file (vectors too) or on the command line.
TEST(Options, NonFiniteNumbersAreRefusedNamingTheKey) {
  TempDir dir;
  const auto file = dir.path() / "case.toml";
  const auto item_of_error = [&](const std::string& text) -> std::string {
    write_text_atomically(file, text);
    const toml::value root = parse_toml_file(file);
    DemoOptions options;
    try {
      read_options(toml_section(root.as_table(), "demo", file), options, file, "demo", dir.path());
    } catch (const Error& e) {
      EXPECT_NE(e.problem().find("finite"), std::string::npos) << e.what();
      return e.item();
    }
    return "accepted";
  };
  EXPECT_EQ(item_of_error("[demo]\nstep_mm = inf\n"), "demo.step_mm");
  EXPECT_EQ(item_of_error("[demo]\nstep_mm = nan\n"), "demo.step_mm");
  EXPECT_EQ(item_of_error("[demo]\nwindow = [1.0, -inf]\n"), "demo.window[1]");

  for (const std::string value : {"inf", "-inf", "nan", "1e400"}) {
    DemoOptions options;
    CLI::App app;
    add_cli_options(app, options);
    try {
      app.parse(std::vector<std::string>{value, "--step-mm"});  // CLI11 takes the arguments reversed
      ADD_FAILURE() << "--step-mm " << value << " was accepted";
    } catch (const OptionError& e) {
      EXPECT_EQ(std::string(e.as_flags().what()), "--step-mm: must be a finite number, got '" + value + "'");
    }
  }
  // Finite values, and integers, are untouched.
  DemoOptions options;
  CLI::App app;
  add_cli_options(app, options);
  app.parse(std::vector<std::string>{"1e300", "--step-mm", "-3", "--n-iterations"});
  EXPECT_EQ(options.step_mm, 1e300);
  EXPECT_EQ(options.n_iterations, -3);
  // An integer that overflows its type is refused (CLI11 saturated it: a seed of 1e20 ran as 2^64 - 1).
  DemoOptions overflowing;
  CLI::App overflow_app;
  add_cli_options(overflow_app, overflowing);
  try {
    overflow_app.parse(std::vector<std::string>{"99999999999999999999", "--n-iterations"});
    ADD_FAILURE() << "an overflowing --n-iterations was accepted as " << overflowing.n_iterations;
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.as_flags().what()).find("--n-iterations: must be an integer between"),
              std::string::npos)
        << e.as_flags().what();
  }
}

TEST(Options, CommandLineFlagsFromTheSameDeclaration) {
  DemoOptions options;
  CLI::App app;
  add_cli_options(app, options);
  std::vector<std::string> args = {"--window", "5,6", "--law", "exponential", "--step-mm", "0.25"};
  std::reverse(args.begin(), args.end());
  app.parse(args);
  EXPECT_DOUBLE_EQ(options.step_mm, 0.25);
  EXPECT_EQ(options.law, Law::kExponential);
  EXPECT_EQ(options.window, (std::vector<double>{5.0, 6.0}));
}

// A check() names options by their declared keys; the user sees what they wrote: a flag on the
// command line, `section.key` in a case file.
TEST(Options, BadValuesAreNamedAsTheUserWroteThem) {
  const OptionError error("tip_min_branch_radii", "must be at least {tip_coverage_radii}");
  const Error on_command_line = error.as_flags();
  EXPECT_EQ(std::string(on_command_line.what()),
            "--tip-min-branch-radii: must be at least --tip-coverage-radii");
  const Error in_case = error.in_file("case.toml", "centerlines.portal_vein");
  EXPECT_EQ(in_case.file(), "case.toml");
  EXPECT_EQ(std::string(in_case.what()),
            "case.toml: centerlines.portal_vein.tip_min_branch_radii: must be at least "
            "centerlines.portal_vein.tip_coverage_radii");
  EXPECT_THROW(require_option(false, "step_mm", "must be positive"), OptionError);
  EXPECT_NO_THROW(require_option(true, "step_mm", "must be positive"));

  DemoOptions options;
  options.verbose = true;
  CLI::App app_on;
  add_cli_options(app_on, options);
  EXPECT_NE(app_on.help().find("--verbose=false turns off"), std::string::npos) << app_on.help();
}

// Found by fuzz/fuzz_parameters.cpp and fuzz_case_file.cpp: toml11 overflowed the stack on deep
// nesting and read past its buffer on invalid UTF-8 in a literal string. Both are refused first.
TEST(Options, TomlFilesTooDeepOrNotUtf8AreErrors) {
  TempDir dir;
  const auto file = dir.path() / "bad.toml";
  auto expect_error = [&](const std::string& text, const std::string& item, const std::string& problem) {
    std::ofstream(file, std::ios::binary) << text;
    try {
      parse_toml_file(file);
      ADD_FAILURE() << "accepted: " << text.substr(0, 60);
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.item(), item) << e.what();
      EXPECT_NE(e.problem().find(problem), std::string::npos) << e.what();
    }
  };
  expect_error("a = " + std::string(100000, '[') + std::string(100000, ']') + "\n", "",
               "nested more than 64");
  std::string inline_tables = "a = ";
  for (int i = 0; i < 50000; ++i) inline_tables += "{b = ";
  expect_error(inline_tables + "1" + std::string(50000, '}') + "\n", "", "nested more than 64");
  expect_error("[wall]\nname = 'caf\xe9'\n", "line 2", "not UTF-8");            // Latin-1, not UTF-8
  expect_error("# ok\n\n[flow]\nx = '\xe0\x98\xd3'\n", "line 4", "not UTF-8");  // bad continuation byte
  expect_error("x = '\xed\xa0\x80'\n", "line 1", "not UTF-8");                  // a UTF-16 surrogate
  expect_error("x = 1\n\xf0\x9f\x98", "line 2", "not UTF-8");                   // truncated at the end
  std::filesystem::create_directories(dir.path() / "folder.toml");
  try {
    parse_toml_file(dir.path() / "folder.toml");
    ADD_FAILURE() << "a folder was read as an empty TOML file";
  } catch (const Error& e) {
    EXPECT_NE(e.problem().find("is a folder"), std::string::npos) << e.what();
  }
}

// The depth check reads brackets in strings and comments as text, and UTF-8 passes.
TEST(Options, TomlNestingCountsOnlyArraysAndTables) {
  TempDir dir;
  const auto file = dir.path() / "ok.toml";
  const std::string brackets(100, '[');
  std::ofstream(file) << "# " << brackets << "\n"
                      << "[[scenario]]\nname = \"" << brackets << " \\\" [\"  # " << brackets << "\n"
                      << "literal = '" << brackets << "'\n"
                      << "multi = \"\"\"\n"
                      << brackets << "\n\"\"\"\n"
                      << "unit = \"\xc2\xb5m, \xe2\x80\x94 \xf0\x9f\xa9\xb8\"\n"
                      << "seeds = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]\n";
  const toml::value root = parse_toml_file(file);
  const toml::table& scenario = root.at("scenario").as_array().at(0).as_table();
  EXPECT_EQ(scenario.at("name").as_string().str, brackets + " \" [");
  EXPECT_EQ(scenario.at("literal").as_string().str, brackets);
  EXPECT_EQ(scenario.at("unit").as_string().str, "\xc2\xb5m, \xe2\x80\x94 \xf0\x9f\xa9\xb8");
  EXPECT_EQ(scenario.at("seeds").as_array().size(), 2U);
}

TEST(Manifest, Sha256KnownVectorAndRoundTrip) {
  // FIPS 180-2 test vector.
  EXPECT_EQ(sha256_of_text("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  TempDir dir;
  const auto input = dir.path() / "in.txt";
  write_text_atomically(input, "abc");
  EXPECT_EQ(sha256_of_file(input), sha256_of_text("abc"));

  Manifest manifest;
  StageRecord record;
  record.stage = "solve";
  record.options = {{"points_per_cm", 10}};
  record.input_sha256 = hash_inputs({input});
  record.wall_time_s = 1.5;
  manifest.record(record);
  manifest.save(dir.path() / "manifest.json");
  const Manifest loaded = Manifest::load(dir.path() / "manifest.json");
  ASSERT_NE(loaded.find("solve"), nullptr);
  EXPECT_EQ(loaded.find("solve")->input_sha256.at(input.string()), sha256_of_text("abc"));
  EXPECT_EQ(loaded.find("solve")->version, hepaflow_version());

  write_text_atomically(dir.path() / "manifest.json", "{ not json");
  EXPECT_THROW(Manifest::load(dir.path() / "manifest.json"), Error);
}

}  // namespace
}  // namespace hepaflow
