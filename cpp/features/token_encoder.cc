#include "features/token_encoder.h"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "runtime/json.h"
#include "sng/tbt.h"

namespace sng {
namespace features {

namespace {

using runtime::Json;

// The rule of tables from before the text rule (each split character a word wherever it occurs).
constexpr char kSplitCharsRule[] =
    "ascii-only; split on ASCII whitespace [ \\t\\n\\v\\f\\r]; each of the characters ( ) , . : "
    "is a word of its own wherever it occurs; case kept";
// The rule for byte-level BPE tables (sng/models/hf_tokenizer.py, WS_PREFIX_RULE): a word starts
// at the beginning of the text and at every whitespace character, which is kept as its first byte.
constexpr char kWsPrefixRule[] =
    "ascii-only; a word starts at the beginning of the text and at each ASCII whitespace "
    "character [ \\t\\n\\v\\f\\r], which stays as the word's first character; case kept";

// The project's one rule for text (sng::TbtTokens); its name as tables carry it.
constexpr char kTextRule[] =
    "sng-text-1: ascii; whitespace [ \\t\\n\\v\\f\\r] separates; a word is a letter then letters "
    "or digits, a hyphen inside when a letter follows (U-turn); a number is digits with an "
    "optional fraction .digits; every other printable character is a token of its own; control "
    "characters refused; case kept";

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}
bool IsSplitChar(char c) { return c == '(' || c == ')' || c == ',' || c == '.' || c == ':'; }

}  // namespace

const std::vector<std::string>& TokenEncoder::KnownRules() {
  static const std::vector<std::string> rules = {kSplitCharsRule, kWsPrefixRule, kTextRule};
  return rules;
}

const std::string& TokenEncoder::TextRule() {
  static const std::string rule = kTextRule;
  return rule;
}

std::string TokenEncoder::Detokenize(const std::vector<std::string>& tokens) {
  const auto is_punct = [](const std::string& t) {
    return t.size() == 1 && !std::isalnum(static_cast<unsigned char>(t[0]));
  };
  const auto is_number = [](const std::string& t) {
    return !t.empty() && t[0] >= '0' && t[0] <= '9';
  };
  std::string out;
  for (size_t i = 0; i < tokens.size(); ++i) {
    const std::string& t = tokens[i];
    if (t.empty()) throw std::invalid_argument("tokens[" + std::to_string(i) + "]: empty");
    for (char c : t) {
      if (IsSpace(c)) {
        throw std::invalid_argument("tokens[" + std::to_string(i) + "]: '" + t +
                                    "' contains whitespace");
      }
    }
    if (i > 0) {
      const std::string& prev = tokens[i - 1];
      const bool sign = prev == "-" && is_number(t) &&
                        (i == 1 || (is_punct(tokens[i - 2]) && tokens[i - 2] != ")"));
      const bool no_space =
          (t.size() == 1 && std::string("),.:;!?%").find(t[0]) != std::string::npos) ||
          prev == "(" || prev == "/" || t == "/" || sign;
      if (!no_space) out.push_back(' ');
    }
    out += t;
  }
  return out;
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
    if (v.size() != 1 && enc.not_decodable_.empty()) {
      enc.not_decodable_ = what + " has " + std::to_string(v.size()) +
                           " ids (Decode needs a word-level table, one id per word)";
    } else if (v.size() == 1 && !enc.id_words_.emplace(v[0], word).second &&
               enc.not_decodable_.empty()) {
      enc.not_decodable_ = "id " + std::to_string(v[0]) + " is both '" + enc.id_words_.at(v[0]) +
                           "' and '" + word + "'";
    }
    enc.words_.emplace(word, std::move(v));
  }
  if (enc.pre_tokenizer_ != kTextRule && enc.not_decodable_.empty()) {
    enc.not_decodable_ = w +
                         ".pre_tokenizer is not the text rule (Decode writes its canonical "
                         "text)";
  }
  return enc;
}

bool TokenEncoder::decodable(std::string* why_not) const {
  if (why_not != nullptr) *why_not = not_decodable_;
  return not_decodable_.empty();
}

std::vector<int64_t> TokenEncoder::EncodeText(const std::string& text, int max_ids) const {
  std::vector<int64_t> ids = {bos_};
  for (const std::string& word : PreTokenize(text)) {
    const auto it = words_.find(word);
    if (it == words_.end()) {
      throw std::invalid_argument("text '" + text + "': word '" + word +
                                  "' is not in the token table");
    }
    ids.insert(ids.end(), it->second.begin(), it->second.end());
  }
  ids.push_back(eos_);
  if (static_cast<int64_t>(ids.size()) > max_ids) {
    throw std::invalid_argument("text '" + text + "': " + std::to_string(ids.size()) +
                                " ids with [bos] and [eos], more than " + std::to_string(max_ids));
  }
  return ids;
}

std::string TokenEncoder::Decode(const std::vector<int64_t>& ids) const {
  if (!not_decodable_.empty()) {
    throw std::invalid_argument("token table cannot be decoded: " + not_decodable_);
  }
  std::vector<std::string> tokens;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] == eos_) break;
    const auto it = id_words_.find(ids[i]);
    if (it == id_words_.end()) {
      const std::string what = ids[i] == unk_   ? " ([unk])"
                               : ids[i] == bos_ ? " ([bos])"
                               : ids[i] == pad_ ? " ([pad])"
                                                : " (not in the table)";
      throw std::invalid_argument("ids[" + std::to_string(i) + "] = " + std::to_string(ids[i]) +
                                  what + " is no word");
    }
    tokens.push_back(it->second);
  }
  return Detokenize(tokens);
}

std::vector<std::string> TokenEncoder::PreTokenize(const std::string& text) const {
  if (pre_tokenizer_ == kTextRule) return TbtTokens(text);
  const bool ws_prefix = pre_tokenizer_ == kWsPrefixRule;
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&]() {
    if (!cur.empty()) out.push_back(cur);
    cur.clear();
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (static_cast<unsigned char>(c) >= 0x80) {
      throw std::invalid_argument("TBT text: byte " + std::to_string(i) +
                                  " is not ASCII (the TBT grammar is ASCII)");
    }
    if (ws_prefix) {
      if (IsSpace(c)) flush();
      cur.push_back(c);
    } else if (IsSpace(c)) {
      flush();
    } else if (IsSplitChar(c)) {
      flush();
      out.emplace_back(1, c);
    } else {
      cur.push_back(c);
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

}  // namespace features
}  // namespace sng
