#include "perfusion/command.h"

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "perfusion/perfuse.h"
#include "perfusion/terminals.h"
#include "pipeline/error.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

struct PerfuseCommand {
  PerfuseInputs inputs;
  PerfuseOptions options;
  std::optional<double> reference_flow;  // --reference-flow, the short spelling of --reference-flow-ml-s
};

struct KlCommand {
  std::vector<std::string> cases;
  std::vector<std::string> references;
  std::vector<std::string> quantities = {"flow_ml_s", "pressure_mmHg"};
  std::filesystem::path output = "kl.csv";
  KlOptions options;
};

KlCase kl_case(const std::string& spec) {
  const auto [name, folder] = parse_named_path(spec);
  return {name, folder};
}

}  // namespace

void setup_perfuse_command(CLI::App& app) {
  auto command = std::make_shared<PerfuseCommand>();
  app.add_option(
         "--terminals", command->inputs.terminals,
         "a solver terminals.csv (vessel_id,x_mm,y_mm,z_mm,q_mean_ml_s,p_mean_mmHg), one per network; "
         "NAME=PATH names the network")
      ->required();
  app.add_option("--tissue", command->inputs.tissue, "tissue points, LPS mm (PLY, CSV x,y,z, or VTP)")
      ->required();
  app.add_option("--output", command->inputs.output, "output folder")->required();
  app.add_option("--reference-flow", command->reference_flow, "same as --reference-flow-ml-s (mL/s)");
  add_cli_options(app, command->options);
  app.callback([command] {
    PerfuseOptions options = command->options;
    if (command->reference_flow) {
      require(!options.reference_flow_ml_s || *options.reference_flow_ml_s == *command->reference_flow,
              "perfuse: --reference-flow and --reference-flow-ml-s disagree");
      options.reference_flow_ml_s = command->reference_flow;
    }
    const PerfuseSummary summary = run_perfuse(command->inputs, options);
    std::printf(
        "perfuse: %zu tissue points (%.4g mL at %.4g mm^3 each), %zu outlets, total terminal flow %.4g mL/s, "
        "reference flow %.4g mL/s\n",
        summary.n_points, summary.tissue_volume_ml, summary.voxel_volume_mm3, summary.n_outlets,
        summary.total_flow_ml_s, summary.reference_flow_ml_s);
    for (const ExcludedOutlet& e : summary.excluded) {
      std::printf(
          "perfuse: %s vessel %d: outlet at (%.1f, %.1f, %.1f) mm lies %.1f mm from the tissue: left out of "
          "the maps with its %.4g mL/s\n",
          e.network.c_str(), e.vessel_id, e.outlet_mm[0], e.outlet_mm[1], e.outlet_mm[2], e.distance_mm,
          e.q_mean_ml_s);
    }
    if (summary.n_empty_territories > 0) {
      std::printf("perfuse: %zu outlets feed no tissue point (their %.4g mL/s reach no tissue)\n",
                  summary.n_empty_territories, summary.unmapped_flow_ml_s);
    }
    std::printf("perfuse: wrote %zu files to %s\n", summary.outputs.size(), command->inputs.output.c_str());
  });
}

void setup_kl_command(CLI::App& app) {
  auto command = std::make_shared<KlCommand>();
  app.add_option("cases", command->cases,
                 "perfuse output folders (NAME=DIR to name one); without --reference exactly two, A then B")
      ->required();
  app.add_option("--reference", command->references,
                 "a reference (\"true\") case compared with every case; repeat for several (the paper: DORV, "
                 "then healthy HLHS)")
      // One folder per --reference, so that the case folders after it stay positional.
      ->allow_extra_args(false);
  app.add_option("--quantities", command->quantities, "tissue.vtp point arrays to compare")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--output", command->output, "CSV of case_a,case_b,quantity,kl")->capture_default_str();
  add_cli_options(app, command->options);
  app.callback([command] {
    std::vector<KlCase> references;
    std::vector<KlCase> cases;
    if (command->references.empty()) {
      require(command->cases.size() == 2,
              "kl: give two folders (A B), or --reference A and the folders to compare with it");
      references.push_back(kl_case(command->cases[0]));
      cases.push_back(kl_case(command->cases[1]));
    } else {
      for (const std::string& spec : command->references) references.push_back(kl_case(spec));
      for (const std::string& spec : command->cases) cases.push_back(kl_case(spec));
    }
    const std::vector<KlRow> rows = compare_cases(references, cases, command->quantities, command->options);
    require(!rows.empty(), "kl: every case is its own reference; nothing to compare");
    write_kl_csv(command->output, rows, command->options);
    std::printf("D_KL(reference || case), nats:\n%s", kl_table(rows).c_str());
    std::printf("kl: wrote %s\n", command->output.c_str());
  });
}

}  // namespace hepaflow
