#include "common/io/csv.h"

#include <charconv>
#include <cmath>

#include <fmt/format.h>

#include "common/io/file.h"

namespace ero {
namespace {

std::vector<std::string> SplitCells(std::string_view line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.emplace_back(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

}  // namespace

StatusOr<CsvTable> CsvTable::Read(const std::filesystem::path& path, std::size_t max_bytes) {
  ERO_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path, max_bytes));
  return Parse(text, path.string());
}

StatusOr<CsvTable> CsvTable::Parse(std::string_view text, const std::string& name) {
  CsvTable table;
  table.name_ = name;
  std::size_t start = 0;
  int line_number = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    start = end + 1;
    ++line_number;
    if (line.empty()) continue;
    std::vector<std::string> cells = SplitCells(line);
    if (table.header_.empty()) {
      table.header_ = std::move(cells);
      continue;
    }
    if (cells.size() < table.header_.size()) {
      return DataLossError(fmt::format("{}: line {}: {} cells, the header has {}", name,
                                       line_number, cells.size(), table.header_.size()));
    }
    table.cells_.push_back(std::move(cells));
  }
  if (table.header_.empty()) return DataLossError(fmt::format("{}: empty, no header", name));
  return table;
}

bool CsvTable::Has(std::string_view column) const {
  for (const std::string& h : header_) {
    if (h == column) return true;
  }
  return false;
}

StatusOr<int> CsvTable::Column(std::string_view column) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == column) return static_cast<int>(i);
  }
  return InvalidArgumentError(fmt::format("{}: no column '{}'", name_, column));
}

StatusOr<std::vector<double>> CsvTable::Numbers(std::string_view column) const {
  ERO_ASSIGN_OR_RETURN(int index, Column(column));
  std::vector<double> values;
  values.reserve(cells_.size());
  for (std::size_t r = 0; r < cells_.size(); ++r) {
    const std::string& cell = cells_[r][index];
    double value = 0.0;
    const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
    if (error != std::errc() || end != cell.data() + cell.size() || cell.empty()) {
      return DataLossError(fmt::format("{}: row {}: column '{}' holds '{}', not a number", name_,
                                       r + 1, column, cell));
    }
    values.push_back(value);
  }
  return values;
}

}  // namespace ero
