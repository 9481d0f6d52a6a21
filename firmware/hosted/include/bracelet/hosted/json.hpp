// A small JSON value, parser and writer for the project's own files (trials.json, arm.json,
// summary.json, the calibration file). The parser is strict RFC 8259: numbers are
// -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)? and finite (no hex, no leading zeros or '+', no NaN
// or Infinity), strings take only the standard escapes and no raw control characters, nesting stops
// at 64 levels. Errors are file:line:column: what. Files are read bounded (hal/text's
// bracelet/hal/text/text_file.hpp). host-sim reaches it as io/json.hpp (bracelet::hostsim::Json).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace bracelet::hosted {

class Json {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  Json() = default;
  static Json boolean(bool b);
  static Json number(double v);
  static Json string(std::string s);
  static Json array();
  static Json object();

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::kNull; }
  bool is_number() const { return type_ == Type::kNumber; }
  bool is_string() const { return type_ == Type::kString; }
  bool is_array() const { return type_ == Type::kArray; }
  bool is_object() const { return type_ == Type::kObject; }

  double as_number() const { return number_; }
  bool as_bool() const { return bool_; }
  const std::string& as_string() const { return string_; }
  const std::vector<Json>& items() const { return array_; }
  const std::vector<std::pair<std::string, Json>>& members() const { return object_; }

  /// Member lookup; nullptr when absent or not an object.
  const Json* find(const std::string& key) const;
  Json& push(Json v);                         ///< appends to an array
  Json& set(const std::string& key, Json v);  ///< sets an object member (insertion order kept)

  /// Serialises; `indent` < 0: one line.
  std::string dump(int indent = -1) const;

  /// Parses `text`; on error returns false and sets `error` to "name:line:col: what".
  static bool parse(const std::string& text, const std::string& name, Json& out,
                    std::string& error);
  static bool parse_file(const std::string& path, Json& out, std::string& error);

 private:
  void dump_to(std::string& s, int indent, int depth) const;
  Type type_ = Type::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<Json> array_;
  std::vector<std::pair<std::string, Json>> object_;
};

}  // namespace bracelet::hosted
