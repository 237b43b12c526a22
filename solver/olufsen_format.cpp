#include "solver/olufsen_format.h"

#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "pipeline/atomic_file.h"
#include "pipeline/error.h"

namespace hepaflow::solver {
namespace {

struct NumberLine {
  std::size_t line_number;
  std::vector<double> values;
};

std::vector<NumberLine> read_number_lines(const std::filesystem::path& file) {
  std::istringstream in(read_text_file(file));
  std::vector<NumberLine> lines;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    for (char& c : line) {
      if (c == ',' || c == '\t' || c == '\r') c = ' ';
    }
    const auto first = line.find_first_not_of(' ');
    if (first == std::string::npos || line[first] == '#' || line[first] == '%') continue;
    std::istringstream fields(line);
    std::string field;
    NumberLine entry{line_number, {}};
    while (fields >> field) {
      char* end = nullptr;
      const double value = std::strtod(field.c_str(), &end);
      require(end != field.c_str() && *end == '\0' && std::isfinite(value), file,
              "line " + std::to_string(line_number), "'" + field + "' is not a number");
      entry.values.push_back(value);
    }
    lines.push_back(std::move(entry));
  }
  require(!lines.empty(), file, "", "holds no data lines");
  return lines;
}

int as_id(double value, std::size_t n_vessels, const std::filesystem::path& file, const std::string& item) {
  require(value == std::floor(value) && value >= 0.0 && value < static_cast<double>(n_vessels), file, item,
          "vessel id " + std::to_string(value) + " is not an integer in 0.." + std::to_string(n_vessels - 1));
  return static_cast<int>(value);
}

}  // namespace

OlufsenNetwork read_olufsen_files(const std::filesystem::path& connectivity_file,
                                  const std::filesystem::path& dimensions_file) {
  const std::vector<NumberLine> dimensions = read_number_lines(dimensions_file);
  Network network;
  network.name = dimensions_file.stem().string();
  network.length_unit = LengthUnit::kCentimetre;
  for (std::size_t i = 0; i < dimensions.size(); ++i) {
    const NumberLine& row = dimensions[i];
    const std::string item = "line " + std::to_string(row.line_number);
    require(row.values.size() == 3, dimensions_file, item,
            "expected 3 numbers (L r_in r_out in cm), found " + std::to_string(row.values.size()));
    Vessel v;
    v.id = static_cast<int>(i);
    v.length = row.values[0];
    v.radius_in = row.values[1];
    v.radius_out = row.values[2];
    require(v.length > 0.0 && v.radius_in > 0.0 && v.radius_out > 0.0, dimensions_file, item,
            "length and radii must be positive");
    network.vessels.push_back(v);
  }
  const std::size_t n = network.vessels.size();
  std::vector<bool> has_parent(n, false);
  std::vector<bool> listed(n, false);
  for (const NumberLine& row : read_number_lines(connectivity_file)) {
    const std::string item = "line " + std::to_string(row.line_number);
    require(row.values.size() >= 2, connectivity_file, item,
            "expected a vessel and its daughters (zeros for a terminal)");
    const int parent = as_id(row.values[0], n, connectivity_file, item);
    require(!listed[static_cast<std::size_t>(parent)], connectivity_file, item,
            "vessel " + std::to_string(parent) + " is listed twice");
    listed[static_cast<std::size_t>(parent)] = true;
    Vessel& p = network.vessels[static_cast<std::size_t>(parent)];
    for (std::size_t k = 1; k < row.values.size(); ++k) {
      if (row.values[k] == 0.0) continue;  // padding of a fixed-width matrix, or a terminal's row
      const int daughter = as_id(row.values[k], n, connectivity_file, item);
      require(daughter != parent, connectivity_file, item,
              "vessel " + std::to_string(parent) + " is its own daughter");
      require(!has_parent[static_cast<std::size_t>(daughter)], connectivity_file, item,
              "vessel " + std::to_string(daughter) + " has two parents");
      has_parent[static_cast<std::size_t>(daughter)] = true;
      network.vessels[static_cast<std::size_t>(daughter)].parent = parent;
      p.children.push_back(daughter);
    }
  }
  for (std::size_t i = 1; i < n; ++i) {
    require(has_parent[i], connectivity_file, "vessel " + std::to_string(i),
            "is not the daughter of any vessel (only vessel 0, the root, may have no parent)");
  }
  for (Vessel& v : network.vessels) v.extra["olufsen_line"] = v.id;
  OlufsenNetwork result{renumber_breadth_first(network, connectivity_file), std::vector<int>(n, -1)};
  for (Vessel& v : result.network.vessels) {
    result.new_id_of_line[v.extra["olufsen_line"].get<std::size_t>()] = v.id;
    v.extra.erase("olufsen_line");
  }
  validate_network(result.network, connectivity_file);
  return result;
}

Network read_olufsen_network(const std::filesystem::path& connectivity_file,
                             const std::filesystem::path& dimensions_file) {
  return read_olufsen_files(connectivity_file, dimensions_file).network;
}

std::map<int, double> read_olufsen_r_min(const std::filesystem::path& r_min_file,
                                         const std::filesystem::path& terminals_file,
                                         const OlufsenNetwork& olufsen) {
  const std::size_t n = olufsen.new_id_of_line.size();
  auto is_terminal_line = [&](int line) {
    return olufsen.network
        .vessels[static_cast<std::size_t>(olufsen.new_id_of_line[static_cast<std::size_t>(line)])]
        .is_terminal();
  };
  // The group's terminal ids, in the order the r_min list follows.
  std::vector<int> order;
  if (!terminals_file.empty()) {
    for (const NumberLine& row : read_number_lines(terminals_file)) {
      for (double value : row.values) {
        const std::string item = "line " + std::to_string(row.line_number);
        const int line = as_id(value, n, terminals_file, item);
        require(is_terminal_line(line), terminals_file, item,
                "vessel " + std::to_string(line) + " is not a terminal of the network");
        order.push_back(line);
      }
    }
    // The file lists every terminal once (the order rmin.txt follows): one cut short or edited lists
    // fewer, which a two-column rmin.txt would otherwise never show.
    std::set<int> listed(order.begin(), order.end());
    std::size_t n_terminals = 0;
    for (int line = 0; line < static_cast<int>(n); ++line) n_terminals += is_terminal_line(line) ? 1 : 0;
    require(listed.size() == order.size(), terminals_file, "", "lists a terminal twice");
    require(order.size() == n_terminals, terminals_file, "",
            "lists " + std::to_string(order.size()) + " terminals, but the network has " +
                std::to_string(n_terminals) + " (cut short, or of another network?)");
  } else {
    for (int line = 0; line < static_cast<int>(n); ++line) {
      if (is_terminal_line(line)) order.push_back(line);
    }
  }
  std::map<int, double> r_min_by_id;
  const std::vector<NumberLine> rows = read_number_lines(r_min_file);
  auto add = [&](int line, double r_min, const std::string& item) {
    require(std::isfinite(r_min) && r_min > 0.0, r_min_file, item, "r_min must be positive (cm)");
    require(r_min_by_id.emplace(olufsen.new_id_of_line[static_cast<std::size_t>(line)], r_min).second,
            r_min_file, item, "terminal " + std::to_string(line) + " is given twice");
  };
  if (rows.front().values.size() == 2 && rows.size() > 1) {
    for (const NumberLine& row : rows) {
      const std::string item = "line " + std::to_string(row.line_number);
      require(row.values.size() == 2, r_min_file, item, "expected 'id r_min' like the other lines");
      const int line = as_id(row.values[0], n, r_min_file, item);
      require(is_terminal_line(line), r_min_file, item,
              "vessel " + std::to_string(line) + " is not a terminal of the network");
      add(line, row.values[1], item);
    }
    return r_min_by_id;
  }
  std::size_t k = 0;
  for (const NumberLine& row : rows) {
    for (double value : row.values) {
      const std::string item = "line " + std::to_string(row.line_number);
      require(k < order.size(), r_min_file, item,
              "more r_min values than the " + std::to_string(order.size()) + " terminals");
      add(order[k++], value, item);
    }
  }
  require(k == order.size(), r_min_file, "",
          "gives " + std::to_string(k) + " r_min values for " + std::to_string(order.size()) + " terminals");
  return r_min_by_id;
}

}  // namespace hepaflow::solver
