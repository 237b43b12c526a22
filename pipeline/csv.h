// Numeric CSV tables with a header line: the format of inflow waveforms, solver results and
// terminal files. Reading names the file, the line and the column of any problem.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace hepaflow {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;  // rows[row_idx][column_idx]

  // Index of the column named `name`, or an Error naming `file` and the missing column.
  std::size_t column(const std::string& name, const std::filesystem::path& file) const;
  std::vector<double> column_values(const std::string& name, const std::filesystem::path& file) const;
};

// Reads a comma-separated table; lines starting with '#' are comments (units, provenance). A comment
// "# rows: N" (write_csv writes one) declares the number of data rows, and a table holding another
// number is an Error: a file cut short at a line boundary is no whole table.
// Every row must have as many numeric fields as the header, each a finite number ("nan" and "inf" are
// Errors naming the line and column). An empty table is an Error.
CsvTable read_csv(const std::filesystem::path& file);

// Writes `table` atomically, with optional '#' comment lines first (units, what made the file).
// Numbers are written with 10 significant digits.
void write_csv(const std::filesystem::path& file, const CsvTable& table,
               const std::vector<std::string>& comments = {});

}  // namespace hepaflow
