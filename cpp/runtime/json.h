// Typed, field-naming access to the model's metadata.json and token_table.json. Parsing is
// nlohmann-json's (RFC 8259: no NaN or comments); this class adds accessors whose errors name the
// field (`metadata.json.path.num_points: expected a JSON number, got string`).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace sng {
namespace runtime {

class Json {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  // Parses `text` (nesting at most 64 deep); throws std::invalid_argument with the byte offset
  // on malformed input. A key given twice keeps its last value.
  static Json Parse(const std::string& text);

  Type type() const { return type_; }
  bool is_object() const { return type_ == Type::kObject; }
  bool is_array() const { return type_ == Type::kArray; }
  bool is_number() const { return type_ == Type::kNumber; }
  bool is_string() const { return type_ == Type::kString; }

  // Typed access; each throws std::invalid_argument naming `what` when the type differs.
  double AsNumber(const std::string& what) const;
  int64_t AsInt(const std::string& what) const;  // number that is an exact integer
  const std::string& AsString(const std::string& what) const;
  bool AsBool(const std::string& what) const;
  const std::vector<Json>& AsArray(const std::string& what) const;
  const std::map<std::string, Json>& AsObject(const std::string& what) const;

  // Object member; throws std::invalid_argument naming `what`.`key` when absent.
  const Json& At(const std::string& key, const std::string& what) const;
  bool Has(const std::string& key) const;

 private:
  friend struct JsonBuilder;
  Type type_ = Type::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<Json> array_;
  std::map<std::string, Json> object_;
};

}  // namespace runtime
}  // namespace sng
