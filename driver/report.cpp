#include "driver/report.h"

#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "pipeline/atomic_file.h"
#include "pipeline/csv.h"
#include "pipeline/error.h"
#include "pipeline/manifest.h"
#include "pipeline/options.h"

namespace hepaflow {
namespace {

namespace fs = std::filesystem;

struct ReportOptions {
  std::map<std::string, std::vector<int>> wss_vessels;  // per network
  int pressure_vessel = 0;
};

ReportOptions read_report_options(const CaseFile& c) {
  ReportOptions options;
  const toml::table& section = c.section("report");
  for (const auto& [key, value] : section) {
    if (key == "pressure_vessel") {
      require(value.is_integer() && value.as_integer() >= 0, c.file, "report.pressure_vessel",
              "must be a vessel id (an integer >= 0)");
      options.pressure_vessel = static_cast<int>(value.as_integer());
    } else if (key == "wss_vessels") {
      require(value.is_table(), c.file, "report.wss_vessels", "must be a table { network = [ids] }");
      for (const auto& [network, ids] : value.as_table()) {
        const std::string item = "report.wss_vessels." + network;
        require(ids.is_array(), c.file, item, "must be an array of vessel ids");
        for (const auto& id : ids.as_array()) {
          require(id.is_integer() && id.as_integer() >= 0, c.file, item, "vessel ids are integers >= 0");
          options.wss_vessels[network].push_back(static_cast<int>(id.as_integer()));
        }
      }
    } else {
      throw Error(c.file, "report." + key, "unknown key (known: pressure_vessel, wss_vessels)");
    }
  }
  return options;
}

std::string format(double value, const char* format_spec = "%.1f") {
  char text[64];
  std::snprintf(text, sizeof text, format_spec, value);
  return text;
}

// summary.csv rows by vessel id, or empty when the scenario was not solved.
std::map<int, std::vector<double>> read_summary(const fs::path& file, std::vector<std::string>& header) {
  std::map<int, std::vector<double>> rows;
  if (!fs::exists(file)) return rows;
  const CsvTable table = read_csv(file);
  header = table.header;
  const std::size_t id_idx = table.column("vessel_id", file);
  for (const auto& row : table.rows) rows[static_cast<int>(row[id_idx])] = row;
  return rows;
}

std::string relative_path(const fs::path& path, const fs::path& base) {
  return fs::proximate(path, base).generic_string();
}

void pressure_tables(std::ostream& out, const CaseFile& c, const ReportOptions& options) {
  for (const std::string& network : c.network_names) {
    std::vector<const Scenario*> scenarios;
    for (const Scenario& s : c.scenarios) {
      if (s.networks.count(network)) scenarios.push_back(&s);
    }
    if (scenarios.empty()) continue;
    out << "\n### " << network << ": pressure at vessel " << options.pressure_vessel
        << " (midpoint, last period, mmHg)\n\n|  |";
    for (const Scenario* s : scenarios) out << " " << s->name << " |";
    out << "\n|---|";
    for (std::size_t i = 0; i < scenarios.size(); ++i) out << "---:|";
    out << "\n";
    const std::vector<std::pair<std::string, std::string>> rows = {{"Systolic", "p_sys_mmHg"},
                                                                   {"Diastolic", "p_dia_mmHg"},
                                                                   {"Pulse", "p_pulse_mmHg"},
                                                                   {"Average", "p_mean_mmHg"},
                                                                   {"Mean flow (mL/s)", "q_mean_ml_s"}};
    for (const auto& [label, column] : rows) {
      out << "| " << label << " |";
      for (const Scenario* s : scenarios) {
        const fs::path file = c.workspace / "solve" / s->name / network / "summary.csv";
        std::vector<std::string> header;
        const auto summary = read_summary(file, header);
        const auto row = summary.find(options.pressure_vessel);
        if (row == summary.end()) {
          out << " — |";
          continue;
        }
        const auto column_idx = std::find(header.begin(), header.end(), column) - header.begin();
        out << " " << format(row->second[static_cast<std::size_t>(column_idx)], "%.2f") << " |";
      }
      out << "\n";
    }
  }
}

void wss_table(std::ostream& out, const CaseFile& c, const ReportOptions& options) {
  out << "\n### Mean wall shear stress (midpoint, last period, Pa)\n\n| vessel |";
  for (const Scenario& s : c.scenarios) out << " " << s.name << " |";
  out << "\n|---|";
  for (std::size_t i = 0; i < c.scenarios.size(); ++i) out << "---:|";
  out << "\n";
  for (const std::string& network : c.network_names) {
    std::vector<int> ids = {0};
    if (options.wss_vessels.count(network)) ids = options.wss_vessels.at(network);
    for (int id : ids) {
      out << "| " << network << " (" << id << ") |";
      for (const Scenario& s : c.scenarios) {
        const fs::path file = c.workspace / "solve" / s.name / network / "summary.csv";
        std::vector<std::string> header;
        const auto summary = read_summary(file, header);
        const auto row = summary.find(id);
        if (row == summary.end()) {
          out << " — |";
          continue;
        }
        const auto column_idx = std::find(header.begin(), header.end(), "wss_mean_Pa") - header.begin();
        out << " " << format(row->second[static_cast<std::size_t>(column_idx)], "%.3f") << " |";
      }
      out << "\n";
    }
  }
  out << "\n(— : the vessel does not exist in that network, or the scenario does not solve it.)\n";
}

// The rows of a CSV with text columns (read_csv takes numbers only): fields split at commas, comment
// lines and the header left out.
std::vector<std::vector<std::string>> text_rows(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(read_text_file(file));
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream fields_in(line);
    std::string field;
    while (std::getline(fields_in, field, ',')) fields.push_back(field);
    rows.push_back(std::move(fields));
  }
  return rows;
}

void kl_table(std::ostream& out, const CaseFile& c) {
  const fs::path file = c.workspace / "perfuse" / "kl.csv";
  if (c.kl.empty()) return;
  out << "\n## KL divergence of the tissue distributions\n\n";
  if (!fs::exists(file)) {
    out << "Not computed (no perfusion results).\n";
    return;
  }
  out << "D_KL(A‖B) = Σ A log(A/B) in nats over shared histograms (binning and smoothing: see "
         "`perfuse/kl.csv`). The paper prints Σ A log(B/A), the same magnitude with the opposite sign.\n\n"
         "| A (reference) | B | quantity | D_KL |\n|---|---|---|---:|\n";
  for (const auto& fields : text_rows(file)) {
    if (fields.size() < 4) continue;
    out << "| " << fields[0] << " | " << fields[1] << " | " << fields[2] << " | " << fields[3] << " |\n";
  }
}

// What each calibration reached: its targets before and after, the parameters that moved, and its
// convergence plot.
void calibration_tables(std::ostream& out, const CaseFile& c) {
  bool any = false;
  for (const Scenario& s : c.scenarios) {
    for (const auto& [network, inputs] : s.networks) {
      if (inputs.targets.empty()) continue;
      const fs::path folder = c.workspace / "calibrate" / s.name / network;
      if (!any) out << "\n## Calibration\n";
      any = true;
      out << "\n### " << s.name << " / " << network << " (targets `"
          << relative_path(inputs.targets, c.base_dir) << "`)\n\n";
      if (!fs::exists(folder / "residuals.csv") || !fs::exists(folder / "parameters.csv")) {
        out << "Not calibrated yet.\n";
        continue;
      }
      out << "| target | vessel | location | quantity | value | sd | start | fit | (fit − value)/sd "
             "|\n|---:|---:|---|---|---:|---:|---:|---:|---:|\n";
      for (const auto& f : text_rows(folder / "residuals.csv")) {
        if (f.size() < 10) continue;
        out << "| " << f[0] << " | " << f[1] << " | " << f[2] << " | " << f[3] << " | " << f[4] << " | "
            << f[5] << " | " << f[6] << " | " << f[7] << " | " << f[9] << " |\n";
      }
      out << "\n| parameter | start | fit | range | scale | sd of ln |\n|---|---:|---:|---|---|---:|\n";
      for (const auto& f : text_rows(folder / "parameters.csv")) {
        if (f.size() < 7) continue;
        out << "| " << f[0] << " | " << f[1] << " | " << f[2] << " | " << f[3] << " … " << f[4] << " | "
            << f[5] << " | " << f[6] << " |\n";
      }
      const fs::path plot = folder / "convergence.png";
      if (fs::exists(plot)) out << "\n![convergence](" << relative_path(plot, c.workspace) << ")\n";
    }
  }
}

void pictures(std::ostream& out, const CaseFile& c) {
  out << "\n## Waveforms and perfusion maps\n";
  for (const Scenario& s : c.scenarios) {
    out << "\n### " << s.name << "\n\n";
    for (const auto& [network, unused] : s.networks) {
      const fs::path plots = c.workspace / "solve" / s.name / network / "plots";
      if (!fs::exists(plots)) continue;
      std::vector<fs::path> images;
      for (const auto& entry : fs::directory_iterator(plots)) {
        if (entry.path().extension() == ".png") images.push_back(entry.path());
      }
      std::sort(images.begin(), images.end());
      for (const auto& image : images) {
        out << "![" << network << " " << image.stem().string() << "](" << relative_path(image, c.workspace)
            << ")\n";
      }
    }
    const fs::path perfuse = c.workspace / "perfuse" / s.name;
    for (const char* name : {"anterior_flow", "posterior_flow", "anterior_pressure", "posterior_pressure"}) {
      const fs::path image = perfuse / (std::string(name) + ".png");
      if (fs::exists(image)) out << "![" << name << "](" << relative_path(image, c.workspace) << ")\n";
    }
  }
}

void provenance(std::ostream& out, const CaseFile& c) {
  out << "\n## Provenance\n\nhepaflow " << hepaflow_version() << " (" << hepaflow_git_hash()
      << "). Case file `" << fs::absolute(c.file).string() << "`, SHA-256 `" << sha256_of_file(c.file)
      << "`. Resolved options of every task: `case.resolved.json`; input hashes: `manifest.json`.\n\n"
         "| task | wall time (s) | finished (UTC) |\n|---|---:|---|\n";
  const Manifest manifest = Manifest::load(c.workspace / "manifest.json");
  std::map<std::string, double> per_stage;
  for (const auto& [key, record] : manifest.records()) {
    out << "| " << key << " | " << format(record.wall_time_s, "%.2f") << " | " << record.finished_utc
        << " |\n";
    per_stage[key.substr(0, key.find('/'))] += record.wall_time_s;
  }
  out << "\nTotal per stage:";
  for (const auto& [stage, seconds] : per_stage)
    out << " " << stage << " " << format(seconds, "%.1f") << " s;";
  out << "\n";
}

}  // namespace

nlohmann::json report_options_json(const CaseFile& c) {
  const ReportOptions options = read_report_options(c);
  return {{"wss_vessels", options.wss_vessels}, {"pressure_vessel", options.pressure_vessel}};
}

void write_report(const CaseFile& c) {
  const ReportOptions options = read_report_options(c);
  std::ostringstream out;
  out << "# hepaflow report: " << c.name << "\n\nEntry point: " << entry_point_name(c.entry)
      << ". Networks: ";
  for (const auto& network : c.network_names) out << network << " ";
  out << ". Scenarios: " << c.scenarios.size() << ".\n";
  if (!c.scenarios.empty()) {
    out << "\n## Scenarios\n\n| scenario | patient | network | parameters | inflow "
           "|\n|---|---|---|---|---|\n";
    for (const Scenario& s : c.scenarios) {
      const std::string patient = s.height_cm
                                      ? format(*s.height_cm, "%.1f cm, ") + format(*s.weight_kg, "%.1f kg")
                                      : std::string("network as imaged");
      for (const auto& [network, inputs] : s.networks) {
        out << "| " << s.name << " | " << patient << " | " << network << " | "
            << relative_path(inputs.params, c.base_dir) << " | " << relative_path(inputs.inflow, c.base_dir)
            << " |\n";
      }
    }
    out << "\n## Pressures\n";
    pressure_tables(out, c, options);
    out << "\n## Wall shear stress\n";
    wss_table(out, c, options);
  }
  calibration_tables(out, c);
  kl_table(out, c);
  pictures(out, c);
  provenance(out, c);
  write_text_atomically(c.workspace / "report.md", out.str());
}

}  // namespace hepaflow
