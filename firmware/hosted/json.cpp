#include "bracelet/hosted/json.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>

#include "bracelet/hal/text/number.hpp"
#include "bracelet/hal/text/text_file.hpp"

namespace bracelet::hosted {

Json Json::boolean(bool b) {
  Json j;
  j.type_ = Type::kBool;
  j.bool_ = b;
  return j;
}
Json Json::number(double v) {
  Json j;
  j.type_ = Type::kNumber;
  j.number_ = v;
  return j;
}
Json Json::string(std::string s) {
  Json j;
  j.type_ = Type::kString;
  j.string_ = std::move(s);
  return j;
}
Json Json::array() {
  Json j;
  j.type_ = Type::kArray;
  return j;
}
Json Json::object() {
  Json j;
  j.type_ = Type::kObject;
  return j;
}

const Json* Json::find(const std::string& key) const {
  if (type_ != Type::kObject) return nullptr;
  for (const auto& kv : object_)
    if (kv.first == key) return &kv.second;
  return nullptr;
}

Json& Json::push(Json v) {
  array_.push_back(std::move(v));
  return array_.back();
}

Json& Json::set(const std::string& key, Json v) {
  for (auto& kv : object_)
    if (kv.first == key) return kv.second = std::move(v);
  object_.emplace_back(key, std::move(v));
  return object_.back().second;
}

namespace {
void escape(std::string& s, const std::string& v) {
  s.push_back('"');
  for (char c : v) {
    switch (c) {
      case '"':
        s += "\\\"";
        break;
      case '\\':
        s += "\\\\";
        break;
      case '\n':
        s += "\\n";
        break;
      case '\t':
        s += "\\t";
        break;
      case '\r':
        s += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          s += buf;
        } else {
          s.push_back(c);
        }
    }
  }
  s.push_back('"');
}
}  // namespace

void Json::dump_to(std::string& s, int indent, int depth) const {
  auto nl = [&](int d) {
    if (indent < 0) return;
    s.push_back('\n');
    s.append(static_cast<std::size_t>(indent * d), ' ');
  };
  switch (type_) {
    case Type::kNull:
      s += "null";
      break;
    case Type::kBool:
      s += bool_ ? "true" : "false";
      break;
    case Type::kNumber: {
      if (!std::isfinite(number_)) {
        s += "null";  // JSON has no NaN/Inf
      } else {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.10g", number_);
        s += buf;
      }
      break;
    }
    case Type::kString:
      escape(s, string_);
      break;
    case Type::kArray: {
      s.push_back('[');
      for (std::size_t i = 0; i < array_.size(); ++i) {
        if (i) s.push_back(',');
        nl(depth + 1);
        array_[i].dump_to(s, indent, depth + 1);
      }
      if (!array_.empty()) nl(depth);
      s.push_back(']');
      break;
    }
    case Type::kObject: {
      s.push_back('{');
      for (std::size_t i = 0; i < object_.size(); ++i) {
        if (i) s.push_back(',');
        nl(depth + 1);
        escape(s, object_[i].first);
        s += indent < 0 ? ":" : ": ";
        object_[i].second.dump_to(s, indent, depth + 1);
      }
      if (!object_.empty()) nl(depth);
      s.push_back('}');
      break;
    }
  }
}

std::string Json::dump(int indent) const {
  std::string s;
  dump_to(s, indent, 0);
  return s;
}

namespace {

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// The end of the JSON number at t[i], or npos when the text there is not one (or runs on into
// letters, digits or a point, as "0x10", "01" and "1.5.2" do).
std::size_t number_end(const std::string& t, std::size_t i) {
  std::size_t j = i;
  auto digits = [&] {
    const std::size_t from = j;
    while (j < t.size() && is_digit(t[j])) ++j;
    return j > from;
  };
  if (j < t.size() && t[j] == '-') ++j;
  if (j < t.size() && t[j] == '0') {
    ++j;
  } else if (!digits()) {
    return std::string::npos;
  }
  if (j < t.size() && t[j] == '.') {
    ++j;
    if (!digits()) return std::string::npos;
  }
  if (j < t.size() && (t[j] == 'e' || t[j] == 'E')) {
    ++j;
    if (j < t.size() && (t[j] == '+' || t[j] == '-')) ++j;
    if (!digits()) return std::string::npos;
  }
  if (j < t.size() && (std::isalnum(static_cast<unsigned char>(t[j])) || t[j] == '.'))
    return std::string::npos;
  return j;
}

struct Parser {
  const std::string& t;
  const std::string& name;
  std::size_t i = 0;
  std::string err;

  bool fail(const std::string& what) {
    std::size_t line = 1, col = 1;
    for (std::size_t k = 0; k < i && k < t.size(); ++k) {
      if (t[k] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    err = name + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + what;
    return false;
  }
  void ws() {
    while (i < t.size() && (t[i] == ' ' || t[i] == '\n' || t[i] == '\t' || t[i] == '\r')) ++i;
  }
  bool lit(const char* w) {
    std::size_t n = std::char_traits<char>::length(w);
    if (t.compare(i, n, w) != 0) return false;
    i += n;
    return true;
  }
  bool str(std::string& out) {
    if (t[i] != '"') return fail("expected a string");
    ++i;
    out.clear();
    while (i < t.size() && t[i] != '"') {
      char c = t[i++];
      if (c == '\\') {
        if (i >= t.size()) return fail("unterminated string");
        char e = t[i++];
        switch (e) {
          case 'n':
            out.push_back('\n');
            break;
          case 't':
            out.push_back('\t');
            break;
          case 'r':
            out.push_back('\r');
            break;
          case 'b':
            out.push_back('\b');
            break;
          case 'f':
            out.push_back('\f');
            break;
          case 'u': {
            unsigned v = 0;
            for (int k = 0; k < 4; ++k) {
              const int d = i < t.size() ? hex_digit(t[i]) : -1;
              if (d < 0) return fail("bad \\u escape (four hex digits)");
              v = v * 16 + static_cast<unsigned>(d);
              ++i;
            }
            if (v < 0x80) {
              out.push_back(static_cast<char>(v));
            } else if (v < 0x800) {
              out.push_back(static_cast<char>(0xC0 | (v >> 6)));
              out.push_back(static_cast<char>(0x80 | (v & 0x3F)));
            } else {
              out.push_back(static_cast<char>(0xE0 | (v >> 12)));
              out.push_back(static_cast<char>(0x80 | ((v >> 6) & 0x3F)));
              out.push_back(static_cast<char>(0x80 | (v & 0x3F)));
            }
            break;
          }
          case '"':
          case '\\':
          case '/':
            out.push_back(e);
            break;
          default:
            --i;
            return fail(std::string("bad escape \\") + e);
        }
      } else if (static_cast<unsigned char>(c) < 0x20) {
        --i;
        return fail("control character in a string (escape it)");
      } else {
        out.push_back(c);
      }
    }
    if (i >= t.size()) return fail("unterminated string");
    ++i;
    return true;
  }
  bool value(Json& out, int depth) {
    if (depth > 64) return fail("nesting too deep");
    ws();
    if (i >= t.size()) return fail("unexpected end of input");
    char c = t[i];
    if (c == '{') {
      ++i;
      out = Json::object();
      ws();
      if (i < t.size() && t[i] == '}') {
        ++i;
        return true;
      }
      for (;;) {
        ws();
        std::string key;
        if (i >= t.size() || !str(key)) return err.empty() ? fail("expected a key") : false;
        ws();
        if (i >= t.size() || t[i] != ':') return fail("expected ':'");
        ++i;
        Json v;
        if (!value(v, depth + 1)) return false;
        out.set(key, std::move(v));
        ws();
        if (i < t.size() && t[i] == ',') {
          ++i;
          continue;
        }
        if (i < t.size() && t[i] == '}') {
          ++i;
          return true;
        }
        return fail("expected ',' or '}'");
      }
    }
    if (c == '[') {
      ++i;
      out = Json::array();
      ws();
      if (i < t.size() && t[i] == ']') {
        ++i;
        return true;
      }
      for (;;) {
        Json v;
        if (!value(v, depth + 1)) return false;
        out.push(std::move(v));
        ws();
        if (i < t.size() && t[i] == ',') {
          ++i;
          continue;
        }
        if (i < t.size() && t[i] == ']') {
          ++i;
          return true;
        }
        return fail("expected ',' or ']'");
      }
    }
    if (c == '"') {
      std::string s;
      if (!str(s)) return false;
      out = Json::string(std::move(s));
      return true;
    }
    if (lit("true")) {
      out = Json::boolean(true);
      return true;
    }
    if (lit("false")) {
      out = Json::boolean(false);
      return true;
    }
    if (lit("null")) {
      out = Json();
      return true;
    }
    // A number, RFC 8259: -? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?
    const std::size_t end = number_end(t, i);
    if (end == std::string::npos) {
      std::size_t j = i;
      while (j < t.size() && j - i < 24 &&
             (std::isalnum(static_cast<unsigned char>(t[j])) || t[j] == '+' || t[j] == '-' ||
              t[j] == '.'))
        ++j;
      if (j == i) return fail(std::string("unexpected character '") + t[i] + "'");
      return fail("'" + t.substr(i, j - i) +
                  "' is not a JSON number (decimal, no leading zeros, hex, '+' or words)");
    }
    double v = 0.0;
    if (!hal::text::parse_number(t.substr(i, end - i).c_str(), v)) {
      return fail("number '" + t.substr(i, end - i) + "' is out of range");
    }
    i = end;
    out = Json::number(v);
    return true;
  }
};
}  // namespace

bool Json::parse(const std::string& text, const std::string& name, Json& out, std::string& error) {
  Parser p{text, name, 0, {}};
  if (!p.value(out, 0)) {
    error = p.err;
    return false;
  }
  p.ws();
  if (p.i != text.size()) {
    p.fail("trailing characters");
    error = p.err;
    return false;
  }
  return true;
}

bool Json::parse_file(const std::string& path, Json& out, std::string& error) {
  std::string text;
  if (!hal::text::read_text_file(path, text, error)) return false;
  return parse(text, path, out, error);
}

}  // namespace bracelet::hosted
