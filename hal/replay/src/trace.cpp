// Trace text writer and parser (format: TRACE_FORMAT.md).
#include "bracelet/hal/replay/trace.hpp"

#include "bracelet/hal/text/number.hpp"
#include "bracelet/hal/text/text_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

namespace bracelet::hal::replay {

namespace {

struct KindName {
  Kind kind;
  const char* name;
  std::size_t fields;  ///< tokens after "T_US KIND"
};

constexpr KindName kKinds[] = {
    {Kind::kSpi, "spi", 5},
    {Kind::kI2cWrite, "i2c-w", 3},
    {Kind::kI2cRead, "i2c-r", 4},
    {Kind::kI2cWriteRead, "i2c-wr", 5},
    {Kind::kGpioSet, "gpio-set", 3},
    {Kind::kGpioGet, "gpio-get", 3},
    {Kind::kGpioWait, "gpio-wait", 5},
    {Kind::kClockNow, "clock-now", 1},
    {Kind::kClockSleep, "clock-sleep", 1},
};

const char* edge_name(hal::Edge e) {
  switch (e) {
    case hal::Edge::kRising:
      return "rising";
    case hal::Edge::kFalling:
      return "falling";
    case hal::Edge::kBoth:
      return "both";
  }
  return "?";
}

bool parse_edge(const std::string& s, hal::Edge& e) {
  if (s == "rising")
    e = hal::Edge::kRising;
  else if (s == "falling")
    e = hal::Edge::kFalling;
  else if (s == "both")
    e = hal::Edge::kBoth;
  else
    return false;
  return true;
}

std::vector<std::string> split_ws(const std::string& line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_u64(const std::string& s, std::uint64_t& v) {
  return text::parse_u64(s.c_str(), v);
}

bool parse_u32(const std::string& s, std::uint32_t& v) {
  std::uint64_t x = 0;
  if (!parse_u64(s, x) || x > 0xFFFFFFFFull) return false;
  v = static_cast<std::uint32_t>(x);
  return true;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool parse_hex(const std::string& s, std::vector<std::uint8_t>& out) {
  out.clear();
  if (s == "-") return true;
  if (s.empty() || s.size() % 2 != 0) return false;
  out.reserve(s.size() / 2);
  for (std::size_t i = 0; i < s.size(); i += 2) {
    const int hi = hex_digit(s[i]), lo = hex_digit(s[i + 1]);
    if (hi < 0 || lo < 0) return false;
    out.push_back(static_cast<std::uint8_t>(hi * 16 + lo));
  }
  return true;
}

// I2C addresses are written as 0xNN (7-bit).
bool parse_addr(const std::string& s, std::uint32_t& v) {
  if (s.size() != 4 || s[0] != '0' || s[1] != 'x') return false;
  const int hi = hex_digit(s[2]), lo = hex_digit(s[3]);
  if (hi < 0 || lo < 0) return false;
  v = static_cast<std::uint32_t>(hi * 16 + lo);
  return v < 0x80;
}

std::string addr_str(std::uint32_t a) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02x", static_cast<unsigned>(a & 0xFF));
  return buf;
}

std::string abbreviate_hex(const std::vector<std::uint8_t>& b) {
  std::string s = to_hex(b.data(), b.size());
  return s;
}

}  // namespace

const char* kind_name(Kind k) {
  for (const KindName& kn : kKinds) {
    if (kn.kind == k) return kn.name;
  }
  return "?";
}

std::string DeviceInfo::get(const std::string& key, const std::string& fallback) const {
  for (const auto& kv : settings) {
    if (kv.first == key) return kv.second;
  }
  return fallback;
}

std::string to_hex(const std::uint8_t* data, std::size_t len) {
  if (len == 0 || data == nullptr) return "-";
  static const char* kDigits = "0123456789abcdef";
  std::string s(2 * len, '0');
  for (std::size_t i = 0; i < len; ++i) {
    s[2 * i] = kDigits[data[i] >> 4];
    s[2 * i + 1] = kDigits[data[i] & 0xF];
  }
  return s;
}

bool parse_status(const std::string& s, hal::Status& out) {
  for (int i = 0; i <= static_cast<int>(hal::Status::kEndOfTrace); ++i) {
    const auto st = static_cast<hal::Status>(i);
    if (s == hal::to_string(st)) {
      out = st;
      return true;
    }
  }
  return false;
}

std::string format_record(const Record& r) {
  std::ostringstream o;
  o << r.t_us << ' ' << kind_name(r.kind) << ' ';
  const char* st = hal::to_string(r.status);
  switch (r.kind) {
    case Kind::kSpi:
      o << r.target << ' ' << r.clock_hz << ' ' << to_hex(r.tx.data(), r.tx.size()) << ' '
        << to_hex(r.rx.data(), r.rx.size()) << ' ' << st;
      break;
    case Kind::kI2cWrite:
      o << addr_str(r.target) << ' ' << to_hex(r.tx.data(), r.tx.size()) << ' ' << st;
      break;
    case Kind::kI2cRead:
      o << addr_str(r.target) << ' ' << r.rx_len << ' ' << to_hex(r.rx.data(), r.rx.size()) << ' '
        << st;
      break;
    case Kind::kI2cWriteRead:
      o << addr_str(r.target) << ' ' << to_hex(r.tx.data(), r.tx.size()) << ' ' << r.rx_len << ' '
        << to_hex(r.rx.data(), r.rx.size()) << ' ' << st;
      break;
    case Kind::kGpioSet:
    case Kind::kGpioGet:
      o << r.target << ' ' << (r.level ? 1 : 0) << ' ' << st;
      break;
    case Kind::kGpioWait:
      o << r.target << ' ' << edge_name(r.edge) << ' ' << r.timeout_us << ' ' << r.value_us << ' '
        << st;
      break;
    case Kind::kClockNow:
    case Kind::kClockSleep:
      o << r.value_us;
      break;
  }
  return o.str();
}

std::string describe(const Record& r) {
  std::ostringstream o;
  o << kind_name(r.kind);
  switch (r.kind) {
    case Kind::kSpi:
      o << " cs=" << r.target << " clock=" << r.clock_hz << " tx=" << abbreviate_hex(r.tx) << " ("
        << r.tx.size() << " bytes)";
      break;
    case Kind::kI2cWrite:
      o << " addr=" << addr_str(r.target) << " data=" << abbreviate_hex(r.tx);
      break;
    case Kind::kI2cRead:
      o << " addr=" << addr_str(r.target) << " len=" << r.rx_len;
      break;
    case Kind::kI2cWriteRead:
      o << " addr=" << addr_str(r.target) << " write=" << abbreviate_hex(r.tx)
        << " read-len=" << r.rx_len;
      break;
    case Kind::kGpioSet:
      o << " line=" << r.target << " level=" << (r.level ? 1 : 0);
      break;
    case Kind::kGpioGet:
      o << " line=" << r.target;
      break;
    case Kind::kGpioWait:
      o << " line=" << r.target << " edge=" << edge_name(r.edge) << " timeout_us=" << r.timeout_us;
      break;
    case Kind::kClockNow:
      break;
    case Kind::kClockSleep:
      o << " us=" << r.value_us;
      break;
  }
  return o.str();
}

std::string format_trace(const Trace& t) {
  std::ostringstream o;
  o << "bracelet-trace " << kFormatVersion << '\n';
  o << "producer " << t.header.producer << '\n';
  for (const DeviceInfo& d : t.header.devices) {
    o << "device " << d.name;
    for (const auto& kv : d.settings) o << ' ' << kv.first << '=' << kv.second;
    o << '\n';
  }
  for (const DeviceInfo& d : t.header.calibrations) {
    o << "calibration " << d.name;
    for (const auto& kv : d.settings) o << ' ' << kv.first << '=' << kv.second;
    o << '\n';
  }
  for (const std::string& n : t.header.notes) o << "note " << n << '\n';
  o << "---\n";
  for (const Record& r : t.records) o << format_record(r) << '\n';
  o << "end " << t.records.size() << '\n';
  return o.str();
}

bool parse_trace(const std::string& text, const std::string& source, Trace& out,
                 std::string& error) {
  out = Trace{};
  std::size_t line_no = 0;
  std::size_t pos = 0;
  auto fail = [&](const std::string& what) {
    error = source + ":" + std::to_string(line_no) + ": " + what;
    return false;
  };
  enum class Part { kVersion, kHeader, kRecords, kAfterEnd } part = Part::kVersion;
  std::uint64_t last_t = 0;
  // The monotonic clock: clock-now values never decrease, nor the edge times on one GPIO line (an
  // edge may precede the last clock-now read: it was queued before the wait began).
  std::uint64_t last_now = 0;
  std::size_t last_now_line = 0;
  std::map<std::uint32_t, std::pair<std::uint64_t, std::size_t>> last_edge;  // line: time, line_no
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    ++line_no;
    if (nl == std::string::npos) {
      return fail("truncated: the last line has no newline (\"" +
                  text.substr(pos, std::min<std::size_t>(40, text.size() - pos)) + "\")");
    }
    if (nl - pos > kMaxTraceLineBytes) {
      return fail("line longer than " + std::to_string(kMaxTraceLineBytes) + " bytes");
    }
    std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    for (char c : line) {
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t') {
        return fail("control character in line");
      }
    }
    if (part == Part::kVersion) {
      const auto tok = split_ws(line);
      if (tok.size() != 2 || tok[0] != "bracelet-trace") {
        return fail("not a bracelet trace (the first line must be \"bracelet-trace " +
                    std::to_string(kFormatVersion) + "\")");
      }
      if (tok[1] != std::to_string(kFormatVersion)) {
        return fail("trace format version " + tok[1] + " not supported (this build reads " +
                    std::to_string(kFormatVersion) + ")");
      }
      part = Part::kHeader;
      continue;
    }
    if (part == Part::kAfterEnd) {
      if (line.empty()) continue;
      return fail("text after the end line");
    }
    if (line.empty() || line[0] == '#') continue;
    if (part == Part::kHeader) {
      if (line == "---") {
        part = Part::kRecords;
        continue;
      }
      const std::size_t sp = line.find(' ');
      const std::string key = line.substr(0, sp);
      const std::string rest = sp == std::string::npos ? "" : line.substr(sp + 1);
      if (key == "producer") {
        out.header.producer = rest;
      } else if (key == "note") {
        out.header.notes.push_back(rest);
      } else if (key == "device" || key == "calibration") {
        const auto tok = split_ws(rest);
        if (tok.empty()) return fail(key + " line without a name");
        DeviceInfo d;
        d.name = tok[0];
        for (std::size_t i = 1; i < tok.size(); ++i) {
          const std::size_t eq = tok[i].find('=');
          if (eq == std::string::npos || eq == 0) {
            return fail(key + " setting \"" + tok[i] + "\" is not key=value");
          }
          d.settings.emplace_back(tok[i].substr(0, eq), tok[i].substr(eq + 1));
        }
        (key == "device" ? out.header.devices : out.header.calibrations).push_back(std::move(d));
      } else {
        return fail("unknown header line \"" + key +
                    "\" (expected producer, device, calibration, note or ---)");
      }
      continue;
    }
    // Records.
    const auto tok = split_ws(line);
    if (tok.size() == 2 && tok[0] == "end") {
      std::uint64_t n = 0;
      if (!parse_u64(tok[1], n)) return fail("bad record count \"" + tok[1] + "\" in end line");
      if (n != out.records.size()) {
        return fail("end line says " + tok[1] + " records, the trace holds " +
                    std::to_string(out.records.size()));
      }
      part = Part::kAfterEnd;
      continue;
    }
    if (tok.size() < 2) return fail("record needs at least a time and a kind: \"" + line + "\"");
    Record r;
    r.line = line_no;
    if (!parse_u64(tok[0], r.t_us)) return fail("bad time \"" + tok[0] + "\" (microseconds)");
    if (r.t_us < last_t) {
      return fail("time goes backwards (" + tok[0] + " after " + std::to_string(last_t) + ")");
    }
    last_t = r.t_us;
    const KindName* kn = nullptr;
    for (const KindName& k : kKinds) {
      if (tok[1] == k.name) kn = &k;
    }
    if (!kn) return fail("unknown record kind \"" + tok[1] + "\"");
    r.kind = kn->kind;
    if (tok.size() != kn->fields + 2) {
      return fail(std::string(kn->name) + " record needs " + std::to_string(kn->fields) +
                  " fields after the kind, has " + std::to_string(tok.size() - 2));
    }
    const std::vector<std::string> f(tok.begin() + 2, tok.end());
    auto status_at = [&](std::size_t i) {
      if (!parse_status(f[i], r.status)) return fail("unknown status \"" + f[i] + "\"");
      return true;
    };
    auto hex_at = [&](std::size_t i, std::vector<std::uint8_t>& dst, const char* what) {
      if (!parse_hex(f[i], dst)) {
        return fail(std::string("bad hex in ") + what + " \"" + f[i].substr(0, 40) + "\"");
      }
      return true;
    };
    auto len_at = [&](std::size_t i) {
      std::uint64_t n = 0;
      if (!parse_u64(f[i], n) || n > (1u << 20)) return fail("bad length \"" + f[i] + "\"");
      r.rx_len = static_cast<std::size_t>(n);
      return true;
    };
    auto addr_at = [&](std::size_t i) {
      if (!parse_addr(f[i], r.target)) {
        return fail("bad I2C address \"" + f[i] + "\" (0x00..0x7f)");
      }
      return true;
    };
    auto u32_at = [&](std::size_t i, std::uint32_t& v, const char* what) {
      if (!parse_u32(f[i], v)) return fail(std::string("bad ") + what + " \"" + f[i] + "\"");
      return true;
    };
    switch (r.kind) {
      case Kind::kSpi:
        if (!u32_at(0, r.target, "chip select") || !u32_at(1, r.clock_hz, "clock") ||
            !hex_at(2, r.tx, "tx") || !hex_at(3, r.rx, "rx") || !status_at(4)) {
          return false;
        }
        if (!r.rx.empty() && r.rx.size() != r.tx.size()) {
          return fail("spi rx has " + std::to_string(r.rx.size()) + " bytes, tx " +
                      std::to_string(r.tx.size()) + " (full duplex: equal)");
        }
        if (r.tx.empty()) return fail("spi transfer of zero bytes");
        break;
      case Kind::kI2cWrite:
        if (!addr_at(0) || !hex_at(1, r.tx, "data") || !status_at(2)) return false;
        break;
      case Kind::kI2cRead:
        if (!addr_at(0) || !len_at(1) || !hex_at(2, r.rx, "rx") || !status_at(3)) return false;
        break;
      case Kind::kI2cWriteRead:
        if (!addr_at(0) || !hex_at(1, r.tx, "write data") || !len_at(2) || !hex_at(3, r.rx, "rx") ||
            !status_at(4)) {
          return false;
        }
        break;
      case Kind::kGpioSet:
      case Kind::kGpioGet:
        if (!u32_at(0, r.target, "line")) return false;
        if (f[1] != "0" && f[1] != "1") return fail("bad level \"" + f[1] + "\" (0 or 1)");
        r.level = f[1] == "1";
        if (!status_at(2)) return false;
        break;
      case Kind::kGpioWait:
        if (!u32_at(0, r.target, "line")) return false;
        if (!parse_edge(f[1], r.edge)) return fail("bad edge \"" + f[1] + "\"");
        if (!u32_at(2, r.timeout_us, "timeout")) return false;
        if (!parse_u64(f[3], r.value_us)) return fail("bad edge time \"" + f[3] + "\"");
        if (!status_at(4)) return false;
        break;
      case Kind::kClockNow:
      case Kind::kClockSleep:
        if (!parse_u64(f[0], r.value_us)) return fail("bad time value \"" + f[0] + "\"");
        break;
    }
    if ((r.kind == Kind::kI2cRead || r.kind == Kind::kI2cWriteRead) && !r.rx.empty() &&
        r.rx.size() != r.rx_len) {
      return fail("i2c read of " + std::to_string(r.rx_len) + " bytes holds " +
                  std::to_string(r.rx.size()));
    }
    // A read that succeeded holds what was read; one that failed holds nothing.
    const bool reads =
        r.kind == Kind::kSpi || r.kind == Kind::kI2cRead || r.kind == Kind::kI2cWriteRead;
    const std::size_t want = r.kind == Kind::kSpi ? r.tx.size() : r.rx_len;
    if (reads && r.status == hal::Status::kOk && r.rx.size() != want) {
      return fail(std::string(kn->name) + " with status ok holds no data (\"-\"): the " +
                  std::to_string(want) + " bytes read are missing");
    }
    if (reads && r.status != hal::Status::kOk && !r.rx.empty()) {
      return fail(std::string(kn->name) + " with status " + hal::to_string(r.status) +
                  " holds read data (\"-\" expected)");
    }
    if (r.kind == Kind::kClockNow) {
      if (r.value_us < last_now) {
        return fail("clock-now value " + std::to_string(r.value_us) +
                    " is before the one at line " + std::to_string(last_now_line) + " (" +
                    std::to_string(last_now) + "): the clock goes backwards");
      }
      last_now = r.value_us;
      last_now_line = line_no;
    }
    if (r.kind == Kind::kGpioWait && r.status == hal::Status::kOk) {
      const auto it = last_edge.find(r.target);
      if (it != last_edge.end() && r.value_us < it->second.first) {
        return fail("gpio-wait edge time " + std::to_string(r.value_us) + " on line " +
                    std::to_string(r.target) + " is before that line's edge at line " +
                    std::to_string(it->second.second) + " (" + std::to_string(it->second.first) +
                    "): the clock goes backwards");
      }
      last_edge[r.target] = {r.value_us, line_no};
    }
    out.records.push_back(std::move(r));
  }
  ++line_no;
  if (part == Part::kVersion) return fail("empty trace");
  if (part == Part::kHeader) return fail("truncated: header without the --- line");
  if (part == Part::kRecords) {
    return fail("truncated: no end line after " + std::to_string(out.records.size()) + " records");
  }
  return true;
}

bool load_trace(const std::string& path, Trace& out, std::string& error) {
  std::string text;
  if (!text::read_text_file(path, text, error)) return false;
  return parse_trace(text, path, out, error);
}

bool save_trace(const std::string& path, const Trace& t, std::string& error) {
  return text::write_text_file(path, format_trace(t), error);
}

}  // namespace bracelet::hal::replay
