#include "runtime/token_encoder.h"

#include <algorithm>
#include <stdexcept>

#include "runtime/json.h"

namespace sng {
namespace runtime {

namespace {

constexpr char kRuleLowerWhitespace[] = "lower_whitespace";
constexpr char kRuleLowerWordsPunct[] = "lower_words_punct";

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }
bool IsWordChar(char c) { return (c >= 'a' && c <= 'z') || IsDigit(c) || c == '\''; }
char Lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

}  // namespace

const std::vector<std::string>& TokenEncoder::KnownRules() {
  static const std::vector<std::string> rules = {kRuleLowerWhitespace, kRuleLowerWordsPunct};
  return rules;
}

TokenEncoder TokenEncoder::FromJson(const std::string& json_text) {
  const Json doc = Json::Parse(json_text);
  const std::string w = "token_table.json";
  TokenEncoder enc;
  const int64_t max_tokens = doc.At("max_tokens", w).AsInt(w + ".max_tokens");
  if (max_tokens < 2 || max_tokens > 4096) {
    throw std::invalid_argument(w + ".max_tokens: expected 2..4096, got " +
                                std::to_string(max_tokens));
  }
  enc.max_tokens_ = static_cast<int>(max_tokens);
  enc.bos_ = doc.At("bos", w).AsInt(w + ".bos");
  enc.eos_ = doc.At("eos", w).AsInt(w + ".eos");
  enc.pad_ = doc.At("pad", w).AsInt(w + ".pad");
  enc.unk_ = doc.At("unk", w).AsInt(w + ".unk");
  enc.pre_tokenizer_ = doc.At("pre_tokenizer", w).AsString(w + ".pre_tokenizer");
  const auto& rules = KnownRules();
  if (std::find(rules.begin(), rules.end(), enc.pre_tokenizer_) == rules.end()) {
    std::string known;
    for (const auto& r : rules) known += (known.empty() ? "" : ", ") + r;
    throw std::invalid_argument(w + ".pre_tokenizer: unknown rule '" + enc.pre_tokenizer_ +
                                "', expected one of: " + known);
  }
  for (const auto& [word, ids] : doc.At("words", w).AsObject(w + ".words")) {
    const std::string what = w + ".words['" + word + "']";
    std::vector<int64_t> v;
    for (const Json& id : ids.AsArray(what)) v.push_back(id.AsInt(what));
    if (v.empty()) throw std::invalid_argument(what + ": empty id list");
    enc.words_.emplace(word, std::move(v));
  }
  return enc;
}

std::vector<std::string> TokenEncoder::PreTokenize(const std::string& text) const {
  std::string low(text);
  std::transform(low.begin(), low.end(), low.begin(), Lower);
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&]() {
    if (!cur.empty()) out.push_back(cur);
    cur.clear();
  };
  if (pre_tokenizer_ == kRuleLowerWhitespace) {
    for (char c : low) {
      if (IsSpace(c)) {
        flush();
      } else {
        cur.push_back(c);
      }
    }
    flush();
    return out;
  }
  // kRuleLowerWordsPunct
  for (size_t i = 0; i < low.size(); ++i) {
    const char c = low[i];
    if (IsSpace(c)) {
      flush();
    } else if (IsWordChar(c)) {
      cur.push_back(c);
    } else if (c == '.' && !cur.empty() && IsDigit(cur.back()) && i + 1 < low.size() &&
               IsDigit(low[i + 1])) {
      cur.push_back(c);
    } else {
      flush();
      out.emplace_back(1, c);
    }
  }
  flush();
  return out;
}

EncodedTbt TokenEncoder::Encode(const std::string& text) const {
  const size_t L = static_cast<size_t>(max_tokens_);
  EncodedTbt e;
  e.ids.reserve(L);
  e.ids.push_back(bos_);
  for (const std::string& word : PreTokenize(text)) {
    const auto it = words_.find(word);
    if (it == words_.end()) {
      e.ids.push_back(unk_);
    } else {
      e.ids.insert(e.ids.end(), it->second.begin(), it->second.end());
    }
    if (e.ids.size() >= L) break;
  }
  if (e.ids.size() >= L) e.ids.resize(L - 1);
  e.ids.push_back(eos_);
  e.mask.assign(e.ids.size(), 1);
  e.ids.resize(L, pad_);
  e.mask.resize(L, 0);
  return e;
}

}  // namespace runtime
}  // namespace sng
