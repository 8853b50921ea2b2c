// The CSV files of a results folder (server/project/results_writer.h) read back: a header row,
// then rows of plain cells (ERO writes no commas or quotes inside a cell). Errors name the file,
// the line and the column.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "common/status/status.h"

namespace ero {

class CsvTable {
 public:
  // Reads and parses `path` (at most `max_bytes`).
  static StatusOr<CsvTable> Read(const std::filesystem::path& path,
                                 std::size_t max_bytes = std::size_t{1} << 30);
  // Parses `text`; `name` is the file's name in errors. A row with fewer cells than the header
  // is DataLoss (a cut file); an empty text has no header and is DataLoss too.
  static StatusOr<CsvTable> Parse(std::string_view text, const std::string& name);

  int rows() const { return static_cast<int>(cells_.size()); }
  const std::vector<std::string>& header() const { return header_; }
  bool Has(std::string_view column) const;
  // The index of `column`; InvalidArgument naming the file when it has none.
  StatusOr<int> Column(std::string_view column) const;
  const std::string& Cell(int row, int column) const { return cells_[row][column]; }
  // Every cell of `column` as a number; DataLoss naming the file, line and column at the first
  // cell that is not one.
  StatusOr<std::vector<double>> Numbers(std::string_view column) const;

 private:
  std::string name_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> cells_;
};

}  // namespace ero
