#include "segmentation/import_command.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numeric>

#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"
#include "segmentation/surface_union.h"

namespace hepaflow {
namespace {

// The signed volume of each connected piece of `mesh` (pieces joined through shared vertices), mm³.
std::vector<double> piece_volumes_mm3(const TriangleMesh& mesh) {
  std::vector<int> parent(mesh.vertices_mm.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[static_cast<std::size_t>(v)] != v) {
      parent[static_cast<std::size_t>(v)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
      v = parent[static_cast<std::size_t>(v)];
    }
    return v;
  };
  for (const auto& t : mesh.triangles) {
    parent[static_cast<std::size_t>(find(t[0]))] = find(t[1]);
    parent[static_cast<std::size_t>(find(t[1]))] = find(t[2]);
  }
  std::map<int, double> volume;
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices_mm[static_cast<std::size_t>(t[0])];
    const auto& b = mesh.vertices_mm[static_cast<std::size_t>(t[1])];
    const auto& c = mesh.vertices_mm[static_cast<std::size_t>(t[2])];
    volume[find(t[0])] += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                           a[2] * (b[0] * c[1] - b[1] * c[0])) /
                          6.0;
  }
  std::vector<double> volumes;
  volumes.reserve(volume.size());
  for (const auto& [root, v] : volume) volumes.push_back(v);
  return volumes;
}

}  // namespace

ImportResult run_import(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& output,
                        const ImportOptions& options, bool allow_open,
                        const std::optional<double>& union_voxel_mm) {
  const auto start = std::chrono::steady_clock::now();
  ImportResult result;
  TriangleMesh mesh;
  if (union_voxel_mm) {
    // Overlapping parts: each read and checked on its own, then united on voxels.
    std::vector<TriangleMesh> parts;
    for (const auto& file : inputs) {
      parts.push_back(import_surface(file, options, false));
      result.parts_volume_mm3.push_back(signed_volume_mm3(parts.back()));
    }
    SurfaceUnionOptions union_options;
    union_options.voxel_mm = *union_voxel_mm;
    mesh = surface_union(parts, union_options, "union of " + std::to_string(inputs.size()) + " surfaces");
  } else {
    mesh = import_surfaces(inputs, options, allow_open, &result.report);
    // Parts that cross each other cannot be oriented as one surface: orienting them flips one part
    // inside-out, and everything downstream would measure it inverted.
    if (!allow_open) {
      // Several files whose faces cross are overlapping parts: stitched, they bound no one volume.
      require(inputs.size() == 1 || result.report.n_self_intersections == 0, output, "surface",
              "the " + std::to_string(inputs.size()) + " parts cross each other (" +
                  std::to_string(result.report.n_self_intersections) +
                  " pairs of faces intersect), so stitched together they bound no single volume: unite them "
                  "with --union");
      // One input is named itself; several are named by the output they were merged into.
      const std::filesystem::path& named = inputs.size() == 1 ? inputs.front() : output;
      const std::vector<double> volumes = piece_volumes_mm3(mesh);
      double total = 0.0;
      for (double v : volumes) total += std::abs(v);
      require_enclosed_volume(mesh, named);
      // Round-off and flat double-sided pieces enclose about nothing: only a clearly negative piece is
      // inside-out.
      for (double v : volumes) {
        require(v > -1e-6 * total, named, "surface",
                "a piece of the merged surface encloses a negative volume (" + std::to_string(v) +
                    " mm^3: inside-out); the parts overlap or cross, so no orientation fits them all: unite "
                    "them with --union");
      }
    }
  }
  write_surface(output, mesh);
  result.n_vertices = mesh.vertices_mm.size();
  result.n_triangles = mesh.triangles.size();
  result.volume_mm3 = signed_volume_mm3(mesh);
  result.area_mm2 = surface_area_mm2(mesh);

  StageRecord record;
  record.stage = "import";
  record.options = options_to_json(options);
  record.options["allow_open"] = allow_open;
  record.options["union_voxel_mm"] =
      union_voxel_mm ? nlohmann::json(*union_voxel_mm) : nlohmann::json(nullptr);
  record.input_sha256 = hash_inputs(inputs);
  record.outputs = {output.filename().string()};
  record.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::filesystem::path folder =
      output.has_parent_path() ? output.parent_path() : std::filesystem::path(".");
  record_standalone_stage(folder, std::move(record));
  return result;
}

std::string import_summary(const std::filesystem::path& output, const ImportResult& result) {
  const ImportReport& r = result.report;
  char line[512];
  std::snprintf(line, sizeof line,
                "%s: %zu vertices, %zu triangles, %zu holes filled, %zu open boundary loops, %zu components, "
                "volume %.6g mm^3, area %.6g mm^2 (LPS mm; merged %zu vertices, removed %zu degenerate and "
                "%zu duplicate faces, reversed %zu faces)",
                output.c_str(), result.n_vertices, result.n_triangles, r.n_holes_filled, r.n_boundary_loops,
                r.n_components, result.volume_mm3, result.area_mm2, r.n_vertices_merged,
                r.n_degenerate_removed, r.n_duplicates_removed, r.n_faces_flipped);
  return line;
}

void setup_import_command(CLI::App& app) {
  struct State {
    std::vector<std::filesystem::path> inputs;
    std::filesystem::path output;
    ImportOptions options;
    bool no_repair = false;
    bool allow_open = false;
    bool unite = false;
    double union_voxel_mm = 0.3;
  };
  auto state = std::make_shared<State>();
  app.add_option("surfaces", state->inputs, "surface files (.stl .obj .ply .off .vtk .vtp), merged into one")
      ->required();
  app.add_option("--output,-o", state->output, "output surface (.stl binary or .vtp), LPS millimetres")
      ->required();
  add_cli_options(app, state->options);
  app.add_flag("--no-repair", state->no_repair, "refuse a surface with holes or non-manifold vertices");
  app.add_flag("--allow-open", state->allow_open,
               "accept an open surface (vessel ends cut open); its boundary loops are kept");
  app.add_flag("--union", state->unite,
               "the files are overlapping closed parts of one tree: return their union (voxelised at "
               "--union-voxel-mm, then contoured and smoothed)");
  app.add_option("--union-voxel-mm", state->union_voxel_mm, "voxel edge for --union, mm")
      ->capture_default_str();
  app.callback([state] {
    ImportOptions options = state->options;
    if (state->no_repair) options.repair = false;
    require(!(state->unite && state->allow_open),
            "--union needs closed parts: it cannot go with --allow-open");
    // Checked whether or not --union is given: a bad value is a mistake either way.
    require(std::isfinite(state->union_voxel_mm) && state->union_voxel_mm > 0.0,
            "--union-voxel-mm: must be a positive number of mm, got " + format_number(state->union_voxel_mm));
    const ImportResult result =
        run_import(state->inputs, state->output, options, state->allow_open,
                   state->unite ? std::optional<double>(state->union_voxel_mm) : std::nullopt);
    std::printf("%s\n", import_summary(state->output, result).c_str());
    if (state->unite) {
      double sum = 0.0;
      for (double v : result.parts_volume_mm3) sum += v;
      std::printf("union: %.6g mm^3 from parts of %.6g mm^3 in all (their overlap counted once)\n",
                  result.volume_mm3, sum);
    }
  });
}

}  // namespace hepaflow
