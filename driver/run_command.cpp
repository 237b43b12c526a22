#include "driver/run_command.h"

#include <cstdio>
#include <memory>

#include "driver/run.h"
#include "driver/stages.h"
#include "pipeline/error.h"

namespace hepaflow {

void setup_run_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  auto workspace = std::make_shared<std::string>();
  auto from = std::make_shared<std::string>();
  auto only = std::make_shared<std::string>();
  const std::string stages = stage_name_list();
  app.add_option("case", options->case_file, "case file (TOML; see docs/case-file.md)")->required();
  app.add_option("--workspace", *workspace,
                 "workspace folder (default: [case] workspace, or ./workspace beside the case)");
  auto* from_option =
      app.add_option("--from", *from, "rerun this stage and every later one (" + stages + ")");
  app.add_option("--only", *only, "run only this stage's tasks, forced (" + stages + ")")
      ->excludes(from_option);
  app.add_flag("--dry-run", options->policy.dry_run, "validate the case and print the plan; run nothing");
  app.add_option("-j,--jobs", options->policy.jobs,
                 "run up to this many independent tasks at once (networks, scenarios; 1: in order)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.callback([options, workspace, from, only] {
    if (!workspace->empty()) options->workspace = *workspace;
    if (!from->empty()) options->policy.from_stage = stage_named(*from, "--from");
    if (!only->empty()) options->policy.only_stage = stage_named(*only, "--only");
    const auto outcomes = run_case(*options);
    int n_run = 0;
    for (const auto& outcome : outcomes) n_run += outcome.decision == RunDecision::kRun ? 1 : 0;
    std::printf("run: %d of %zu tasks %s\n", n_run, outcomes.size(),
                options->policy.dry_run ? "would run" : "ran; the others were up to date");
  });
}

}  // namespace hepaflow
