#include "runtime/json.h"

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace sng {
namespace runtime {

// nlohmann's document -> this class's tree.
struct JsonBuilder {
  static constexpr int kMaxDepth = 64;

  static Json Build(const nlohmann::json& j, int depth) {
    if (depth > kMaxDepth) throw std::invalid_argument("JSON: nesting deeper than 64");
    Json v;
    switch (j.type()) {
      case nlohmann::json::value_t::null:
      case nlohmann::json::value_t::discarded: v.type_ = Json::Type::kNull; break;
      case nlohmann::json::value_t::boolean:
        v.type_ = Json::Type::kBool;
        v.bool_ = j.get<bool>();
        break;
      case nlohmann::json::value_t::number_integer:
      case nlohmann::json::value_t::number_unsigned:
      case nlohmann::json::value_t::number_float:
        v.type_ = Json::Type::kNumber;
        v.number_ = j.get<double>();
        break;
      case nlohmann::json::value_t::string:
        v.type_ = Json::Type::kString;
        v.string_ = j.get<std::string>();
        break;
      case nlohmann::json::value_t::array:
        v.type_ = Json::Type::kArray;
        v.array_.reserve(j.size());
        for (const auto& item : j) v.array_.push_back(Build(item, depth + 1));
        break;
      case nlohmann::json::value_t::object:
        v.type_ = Json::Type::kObject;
        for (const auto& [key, item] : j.items()) v.object_.emplace(key, Build(item, depth + 1));
        break;
      case nlohmann::json::value_t::binary:
        throw std::invalid_argument("JSON: binary values are not JSON");
    }
    return v;
  }
};

Json Json::Parse(const std::string& text) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte: the 1-based position of the last byte read
    throw std::invalid_argument("JSON: malformed at byte " +
                                std::to_string(e.byte > 0 ? e.byte - 1 : 0) + " (" + e.what() +
                                ")");
  }
  return JsonBuilder::Build(doc, 1);
}

namespace {
const char* TypeName(Json::Type t) {
  switch (t) {
    case Json::Type::kNull: return "null";
    case Json::Type::kBool: return "bool";
    case Json::Type::kNumber: return "number";
    case Json::Type::kString: return "string";
    case Json::Type::kArray: return "array";
    case Json::Type::kObject: return "object";
  }
  return "?";
}

[[noreturn]] void WrongType(const std::string& what, const char* want, Json::Type got) {
  throw std::invalid_argument(what + ": expected a JSON " + want + ", got " + TypeName(got));
}
}  // namespace

double Json::AsNumber(const std::string& what) const {
  if (type_ != Type::kNumber) WrongType(what, "number", type_);
  return number_;
}

int64_t Json::AsInt(const std::string& what) const {
  const double v = AsNumber(what);
  if (!std::isfinite(v) || std::floor(v) != v || std::fabs(v) > 9.0e15) {
    throw std::invalid_argument(what + ": expected an integer, got " + std::to_string(v));
  }
  return static_cast<int64_t>(v);
}

const std::string& Json::AsString(const std::string& what) const {
  if (type_ != Type::kString) WrongType(what, "string", type_);
  return string_;
}

bool Json::AsBool(const std::string& what) const {
  if (type_ != Type::kBool) WrongType(what, "bool", type_);
  return bool_;
}

const std::vector<Json>& Json::AsArray(const std::string& what) const {
  if (type_ != Type::kArray) WrongType(what, "array", type_);
  return array_;
}

const std::map<std::string, Json>& Json::AsObject(const std::string& what) const {
  if (type_ != Type::kObject) WrongType(what, "object", type_);
  return object_;
}

const Json& Json::At(const std::string& key, const std::string& what) const {
  const auto& obj = AsObject(what);
  const auto it = obj.find(key);
  if (it == obj.end()) throw std::invalid_argument(what + ": missing key '" + key + "'");
  return it->second;
}

bool Json::Has(const std::string& key) const {
  return type_ == Type::kObject && object_.count(key) > 0;
}

}  // namespace runtime
}  // namespace sng
