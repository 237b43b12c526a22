// The graph stage: centerlines -> labeled directed tree -> network file, VTP view and vessel table.
//
//   read centerlines, bring them to one path per outlet (centerline_io.h)
//   build the tree and remove tiny cycles (tree_builder.h)
//   measure lengths and changepoint radii (changepoints.h)
//   remove spurious short terminal branches, judged as traced (cleaning.h)
//   correct the junctions to the ostia, merging junctions too close to be two (junction_correction.h),
//   and measure again
//   optionally scale to a patient (allometric.h)
//   write <stem>.network.json, <stem>.vtp and <stem>.vessels.csv, and the manifest record
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "graph/allometric.h"
#include "graph/changepoints.h"
#include "graph/cleaning.h"
#include "graph/junction_correction.h"
#include "graph/network.h"
#include "graph/polyline.h"
#include "graph/tree_builder.h"

namespace hepaflow {

struct GraphOptions {
  // Network name written into the file (empty: the output file name without .network.json).
  std::string name;
  // Move each junction to the centre of the daughters' ostia (off: keep where centerlines diverge).
  bool correct_junctions = true;
  TreeBuildOptions tree;                // how centerlines are split into vessels
  JunctionCorrectionOptions junctions;  // where the ostia are
  ChangepointOptions radii;             // how radii are estimated
  CleaningOptions cleaning;             // which branches are spurious
  AllometricOptions scaling;            // optional scaling to a patient

  template <class Fields>
  void fields(Fields& f) {
    f("name", name, "network name (default: the output file name without .network.json)");
    f("correct_junctions", correct_junctions, "move each junction to the centre of the daughters' ostia");
    tree.fields(f);
    junctions.fields(f);
    radii.fields(f);
    cleaning.fields(f);
    scaling.fields(f);
  }
  void check() const;
};

struct GraphResult {
  Network network;
  std::vector<std::string> removals;  // tiny cycles, duplicate paths, spurious branches, merged junctions
  std::vector<JunctionShift> junction_shifts;
};

// The stage in memory: from paths (one per outlet, from the inlet) to the measured, cleaned and
// (optionally) scaled network. `file` names the centerline source in errors.
GraphResult build_network(const std::vector<CenterlinePolyline>& paths, LengthUnit length_unit,
                          const GraphOptions& options, const std::filesystem::path& file);

struct GraphOutputs {
  std::filesystem::path network;  // <stem>.network.json
  std::filesystem::path vtp;      // <stem>.vtp, the centerlines coloured by vessel id
  std::filesystem::path table;    // <stem>.vessels.csv
};

// Where the outputs go for `network_file` (its folder, its name without .network.json).
GraphOutputs graph_output_paths(const std::filesystem::path& network_file);

// Writes the vessel table: id, parent (-1 for the root), n_daughters, daughter_1..daughter_k (-1
// where none), length, r_in, r_out, r_sd, with the unit in each header name (length_mm, ...).
void write_vessel_table(const std::filesystem::path& file, const Network& network);

// The whole stage on files; prints the removals and a summary, records the manifest beside the outputs.
GraphResult run_graph_stage(const std::filesystem::path& centerlines_file,
                            const std::filesystem::path& network_file, const GraphOptions& options);

}  // namespace hepaflow
