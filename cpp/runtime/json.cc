#include "runtime/json.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace sng {
namespace runtime {

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : s_(text) {}

  Json ParseDocument() {
    Json v = ParseValue(0);
    SkipSpace();
    if (pos_ != s_.size()) Fail("trailing characters after the JSON value");
    return v;
  }

 private:
  static constexpr int kMaxDepth = 64;

  [[noreturn]] void Fail(const std::string& why) const {
    throw std::invalid_argument("JSON: " + why + " at byte " + std::to_string(pos_));
  }

  void SkipSpace() {
    while (pos_ < s_.size() &&
           (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\r' || s_[pos_] == '\t')) {
      ++pos_;
    }
  }

  void Expect(const char* word) {
    for (const char* c = word; *c; ++c, ++pos_) {
      if (pos_ >= s_.size() || s_[pos_] != *c) Fail(std::string("expected '") + word + "'");
    }
  }

  Json ParseValue(int depth) {
    if (depth > kMaxDepth) Fail("nesting deeper than 64");
    SkipSpace();
    if (pos_ >= s_.size()) Fail("unexpected end of input");
    Json v;
    const char c = s_[pos_];
    if (c == '{') {
      v.type_ = Json::Type::kObject;
      ++pos_;
      SkipSpace();
      if (pos_ < s_.size() && s_[pos_] == '}') {
        ++pos_;
        return v;
      }
      while (true) {
        SkipSpace();
        if (pos_ >= s_.size() || s_[pos_] != '"') Fail("expected a string key");
        std::string key = ParseString();
        SkipSpace();
        if (pos_ >= s_.size() || s_[pos_] != ':') Fail("expected ':'");
        ++pos_;
        v.object_[key] = ParseValue(depth + 1);
        SkipSpace();
        if (pos_ < s_.size() && s_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (pos_ < s_.size() && s_[pos_] == '}') {
          ++pos_;
          return v;
        }
        Fail("expected ',' or '}'");
      }
    }
    if (c == '[') {
      v.type_ = Json::Type::kArray;
      ++pos_;
      SkipSpace();
      if (pos_ < s_.size() && s_[pos_] == ']') {
        ++pos_;
        return v;
      }
      while (true) {
        v.array_.push_back(ParseValue(depth + 1));
        SkipSpace();
        if (pos_ < s_.size() && s_[pos_] == ',') {
          ++pos_;
          continue;
        }
        if (pos_ < s_.size() && s_[pos_] == ']') {
          ++pos_;
          return v;
        }
        Fail("expected ',' or ']'");
      }
    }
    if (c == '"') {
      v.type_ = Json::Type::kString;
      v.string_ = ParseString();
      return v;
    }
    if (c == 't') {
      Expect("true");
      v.type_ = Json::Type::kBool;
      v.bool_ = true;
      return v;
    }
    if (c == 'f') {
      Expect("false");
      v.type_ = Json::Type::kBool;
      return v;
    }
    if (c == 'n') {
      Expect("null");
      return v;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
      const char* begin = s_.c_str() + pos_;
      char* end = nullptr;
      v.type_ = Json::Type::kNumber;
      v.number_ = std::strtod(begin, &end);
      if (end == begin) Fail("bad number");
      pos_ += static_cast<size_t>(end - begin);
      return v;
    }
    // Non-standard but written by Python's json.dumps for non-finite floats.
    if (c == 'N') {
      Expect("NaN");
      v.type_ = Json::Type::kNumber;
      v.number_ = std::nan("");
      return v;
    }
    Fail(std::string("unexpected character '") + c + "'");
  }

  static void AppendUtf8(uint32_t cp, std::string* out) {
    if (cp < 0x80) {
      out->push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }

  uint32_t ParseHex4() {
    if (pos_ + 4 > s_.size()) Fail("short \\u escape");
    uint32_t cp = 0;
    for (int i = 0; i < 4; ++i) {
      const char h = s_[pos_++];
      cp <<= 4;
      if (h >= '0' && h <= '9') {
        cp |= static_cast<uint32_t>(h - '0');
      } else if (h >= 'a' && h <= 'f') {
        cp |= static_cast<uint32_t>(h - 'a' + 10);
      } else if (h >= 'A' && h <= 'F') {
        cp |= static_cast<uint32_t>(h - 'A' + 10);
      } else {
        Fail("bad hex digit in \\u escape");
      }
    }
    return cp;
  }

  std::string ParseString() {
    ++pos_;  // opening quote
    std::string out;
    while (true) {
      if (pos_ >= s_.size()) Fail("unterminated string");
      const char c = s_[pos_++];
      if (c == '"') return out;
      if (c != '\\') {
        out.push_back(c);
        continue;
      }
      if (pos_ >= s_.size()) Fail("unterminated escape");
      const char e = s_[pos_++];
      switch (e) {
        case '"': out.push_back('"'); break;
        case '\\': out.push_back('\\'); break;
        case '/': out.push_back('/'); break;
        case 'b': out.push_back('\b'); break;
        case 'f': out.push_back('\f'); break;
        case 'n': out.push_back('\n'); break;
        case 'r': out.push_back('\r'); break;
        case 't': out.push_back('\t'); break;
        case 'u': {
          uint32_t cp = ParseHex4();
          if (cp >= 0xD800 && cp < 0xDC00) {  // surrogate pair
            if (pos_ + 2 > s_.size() || s_[pos_] != '\\' || s_[pos_ + 1] != 'u') {
              Fail("lone high surrogate");
            }
            pos_ += 2;
            const uint32_t lo = ParseHex4();
            if (lo < 0xDC00 || lo >= 0xE000) Fail("bad low surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          AppendUtf8(cp, &out);
          break;
        }
        default: Fail(std::string("bad escape '\\") + e + "'");
      }
    }
  }

  const std::string& s_;
  size_t pos_ = 0;
};

Json Json::Parse(const std::string& text) { return JsonParser(text).ParseDocument(); }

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
