#include "perfusion/perfuse.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <tuple>

#include "perfusion/mapping.h"
#include "pipeline/atomic_file.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/format.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

constexpr double kMlPerMm3 = 1e-3;

std::vector<TerminalSet> read_networks(const std::vector<std::string>& specs) {
  require(!specs.empty(), "perfuse: no terminal files given (--terminals)");
  std::vector<TerminalSet> networks;
  std::set<std::string> names;
  for (const std::string& spec : specs) {
    auto [name, file] = parse_named_path(spec);
    // Two networks of the same name would write the same arrays: number the later ones.
    const std::string base = name;
    for (int copy = 2; !names.insert(name).second; ++copy) name = base + "_" + std::to_string(copy);
    networks.push_back(read_terminals(file, name));
  }
  return networks;
}

double sum_of_flows(const std::vector<TerminalSet>& networks) {
  double total_ml_s = 0.0;
  for (const TerminalSet& network : networks) {
    for (const Terminal& t : network.terminals) total_ml_s += t.q_mean_ml_s;
  }
  return total_ml_s;
}

std::vector<double> scaled(std::vector<double> values, double factor) {
  for (double& value : values) value *= factor;
  return values;
}

void write_territories(const std::filesystem::path& file, const TerritoryMap& map,
                       const std::vector<TerminalSet>& networks, const std::string& what) {
  std::vector<double> sum_distance_mm(map.outlets.size(), 0.0);
  for (std::size_t point_idx = 0; point_idx < map.nearest.outlet_idx.size(); ++point_idx) {
    sum_distance_mm[map.nearest.outlet_idx[point_idx]] += map.nearest.distance_mm[point_idx];
  }
  CsvTable table;
  table.header = {"vessel_id", "n_points",    "volume_ml",       "q_ml_s",
                  "p_mmHg",    "network_idx", "mean_distance_mm"};
  for (std::size_t k = 0; k < map.outlets.size(); ++k) {
    const Outlet& outlet = map.outlets[k];
    const double mean_distance_mm =
        map.n_points[k] > 0 ? sum_distance_mm[k] / static_cast<double>(map.n_points[k]) : 0.0;
    table.rows.push_back({static_cast<double>(outlet.terminal.vessel_id),
                          static_cast<double>(map.n_points[k]), map.territory_volume_ml(k),
                          outlet.terminal.q_mean_ml_s, outlet.terminal.p_mean_mmHg,
                          static_cast<double>(outlet.network_idx), mean_distance_mm});
  }
  std::vector<std::string> comments = {
      "territories of " + what + ": the tissue points whose nearest terminal outlet is vessel_id",
      "volume_ml = n_points x voxel volume (" + std::to_string(map.voxel_volume_mm3) +
          " mm^3); q_ml_s, p_mmHg: the terminal's mean flow and pressure; mean_distance_mm: point to outlet",
  };
  // The terminal files relative to this one, so that the same inputs give the same bytes wherever the
  // folders are.
  const std::filesystem::path here = std::filesystem::absolute(file).parent_path();
  for (std::size_t i = 0; i < networks.size(); ++i) {
    const std::filesystem::path source =
        std::filesystem::absolute(networks[i].file).lexically_proximate(here);
    comments.push_back("network_idx " + std::to_string(i) + " = " + networks[i].name + " (" +
                       source.string() + ")");
  }
  write_csv(file, table, comments);
}

// The colour bar of `values`, with the ends the options set (`min_key`, `max_key`); one end set past
// the data's other end is an Error naming the option.
ColourScale scale_with(const std::vector<double>& values, const std::string& unit, std::optional<double> min,
                       std::optional<double> max, const std::string& min_key, const std::string& max_key) {
  ColourScale scale = colour_scale_of(values, unit);
  if (min) scale.min = *min;
  if (max) scale.max = *max;
  require_option(scale.max > scale.min, max ? max_key : min_key,
                 "leaves the colour bar empty: it would run from " + format_number(scale.min) + " to " +
                     format_number(scale.max) + " " + unit + " (the unset end is the data's)");
  return scale;
}

}  // namespace

void PerfuseOptions::check() const {
  if (reference_flow_ml_s) {
    require_option(std::isfinite(*reference_flow_ml_s) && *reference_flow_ml_s > 0.0, "reference_flow_ml_s",
                   "must be positive, got " + std::to_string(*reference_flow_ml_s));
  }
  require_option(std::isfinite(voxel_volume_mm3) && voxel_volume_mm3 >= 0.0, "voxel_volume_mm3",
                 "must be non-negative (0 = from the grid)");
  require_option(std::isfinite(frame_tolerance) && frame_tolerance >= 0.0, "frame_tolerance",
                 "must be non-negative");
  require_option(std::isfinite(max_outlet_distance_mm) && max_outlet_distance_mm >= 0.0,
                 "max_outlet_distance_mm", "must be non-negative (0 keeps every outlet)");
  if (flow_min_ml_s && flow_max_ml_s) {
    require_option(*flow_min_ml_s < *flow_max_ml_s, "flow_min_ml_s", "must be below {flow_max_ml_s}");
  }
  if (pressure_min_mmHg && pressure_max_mmHg) {
    require_option(*pressure_min_mmHg < *pressure_max_mmHg, "pressure_min_mmHg",
                   "must be below {pressure_max_mmHg}");
  }
  render.check();
}

std::vector<ExcludedOutlet> exclude_far_outlets(std::vector<TerminalSet>& networks,
                                                const std::vector<Point3>& tissue,
                                                const std::filesystem::path& tissue_file,
                                                double max_distance_mm) {
  std::vector<ExcludedOutlet> excluded;
  if (max_distance_mm <= 0.0 || tissue.empty()) return excluded;
  for (TerminalSet& network : networks) {
    if (network.terminals.empty()) continue;
    std::vector<Point3> outlets;
    for (const Terminal& t : network.terminals) outlets.push_back(t.outlet_mm);
    // The nearest tissue point of each outlet: the same search with the roles swapped.
    const NearestOutlets nearest = nearest_outlets(outlets, tissue);
    std::vector<Terminal> kept;
    for (std::size_t k = 0; k < network.terminals.size(); ++k) {
      const Terminal& t = network.terminals[k];
      if (nearest.distance_mm[k] <= max_distance_mm) {
        kept.push_back(t);
        continue;
      }
      excluded.push_back({network.name, t.vessel_id, t.outlet_mm, nearest.distance_mm[k], t.q_mean_ml_s});
    }
    // Outlets outside the liver are some of a network's, not all: with none near, the frames differ.
    require(!kept.empty(), network.file, "terminals",
            "none of the " + std::to_string(network.terminals.size()) + " outlets lies within " +
                std::to_string(max_distance_mm) + " mm of the tissue " + tissue_file.string() +
                ": inputs in different frames? (both must be LPS mm)");
    network.terminals = std::move(kept);
  }
  return excluded;
}

void check_same_frame(const std::vector<Point3>& tissue, const std::filesystem::path& tissue_file,
                      const std::vector<TerminalSet>& networks, double tolerance) {
  const BoundingBox box = bounding_box(tissue);
  const double allowed_mm = tolerance * box.diagonal_mm();
  for (const TerminalSet& network : networks) {
    std::size_t n_outside = 0;
    const Terminal* worst = nullptr;
    double worst_mm = 0.0;
    for (const Terminal& terminal : network.terminals) {
      const double outside_mm = box.distance_mm(terminal.outlet_mm);
      if (outside_mm <= allowed_mm) continue;
      ++n_outside;
      if (outside_mm > worst_mm) {
        worst_mm = outside_mm;
        worst = &terminal;
      }
    }
    if (worst == nullptr) continue;
    char box_text[200];
    std::snprintf(box_text, sizeof box_text, "[%.1f, %.1f] x [%.1f, %.1f] x [%.1f, %.1f] mm", box.min_mm[0],
                  box.max_mm[0], box.min_mm[1], box.max_mm[1], box.min_mm[2], box.max_mm[2]);
    char problem[400];
    std::snprintf(problem, sizeof problem,
                  "outlet at (%.1f, %.1f, %.1f) mm lies %.1f mm outside the bounding box of the tissue %s %s "
                  "(allowed %.1f mm); %zu of %zu terminals are outside: inputs in different frames? (both "
                  "must be LPS mm)",
                  worst->outlet_mm[0], worst->outlet_mm[1], worst->outlet_mm[2], worst_mm,
                  tissue_file.string().c_str(), box_text, allowed_mm, n_outside, network.terminals.size());
    throw Error(network.file, "vessel " + std::to_string(worst->vessel_id), problem);
  }
}

double tissue_voxel_volume_mm3(const std::vector<Point3>& tissue, const std::filesystem::path& tissue_file,
                               double voxel_volume_mm3) {
  if (voxel_volume_mm3 > 0.0) return voxel_volume_mm3;
  const auto spacing = grid_spacing_mm(tissue);
  if (!spacing) {
    throw Error(tissue_file, "points",
                "do not lie on an axis-aligned grid, so the volume a point stands for is unknown: give "
                "--voxel-volume-mm3");
  }
  return (*spacing)[0] * (*spacing)[1] * (*spacing)[2];
}

namespace {

// The tissue's point count and volume, the terminal flows and the reference flow that normalises them.
void summarise_tissue_and_flow(const std::vector<Point3>& tissue, const std::vector<TerminalSet>& networks,
                               const std::filesystem::path& tissue_file, const PerfuseOptions& options,
                               PerfuseSummary& summary) {
  summary.n_points = tissue.size();
  summary.voxel_volume_mm3 = tissue_voxel_volume_mm3(tissue, tissue_file, options.voxel_volume_mm3);
  summary.tissue_volume_ml = static_cast<double>(tissue.size()) * summary.voxel_volume_mm3 * kMlPerMm3;
  summary.total_flow_ml_s = sum_of_flows(networks);
  summary.reference_flow_ml_s = options.reference_flow_ml_s.value_or(summary.total_flow_ml_s);
  if (!(summary.reference_flow_ml_s > 0.0)) {
    // Name the terminal files whose flows were summed (one when there is one network).
    std::string files;
    for (const TerminalSet& set : networks) files += (files.empty() ? "" : ", ") + set.file.string();
    const std::filesystem::path file = networks.size() == 1 ? networks.front().file : std::filesystem::path{};
    throw Error(file, "q_mean_ml_s",
                "the terminals' flows add up to " + format_number(summary.total_flow_ml_s) + " mL/s" +
                    (networks.size() == 1 ? "" : " over " + files) +
                    ", not a positive flow to normalise them by: give --reference-flow-ml-s");
  }
}

// The point arrays of the combined map (every point fed by the nearest outlet of any network).
std::vector<PointArray> combined_arrays(const TerritoryMap& combined, const std::vector<double>& flow_ml_s,
                                        const std::vector<double>& pressure_mmHg,
                                        double reference_flow_ml_s) {
  const double per_reference = 1.0 / reference_flow_ml_s;
  return {
      {"flow_ml_s", flow_ml_s, false},
      {"flow_normalised", scaled(flow_ml_s, per_reference), false},
      {"pressure_mmHg", pressure_mmHg, false},
      {"territory", combined.territory_id(), true},
      {"network", combined.network_idx(), true},
      {"distance_mm", combined.nearest.distance_mm, false},
      {"perfusion_ml_s_per_ml", combined.perfusion_ml_s_per_ml(), false},
  };
}

// With several networks, the map of each alone (the liver's dual supply): its arrays, its
// territories_N.csv, and the total perfusion of every point by all networks together.
void add_single_network_maps(const std::vector<Point3>& tissue, const std::vector<TerminalSet>& networks,
                             double voxel_volume_mm3, const std::filesystem::path& out,
                             std::vector<PointArray>& arrays, std::vector<std::filesystem::path>& written) {
  std::vector<double> total_perfusion(tissue.size(), 0.0);
  for (std::size_t network_idx = 0; network_idx < networks.size(); ++network_idx) {
    const TerritoryMap alone = map_territories(tissue, networks, voxel_volume_mm3, network_idx);
    const std::string& name = networks[network_idx].name;
    std::vector<double> perfusion = alone.perfusion_ml_s_per_ml();
    for (std::size_t i = 0; i < tissue.size(); ++i) total_perfusion[i] += perfusion[i];
    arrays.push_back({"territory_" + name, alone.territory_id(), true});
    arrays.push_back({"flow_" + name + "_ml_s", alone.flow_ml_s(), false});
    arrays.push_back({"pressure_" + name + "_mmHg", alone.pressure_mmHg(), false});
    arrays.push_back({"perfusion_" + name + "_ml_s_per_ml", std::move(perfusion), false});
    written.push_back(out / ("territories_" + name + ".csv"));
    write_territories(written.back(), alone, networks, "network " + name + " alone");
  }
  arrays.push_back({"perfusion_total_ml_s_per_ml", std::move(total_perfusion), false});
}

// tissue.vtp and tissue.ply: the points with every array.
void write_tissue_maps(const std::filesystem::path& out, const std::vector<Point3>& tissue,
                       const std::vector<PointArray>& arrays, const PerfuseSummary& summary,
                       const std::vector<TerminalSet>& networks,
                       std::vector<std::filesystem::path>& written) {
  const std::vector<FieldValue> field_values = {{"reference_flow_ml_s", summary.reference_flow_ml_s},
                                                {"voxel_volume_mm3", summary.voxel_volume_mm3}};
  written.push_back(out / "tissue.vtp");
  write_tissue_vtp(written.back(), tissue, arrays, field_values);
  std::vector<std::string> comments = {
      "hepaflow perfuse: positions LPS mm",
      "flow_ml_s mL/s (nearest outlet's mean flow); flow_normalised = flow_ml_s / reference flow; "
      "pressure_mmHg mmHg; territory = vessel id; network = index; distance_mm mm; "
      "perfusion_*_ml_s_per_ml mL/s per mL",
      "reference_flow_ml_s " + std::to_string(summary.reference_flow_ml_s),
      "voxel_volume_mm3 " + std::to_string(summary.voxel_volume_mm3),
  };
  for (std::size_t i = 0; i < networks.size(); ++i) {
    comments.push_back("network " + std::to_string(i) + " " + networks[i].name);
  }
  written.push_back(out / "tissue.ply");
  write_tissue_ply(written.back(), tissue, arrays, comments);
}

// The anterior and posterior pictures of the flow and pressure maps.
void render_pictures(const std::filesystem::path& out, const std::vector<Point3>& tissue,
                     const std::vector<double>& flow_ml_s, const std::vector<double>& pressure_mmHg,
                     double voxel_volume_mm3, const PerfuseOptions& options,
                     std::vector<std::filesystem::path>& written) {
  const auto spacing = grid_spacing_mm(tissue);
  const double spacing_mm =
      spacing ? *std::max_element(spacing->begin(), spacing->end()) : std::cbrt(voxel_volume_mm3);
  const ColourScale flow_scale = scale_with(flow_ml_s, "mL/s", options.flow_min_ml_s, options.flow_max_ml_s,
                                            "flow_min_ml_s", "flow_max_ml_s");
  const ColourScale pressure_scale =
      scale_with(pressure_mmHg, "mmHg", options.pressure_min_mmHg, options.pressure_max_mmHg,
                 "pressure_min_mmHg", "pressure_max_mmHg");
  for (const View view : {View::kAnterior, View::kPosterior}) {
    const std::string view_name = view == View::kAnterior ? "anterior" : "posterior";
    const std::string view_title = view == View::kAnterior ? "Anterior" : "Posterior";
    written.push_back(out / (view_name + "_flow.png"));
    render_view(written.back(), tissue, flow_ml_s, view, view_title + ": terminal flow (mL/s)", flow_scale,
                spacing_mm, options.render);
    written.push_back(out / (view_name + "_pressure.png"));
    render_view(written.back(), tissue, pressure_mmHg, view, view_title + ": terminal pressure (mmHg)",
                pressure_scale, spacing_mm, options.render);
  }
}

void write_excluded_outlets(const std::filesystem::path& file, const std::vector<ExcludedOutlet>& excluded,
                            const std::vector<TerminalSet>& networks, double max_outlet_distance_mm) {
  CsvTable table;
  table.header = {"network_idx", "vessel_id", "x_mm", "y_mm", "z_mm", "distance_mm", "q_mean_ml_s"};
  for (const ExcludedOutlet& e : excluded) {
    double network_idx = 0.0;
    for (std::size_t n = 0; n < networks.size(); ++n) {
      if (networks[n].name == e.network) network_idx = static_cast<double>(n);
    }
    table.rows.push_back({network_idx, static_cast<double>(e.vessel_id), e.outlet_mm[0], e.outlet_mm[1],
                          e.outlet_mm[2], e.distance_mm, e.q_mean_ml_s});
  }
  write_csv(file, table,
            {"outlets farther than " + std::to_string(max_outlet_distance_mm) +
             " mm from every tissue point, left out of the maps (LPS mm; distance mm; flow mL/s)"});
}

void record_perfuse_stage(const std::filesystem::path& folder, const PerfuseInputs& inputs,
                          const PerfuseOptions& options, const std::vector<TerminalSet>& networks,
                          const std::vector<std::filesystem::path>& written, double wall_time_s) {
  StageRecord record;
  record.stage = "perfuse";
  record.options = options_to_json(options);
  std::vector<std::filesystem::path> input_files = {inputs.tissue};
  for (const TerminalSet& network : networks) input_files.push_back(network.file);
  record.input_sha256 = hash_inputs(input_files);
  for (const auto& file : written) record.outputs.push_back(file.filename().string());
  record.wall_time_s = wall_time_s;
  record_standalone_stage(folder, record);
}

}  // namespace

PerfuseSummary run_perfuse(const PerfuseInputs& inputs, const PerfuseOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  options.check();
  require(!inputs.output.empty(), "perfuse: no output folder given (--output)");
  std::vector<TerminalSet> networks = read_networks(inputs.terminals);
  const std::vector<Point3> tissue = read_tissue_points(inputs.tissue);
  PerfuseSummary summary;
  summary.excluded = exclude_far_outlets(networks, tissue, inputs.tissue, options.max_outlet_distance_mm);
  check_same_frame(tissue, inputs.tissue, networks, options.frame_tolerance);
  summarise_tissue_and_flow(tissue, networks, inputs.tissue, options, summary);

  const TerritoryMap combined = map_territories(tissue, networks, summary.voxel_volume_mm3);
  summary.n_outlets = combined.outlets.size();
  summary.unmapped_flow_ml_s = combined.unmapped_flow_ml_s();
  summary.n_empty_territories = combined.n_empty_territories();
  const std::vector<double> flow_ml_s = combined.flow_ml_s();
  const std::vector<double> pressure_mmHg = combined.pressure_mmHg();
  std::vector<PointArray> arrays =
      combined_arrays(combined, flow_ml_s, pressure_mmHg, summary.reference_flow_ml_s);

  // The folder is replaced whole: no map of an earlier run outlives this one.
  OutputFolder folder(inputs.output);
  const std::filesystem::path& out = folder.path();
  std::vector<std::filesystem::path> written;
  written.push_back(out / "territories.csv");
  write_territories(written.back(), combined, networks, "all networks together");
  if (networks.size() > 1)
    add_single_network_maps(tissue, networks, summary.voxel_volume_mm3, out, arrays, written);
  write_tissue_maps(out, tissue, arrays, summary, networks, written);
  if (options.pictures) {
    render_pictures(out, tissue, flow_ml_s, pressure_mmHg, summary.voxel_volume_mm3, options, written);
  }
  written.push_back(out / "excluded_outlets.csv");
  write_excluded_outlets(written.back(), summary.excluded, networks, options.max_outlet_distance_mm);

  record_perfuse_stage(out, inputs, options, networks, written,
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  folder.commit();
  for (const std::filesystem::path& file : written)
    summary.outputs.push_back(inputs.output / file.filename());
  return summary;
}

std::vector<KlRow> compare_cases(const std::vector<KlCase>& references, const std::vector<KlCase>& cases,
                                 const std::vector<std::string>& quantities, const KlOptions& options) {
  options.check();
  require(!references.empty() && !cases.empty(), "kl: nothing to compare (no reference or no case)");
  require(!quantities.empty(), "kl: no quantities to compare");
  std::map<std::filesystem::path, TissueValues> loaded;
  const auto values_of = [&](const KlCase& c) -> const TissueValues& {
    const std::filesystem::path key = std::filesystem::weakly_canonical(c.folder);
    auto found = loaded.find(key);
    if (found == loaded.end()) {
      found = loaded.emplace(key, read_tissue_vtp(c.folder / "tissue.vtp", quantities)).first;
    }
    return found->second;
  };
  std::vector<KlRow> rows;
  for (const KlCase& reference : references) {
    for (const KlCase& compared : cases) {
      if (std::filesystem::weakly_canonical(reference.folder) ==
          std::filesystem::weakly_canonical(compared.folder)) {
        continue;
      }
      const TissueValues& a = values_of(reference);
      const TissueValues& b = values_of(compared);
      for (std::size_t q = 0; q < quantities.size(); ++q) {
        rows.push_back({reference.name, compared.name, quantities[q],
                        kl_divergence_of_samples(a.arrays[q].values, b.arrays[q].values, options)});
      }
    }
  }
  return rows;
}

void write_kl_csv(const std::filesystem::path& file, const std::vector<KlRow>& rows,
                  const KlOptions& options) {
  std::ostringstream binning;
  if (options.binning == Binning::kFixed) {
    binning << options.bins << " equal bins over the joint range of both cases";
  } else {
    binning << "Freedman-Diaconis bins over the joint range (at most " << options.max_bins << ")";
  }
  write_stream_atomically(file, [&](std::ostream& out) {
    out << "# kl = D_KL(A||B) = sum_i a_i ln(a_i/b_i) in nats, A = case_a (reference), B = case_b\n";
    out << "# histograms of the tissue points' values: " << binning.str() << "; pseudo-count "
        << options.pseudo_count << " added to every bin of both\n";
    out << "# the paper's printed form, sum_i a_i log(b_i/a_i), is -kl\n";
    out << "case_a,case_b,quantity,kl\n";
    out.precision(10);
    for (const KlRow& row : rows)
      out << row.case_a << ',' << row.case_b << ',' << row.quantity << ',' << row.kl << '\n';
  });
}

std::string kl_table(const std::vector<KlRow>& rows) {
  std::vector<std::string> columns;
  std::vector<std::pair<std::string, std::string>> lines;  // (reference, quantity)
  std::map<std::tuple<std::string, std::string, std::string>, double> cells;
  for (const KlRow& row : rows) {
    if (std::find(columns.begin(), columns.end(), row.case_b) == columns.end()) columns.push_back(row.case_b);
    const std::pair<std::string, std::string> line{row.case_a, row.quantity};
    if (std::find(lines.begin(), lines.end(), line) == lines.end()) lines.push_back(line);
    cells[{row.case_a, row.quantity, row.case_b}] = row.kl;
  }
  std::size_t first_width = std::string("reference").size();
  std::size_t second_width = std::string("quantity").size();
  std::size_t cell_width = 12;
  for (const auto& [reference, quantity] : lines) {
    first_width = std::max(first_width, reference.size());
    second_width = std::max(second_width, quantity.size());
  }
  for (const std::string& column : columns) cell_width = std::max(cell_width, column.size());
  const auto pad = [](const std::string& text, std::size_t width, bool right) {
    const std::string fill(width > text.size() ? width - text.size() : 0, ' ');
    return right ? fill + text : text + fill;
  };
  std::ostringstream table;
  table << pad("reference", first_width, false) << "  " << pad("quantity", second_width, false);
  for (const std::string& column : columns) table << "  " << pad(column, cell_width, true);
  table << '\n';
  std::string previous;
  for (const auto& [reference, quantity] : lines) {
    table << pad(reference == previous ? "" : reference, first_width, false) << "  "
          << pad(quantity, second_width, false);
    previous = reference;
    for (const std::string& column : columns) {
      const auto found = cells.find({reference, quantity, column});
      char cell[32] = "";
      if (found != cells.end()) std::snprintf(cell, sizeof cell, "%.4g", found->second);
      table << "  " << pad(cell, cell_width, true);
    }
    table << '\n';
  }
  return table.str();
}

}  // namespace hepaflow
