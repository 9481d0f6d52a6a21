#include "io/csv.hpp"

#include "io/cli.hpp"
#include "io/text_file.hpp"

#include <limits>

namespace bracelet::hostsim {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] {
    std::size_t a = cur.find_first_not_of(" \t\r");
    std::size_t b = cur.find_last_not_of(" \t\r");
    out.push_back(a == std::string::npos ? std::string() : cur.substr(a, b - a + 1));
    cur.clear();
  };
  for (char c : line) {
    if (c == ',') {
      flush();
    } else {
      cur.push_back(c);
    }
  }
  flush();
  return out;
}

bool CsvReader::open(const std::string& path, std::string& error) {
  std::string text;
  if (!read_text_file(path, text, error)) return false;
  return open_text(std::move(text), path, error);
}

bool CsvReader::open_text(std::string text, const std::string& name, std::string& error) {
  path_ = name;
  line_ = 0;
  header_.clear();
  error.clear();
  in_.clear();
  in_.str(std::move(text));
  std::string l;
  while (next_line(l, error)) {
    if (l.find_first_not_of(" \t\r") == std::string::npos) continue;
    header_ = split_csv_line(l);
    return true;
  }
  if (error.empty()) error = name + ": empty file (no header line)";
  return false;
}

bool CsvReader::next_line(std::string& l, std::string& error) {
  if (!std::getline(in_, l)) return false;
  ++line_;
  if (l.size() > kMaxCsvLineBytes) {
    error = path_ + ":" + std::to_string(line_) + ": line longer than " +
            std::to_string(kMaxCsvLineBytes) + " bytes";
    l.clear();
    in_.setstate(std::ios::eofbit);
    return false;
  }
  return true;
}

int CsvReader::column(const std::string& name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return static_cast<int>(i);
  return -1;
}

bool CsvReader::next_fields(std::vector<std::string>& fields, std::string& error) {
  error.clear();
  std::string l;
  while (next_line(l, error)) {
    if (l.find_first_not_of(" \t\r") == std::string::npos) continue;
    fields = split_csv_line(l);
    if (fields.size() < header_.size()) {
      error = path_ + ":" + std::to_string(line_) + ": " + std::to_string(fields.size()) +
              " fields, the header has " + std::to_string(header_.size());
      return false;
    }
    return true;
  }
  if (error.empty() && in_.bad()) error = path_ + ": read error";
  return false;
}

bool CsvReader::next(std::vector<double>& row, std::string& error) {
  std::vector<std::string> f;
  if (!next_fields(f, error)) return false;
  row.assign(f.size(), 0.0);
  for (std::size_t i = 0; i < f.size(); ++i) {
    const std::string& s = f[i];
    if (s.empty() || s == "nan" || s == "NaN" || s == "NAN") {
      row[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    if (!parse_number(s.c_str(), row[i])) {
      error = path_ + ":" + std::to_string(line_) + ": column '" +
              (i < header_.size() ? header_[i] : std::to_string(i + 1)) + "': '" + s.substr(0, 40) +
              "' is not a number";
      return false;
    }
  }
  return true;
}

}  // namespace bracelet::hostsim
