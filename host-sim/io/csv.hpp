// A small CSV reader for numeric tables with a header line. Errors name the file and line. Numbers
// are strict decimal (io/cli.hpp: no hex, no "inf"); an empty field or nan/NaN/NAN is NaN (a
// missing value, which each reader then allows or refuses). Lines are at most kMaxCsvLineBytes.
#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace bracelet::hostsim {

/// Longest CSV line [bytes]: a row of the project's widest table is under 400.
inline constexpr std::size_t kMaxCsvLineBytes = 1 << 16;

class CsvReader {
 public:
  /// Opens `path` (plain or gzip, io/text_file.hpp) and reads the header. False with `error` set
  /// when the file cannot be read or is empty.
  bool open(const std::string& path, std::string& error);
  /// The same on text already in memory; `name` stands for the path in messages.
  bool open_text(std::string text, const std::string& name, std::string& error);
  /// Index of a header column, -1 if absent.
  int column(const std::string& name) const;
  const std::vector<std::string>& header() const { return header_; }
  /// Next data row as numbers (empty field or "nan" -> NaN). False at the end (error empty) or on a
  /// bad row (error names file:line and the column). Blank lines are skipped; a line longer than
  /// kMaxCsvLineBytes is an error.
  bool next(std::vector<double>& row, std::string& error);
  /// Next data row as raw strings (same rules for blank lines and field count).
  bool next_fields(std::vector<std::string>& fields, std::string& error);
  /// Line number (1-based) of the row last returned.
  std::size_t line() const { return line_; }
  const std::string& path() const { return path_; }

 private:
  bool next_line(std::string& l, std::string& error);
  std::istringstream in_;
  std::string path_;
  std::vector<std::string> header_;
  std::size_t line_ = 0;
};

/// Splits one CSV line at commas (no quoting: the project's files never quote), trimming spaces and
/// a trailing carriage return.
std::vector<std::string> split_csv_line(const std::string& line);

}  // namespace bracelet::hostsim
