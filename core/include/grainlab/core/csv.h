/// @file csv.h
/// @brief Numeric CSV tables: header of column names, comma-separated rows, strict validation.
#pragma once
#include <string>
#include <vector>

namespace grainlab {

/// A column-oriented numeric table. Column names are unique.
class Table {
 public:
  Table() = default;
  explicit Table(std::vector<std::string> columns);

  const std::vector<std::string>& columns() const { return mColumns; }
  std::size_t rows() const { return mData.empty() ? 0 : mData.front().size(); }
  std::size_t cols() const { return mColumns.size(); }
  bool has(const std::string& column) const;
  std::size_t columnIndex(const std::string& column) const;  ///< throws Format error if missing
  const std::vector<double>& col(const std::string& column) const;
  std::vector<double>& col(const std::string& column);
  const std::vector<double>& col(std::size_t c) const { return mData[c]; }
  double at(std::size_t row, const std::string& column) const { return col(column)[row]; }
  /// Appends a column (all rows must be given once rows() > 0).
  void addColumn(const std::string& name, std::vector<double> values = {});
  void addRow(const std::vector<double>& values);
  /// Throws a Format error naming the file and the first missing column.
  void requireColumns(const std::vector<std::string>& names, const std::string& file) const;
  /// Throws a Value error naming file, column, row and value for the first NaN/Inf.
  void requireFinite(const std::string& file) const;

 private:
  std::vector<std::string> mColumns;
  std::vector<std::vector<double>> mData;
};

struct CsvReadOptions {
  bool allowNonFinite = false;        ///< accept nan/inf cells
  std::size_t maxRows = 100'000'000;  ///< refuse larger files
};

/// Reads a numeric CSV file (header line, then numbers). Throws Io/Format/Value errors naming the
/// file, line, column and cell for unreadable files, ragged rows, non-numeric cells, NaN/Inf.
Table readCsv(const std::string& path, const CsvReadOptions& options = {});
Table parseCsv(const std::string& text, const std::string& sourceName, const CsvReadOptions& options = {});
/// Writes atomically (temporary file + rename) with full double precision.
void writeCsv(const std::string& path, const Table& table);
std::string formatCsv(const Table& table);

}  // namespace grainlab
