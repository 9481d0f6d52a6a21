#include "uwb/rcv_data.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "io/cli.hpp"
#include "io/csv.hpp"
#include "io/text_file.hpp"
#include "uwb/anchor_check.hpp"

namespace bracelet::hostsim {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(trim(cur));
  return out;
}

bool parse_double(const std::string& s, double& v) {
  return parse_number(s.c_str(), v);
}

bool parse_int(const std::string& s, int& v) {
  long l = 0;
  if (!parse_integer(s.c_str(), l) || l < -2147483647L || l > 2147483647L) return false;
  v = static_cast<int>(l);
  return true;
}

// A fixed-width field of an ISO date-time: exactly `n` decimal digits.
bool parse_digits(const std::string& s, std::size_t at, std::size_t n, int& v) {
  v = 0;
  for (std::size_t i = at; i < at + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    v = v * 10 + (s[i] - '0');
  }
  return true;
}

int days_in_month(int y, int m) {
  static const int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return m == 2 && leap ? 29 : kDays[m - 1];
}

// The whole file as lines (read bounded, io/text_file.hpp; each line at most kMaxCsvLineBytes).
bool read_lines(const std::string& path, std::vector<std::string>& lines, std::string& error) {
  std::string text;
  if (!read_text_file(path, text, error)) return false;
  std::istringstream in(text);
  std::string line;
  lines.clear();
  while (std::getline(in, line)) {
    if (line.size() > kMaxCsvLineBytes) {
      error = path + ":" + std::to_string(lines.size() + 1) + ": line longer than " +
              std::to_string(kMaxCsvLineBytes) + " bytes";
      return false;
    }
    lines.push_back(std::move(line));
  }
  return true;
}

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
long long days_from_civil(long long y, unsigned m, unsigned d) {
  y -= m <= 2;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long long>(doe) - 719468;
}

struct Columns {
  std::vector<std::string> names;
  int index(const std::string& n) const {
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] == n) return static_cast<int>(i);
    }
    return -1;
  }
};

// Reads a CSV with a header; calls row(fields, where) for each data line. Empty lines are errors.
template <typename F>
bool read_csv(const std::string& path, const std::vector<std::string>& required, Columns& cols,
              std::string& error, F row) {
  std::vector<std::string> lines;
  if (!read_lines(path, lines, error)) return false;
  if (lines.empty()) {
    error = path + ":1: empty file, expected a header";
    return false;
  }
  cols.names = split(lines[0], ',');
  for (const std::string& r : required) {
    if (cols.index(r) < 0) {
      error = path + ":1: header lacks column '" + r + "'";
      return false;
    }
  }
  int n = 1;
  for (std::size_t li = 1; li < lines.size(); ++li) {
    const std::string& line = lines[li];
    ++n;
    const std::string where = path + ":" + std::to_string(n);
    if (trim(line).empty()) {
      error = where + ": empty line";
      return false;
    }
    const std::vector<std::string> f = split(line, ',');
    if (f.size() != cols.names.size()) {
      error = where + ": " + std::to_string(f.size()) + " fields, header has " +
              std::to_string(cols.names.size());
      return false;
    }
    if (!row(f, where)) return false;
  }
  return true;
}

bool field_double(const std::vector<std::string>& f, const Columns& c, const std::string& name,
                  const std::string& where, double& v, std::string& error) {
  const std::string& s = f[static_cast<size_t>(c.index(name))];
  if (!parse_double(s, v)) {
    error = where + ": column '" + name + "': '" + s + "' is not a finite number";
    return false;
  }
  return true;
}

bool field_time(const std::vector<std::string>& f, const Columns& c, const std::string& where,
                double& t, std::string& error) {
  const std::string& s = f[static_cast<size_t>(c.index("Time"))];
  if (!parse_iso_utc(s, t)) {
    error = where + ": column 'Time': '" + s + "' is not a date-time YYYY-MM-DD HH:MM:SS[.f]";
    return false;
  }
  return true;
}

// anchor.yaml: "anchorK:" blocks, each with "- position:" followed by "data: [x, y, z]".
bool load_anchor_yaml(const std::string& path, std::vector<Eigen::Vector3d>& anchors,
                      std::string& error) {
  std::vector<std::string> lines;
  if (!read_lines(path, lines, error)) return false;
  int n = 0;
  int current = -1;  // anchor number of the open block
  bool want_position = false;
  std::vector<std::pair<int, Eigen::Vector3d>> found;
  for (const std::string& line : lines) {
    ++n;
    const std::string t = trim(line);
    const std::string where = path + ":" + std::to_string(n);
    if (t.empty() || t[0] == '#') continue;
    if (line[0] != ' ' && line[0] != '\t' && line[0] != '-') {
      if (t.rfind("anchor", 0) != 0 || t.back() != ':') {
        error = where + ": expected 'anchorK:', got '" + t + "'";
        return false;
      }
      int k = 0;
      if (!parse_int(t.substr(6, t.size() - 7), k) || k < 1) {
        error = where + ": bad anchor name '" + t + "'";
        return false;
      }
      current = k;
      want_position = false;
      continue;
    }
    if (t == "- position:") {
      want_position = true;
      continue;
    }
    if (t.rfind("data:", 0) == 0 && want_position) {
      want_position = false;
      if (current < 0) {
        error = where + ": position outside an anchor block";
        return false;
      }
      const auto lb = t.find('['), rb = t.find(']');
      if (lb == std::string::npos || rb == std::string::npos || rb < lb) {
        error = where + ": expected data: [x, y, z]";
        return false;
      }
      const std::vector<std::string> v = split(t.substr(lb + 1, rb - lb - 1), ',');
      Eigen::Vector3d p;
      if (v.size() != 3 || !parse_double(v[0], p.x()) || !parse_double(v[1], p.y()) ||
          !parse_double(v[2], p.z())) {
        error = where + ": position needs three finite numbers, got '" + t + "'";
        return false;
      }
      for (const auto& fa : found) {
        if (fa.first == current) {
          error = where + ": anchor" + std::to_string(current) + " has two positions";
          return false;
        }
      }
      found.emplace_back(current, p);
    }
  }
  std::sort(found.begin(), found.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (size_t i = 0; i < found.size(); ++i) {
    if (found[i].first != static_cast<int>(i) + 1) {
      error =
          path + ": anchors must be numbered 1..N, anchor" + std::to_string(i + 1) + " is missing";
      return false;
    }
    anchors.push_back(found[i].second);
  }
  if (anchors.size() < 3) {
    error = path + ": " + std::to_string(anchors.size()) + " anchor positions, need at least 3";
    return false;
  }
  return check_anchor_geometry(anchors, path, error);
}

}  // namespace

bool parse_iso_utc(const std::string& s, double& unix_s) {
  // YYYY-MM-DD HH:MM:SS[.ffffff], every field its digits only, the day one the month has.
  if (s.size() < 19 || s[4] != '-' || s[7] != '-' || (s[10] != ' ' && s[10] != 'T') ||
      s[13] != ':' || s[16] != ':') {
    return false;
  }
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, se = 0;
  if (!parse_digits(s, 0, 4, y) || !parse_digits(s, 5, 2, mo) || !parse_digits(s, 8, 2, d) ||
      !parse_digits(s, 11, 2, h) || !parse_digits(s, 14, 2, mi) || !parse_digits(s, 17, 2, se)) {
    return false;
  }
  // No leap second (23:59:60): UNIX time has none, the next second would come before it.
  if (y < 1970 || mo < 1 || mo > 12 || d < 1 || d > days_in_month(y, mo) || h > 23 || mi > 59 ||
      se > 59) {
    return false;
  }
  double frac = 0.0;
  if (s.size() > 19) {
    if (s[19] != '.' || s.size() == 20) return false;
    const std::string digits = s.substr(20);
    for (char c : digits) {
      if (c < '0' || c > '9') return false;
    }
    frac = std::strtod(("0." + digits).c_str(), nullptr);
  }
  const long long days = days_from_civil(y, static_cast<unsigned>(mo), static_cast<unsigned>(d));
  unix_s = static_cast<double>(days * 86400LL + h * 3600LL + mi * 60LL + se) + frac;
  return true;
}

bool load_rcv_sequence(const std::string& dir, RcvSequence& out, std::string& error) {
  out = RcvSequence{};
  out.dir = dir;
  if (!load_anchor_yaml(dir + "/anchor.yaml", out.anchors_m, error)) return false;

  for (size_t k = 0; k < out.anchors_m.size(); ++k) {
    const std::string path = dir + "/anchor_" + std::to_string(k + 1) + ".csv";
    Columns c;
    int address = -1;
    double last_t = -1e300;
    std::size_t rows = 0;
    const bool ok = read_csv(
        path, {"Time", "Address", "Range", "Rxpower", "Position X", "Position Y", "Position Z"}, c,
        error, [&](const std::vector<std::string>& f, const std::string& where) {
          RcvRange r;
          r.anchor = static_cast<int>(k);
          r.where = where;
          const std::string& as = f[static_cast<size_t>(c.index("Address"))];
          if (!parse_int(as, r.address)) {
            error = where + ": column 'Address': '" + as + "' is not an integer";
            return false;
          }
          if (address >= 0 && r.address != address) {
            error = where + ": address " + as + " differs from the file's first address " +
                    std::to_string(address);
            return false;
          }
          address = r.address;
          if (!field_time(f, c, where, r.t_s, error) ||
              !field_double(f, c, "Range", where, r.range_m, error) ||
              !field_double(f, c, "Rxpower", where, r.rx_power_dbm, error) ||
              !field_double(f, c, "Position X", where, r.p_ref_m.x(), error) ||
              !field_double(f, c, "Position Y", where, r.p_ref_m.y(), error) ||
              !field_double(f, c, "Position Z", where, r.p_ref_m.z(), error)) {
            return false;
          }
          if (r.t_s < last_t) {
            error = where + ": time goes backwards";
            return false;
          }
          last_t = r.t_s;
          // No time of flight is negative: the radio's fault, kept as an invalid range (a gap).
          r.valid = r.range_m >= 0.0;
          if (!r.valid && out.negative_ranges++ == 0) out.first_negative = where;
          out.ranges.push_back(r);
          ++rows;
          return true;
        });
    if (!ok) return false;
    if (rows == 0) {
      error = path + ": no ranges (a header and no rows)";
      return false;
    }
  }
  std::stable_sort(out.ranges.begin(), out.ranges.end(),
                   [](const RcvRange& a, const RcvRange& b) { return a.t_s < b.t_s; });

  Columns c;
  const std::string gpath = dir + "/gt.csv";
  double last_t = -1e300;
  const bool ok =
      read_csv(gpath,
               {"Time", "Position X", "Position Y", "Position Z", "Orientation X", "Orientation Y",
                "Orientation Z", "Orientation W"},
               c, error, [&](const std::vector<std::string>& f, const std::string& where) {
                 RcvPose p;
                 if (!field_time(f, c, where, p.t_s, error) ||
                     !field_double(f, c, "Position X", where, p.p_m.x(), error) ||
                     !field_double(f, c, "Position Y", where, p.p_m.y(), error) ||
                     !field_double(f, c, "Position Z", where, p.p_m.z(), error) ||
                     !field_double(f, c, "Orientation X", where, p.q_xyzw(0), error) ||
                     !field_double(f, c, "Orientation Y", where, p.q_xyzw(1), error) ||
                     !field_double(f, c, "Orientation Z", where, p.q_xyzw(2), error) ||
                     !field_double(f, c, "Orientation W", where, p.q_xyzw(3), error)) {
                   return false;
                 }
                 if (p.t_s < last_t) {
                   error = where + ": time goes backwards";
                   return false;
                 }
                 last_t = p.t_s;
                 out.gt.push_back(p);
                 return true;
               });
  if (!ok) return false;
  if (out.ranges.empty()) {
    error = dir + ": no ranges";
    return false;
  }
  if (out.gt.empty()) {
    error = gpath + ": no reference poses";
    return false;
  }
  return true;
}

bool reference_at(const std::vector<RcvPose>& gt, double t_s, double max_gap_s,
                  Eigen::Vector3d& p) {
  if (gt.empty() || t_s < gt.front().t_s || t_s > gt.back().t_s) return false;
  auto it = std::lower_bound(gt.begin(), gt.end(), t_s,
                             [](const RcvPose& a, double t) { return a.t_s < t; });
  if (it == gt.begin()) {
    p = it->p_m;
    return true;
  }
  const RcvPose& b = *it;
  const RcvPose& a = *(it - 1);
  if (b.t_s - a.t_s > max_gap_s) return false;
  const double w = b.t_s > a.t_s ? (t_s - a.t_s) / (b.t_s - a.t_s) : 0.0;
  p = a.p_m + (b.p_m - a.p_m) * w;
  return true;
}

}  // namespace bracelet::hostsim
