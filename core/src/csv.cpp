#include "grainlab/core/csv.h"

#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <sstream>

#include "grainlab/core/atomic_file.h"
#include "grainlab/core/error.h"

namespace grainlab {

Table::Table(std::vector<std::string> columns) {
  for (auto& c : columns) addColumn(c);
}

bool Table::has(const std::string& column) const {
  for (const auto& c : mColumns)
    if (c == column) return true;
  return false;
}

std::size_t Table::columnIndex(const std::string& column) const {
  for (std::size_t i = 0; i < mColumns.size(); ++i)
    if (mColumns[i] == column) return i;
  throwFormat({}, column, {}, "missing column");
}

const std::vector<double>& Table::col(const std::string& column) const { return mData[columnIndex(column)]; }
std::vector<double>& Table::col(const std::string& column) { return mData[columnIndex(column)]; }

void Table::addColumn(const std::string& name, std::vector<double> values) {
  if (name.empty()) throwFormat({}, "header", {}, "empty column name");
  if (has(name)) throwFormat({}, name, {}, "duplicate column name");
  if (!mColumns.empty() && values.size() != rows())
    throw Error(ErrorKind::Internal, fmt::format("column '{}' has {} rows, table has {}", name, values.size(), rows()));
  mColumns.push_back(name);
  mData.push_back(std::move(values));
}

void Table::addRow(const std::vector<double>& values) {
  if (values.size() != mColumns.size())
    throw Error(ErrorKind::Internal, fmt::format("row has {} values, table has {} columns", values.size(), mColumns.size()));
  for (std::size_t c = 0; c < values.size(); ++c) mData[c].push_back(values[c]);
}

void Table::requireColumns(const std::vector<std::string>& names, const std::string& file) const {
  for (const auto& n : names)
    if (!has(n)) {
      std::string got;
      for (const auto& c : mColumns) got += (got.empty() ? "" : ",") + c;
      throwFormat(file, n, {}, fmt::format("missing column (header has: {})", got), "column '" + n + "'");
    }
}

void Table::requireFinite(const std::string& file) const {
  for (std::size_t c = 0; c < mColumns.size(); ++c)
    for (std::size_t r = 0; r < mData[c].size(); ++r)
      if (!std::isfinite(mData[c][r]))
        throwValue(file, fmt::format("{} (row {})", mColumns[c], r + 1), fmt::format("{}", mData[c][r]),
                   "not a finite number", "a finite number");
}

namespace {
std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r' || s[a] == '"')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r' || s[b - 1] == '"')) --b;
  return std::string(s.substr(a, b - a));
}
std::vector<std::string> splitLine(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    std::size_t p = line.find(',', start);
    out.push_back(trim(std::string_view(line).substr(start, p == std::string::npos ? std::string::npos : p - start)));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}
bool parseDouble(const std::string& s, double& v) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, v);
  if (ec == std::errc() && p == e) return true;
  // from_chars rejects "nan"/"inf" variants in some spellings; handle common ones
  std::string l;
  for (char c : s) l += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (l == "nan" || l == "-nan") { v = std::nan(""); return true; }
  if (l == "inf" || l == "+inf" || l == "infinity") { v = INFINITY; return true; }
  if (l == "-inf" || l == "-infinity") { v = -INFINITY; return true; }
  return false;
}
}  // namespace

Table parseCsv(const std::string& text, const std::string& sourceName, const CsvReadOptions& options) {
  std::istringstream in(text);
  std::string line;
  std::size_t lineNo = 0;
  Table table;
  bool haveHeader = false;
  std::vector<double> row;
  while (std::getline(in, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (lineNo == 1 && line.size() >= 3 && static_cast<unsigned char>(line[0]) == 0xEF) line.erase(0, 3);  // BOM
    if (trim(line).empty() || line[0] == '#') continue;
    auto cells = splitLine(line);
    if (!haveHeader) {
      for (const auto& c : cells) {
        if (c.empty()) throwFormat(sourceName, "header", line, "empty column name in header line", "comma-separated names");
        if (table.has(c)) throwFormat(sourceName, "header", c, "duplicate column name");
        table.addColumn(c);
      }
      haveHeader = true;
      continue;
    }
    if (cells.size() != table.cols())
      throwFormat(sourceName, fmt::format("line {}", lineNo), line,
                  fmt::format("row has {} cells but the header has {} columns", cells.size(), table.cols()),
                  fmt::format("{} comma-separated numbers", table.cols()));
    row.assign(cells.size(), 0.0);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (!parseDouble(cells[c], row[c]))
        throwFormat(sourceName, fmt::format("{} (line {})", table.columns()[c], lineNo), cells[c], "not a number");
      if (!options.allowNonFinite && !std::isfinite(row[c]))
        throwValue(sourceName, fmt::format("{} (line {})", table.columns()[c], lineNo), cells[c], "not a finite number",
                   "a finite number");
    }
    if (table.rows() >= options.maxRows)
      throw Error(Error::Info{ErrorKind::Resource, sourceName, "rows", std::to_string(table.rows()), "too many rows",
                              fmt::format("at most {}", options.maxRows)});
    table.addRow(row);
  }
  if (!haveHeader) throwFormat(sourceName, "header", {}, "empty file: no header line", "a header line of column names");
  return table;
}

Table readCsv(const std::string& path, const CsvReadOptions& options) {
  return parseCsv(readTextFile(path), path, options);
}

std::string formatCsv(const Table& table) {
  std::string out;
  for (std::size_t c = 0; c < table.cols(); ++c) out += (c ? "," : "") + table.columns()[c];
  out += '\n';
  for (std::size_t r = 0; r < table.rows(); ++r) {
    for (std::size_t c = 0; c < table.cols(); ++c) {
      if (c) out += ',';
      out += fmt::format("{:.10g}", table.col(c)[r]);
    }
    out += '\n';
  }
  return out;
}

void writeCsv(const std::string& path, const Table& table) { writeTextFileAtomic(path, formatCsv(table)); }

}  // namespace grainlab
