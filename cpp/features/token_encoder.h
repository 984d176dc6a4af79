// Turns a TBT sentence into the model's token ids with the table the model exports
// (token_table.json inside the TorchScript file), without a tokenizer library.
//
// Table: {"max_tokens": L, "bos": id, "eos": id, "pad": id, "unk": id, "pre_tokenizer": rule,
//         "words": {word: [ids...]}}
// Encoding (the one implementation; sng/models/tokenizer.py's TableEncoder wraps it): pre-tokenize
// the text into words (see PreTokenize), map each word to its ids (a word missing from the table
// gives [unk]), then ids = [bos] + word ids cut to L - 1, + [eos], padded with pad to L;
// mask = 1 on the non-padding positions. The same encoder serves TBT sentences and free text
// (SNG-QA answers): with the text rule (kTextRule, KnownRules()[2]) both are cut by the SNG
// core's TbtTokens, the project's one rule.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace sng {
namespace features {

struct EncodedTbt {
  std::vector<int64_t> ids;   // [L]
  std::vector<uint8_t> mask;  // [L] 1 = real token, 0 = padding
};

class TokenEncoder {
 public:
  // Parses token_table.json text; throws std::invalid_argument naming the bad field.
  static TokenEncoder FromJson(const std::string& json_text);

  // Both throw std::invalid_argument for text that is not ASCII.
  EncodedTbt Encode(const std::string& text) const;
  std::vector<std::string> PreTokenize(const std::string& text) const;

  int max_tokens() const { return max_tokens_; }
  const std::string& pre_tokenizer() const { return pre_tokenizer_; }

  // The rules the table may name in "pre_tokenizer"; the text must be ASCII and case is kept.
  // [0] the split-character rule of tables exported before the text rule
  //     (sng/models/tokenizer.py, SPLIT_CHARS_RULE): split on ASCII whitespace [ \t\n\v\f\r];
  //     then each of ( ) , . : is a word of its own. Kept so that those files load; on TBT
  //     sentences it cuts exactly as [2].
  // [1] byte-level BPE tables (sng/models/hf_tokenizer.py, WS_PREFIX_RULE): a word starts at the
  //     beginning of the text and at each ASCII whitespace character, which stays as the word's
  //     first character ("In 35 m." -> "In", " 35", " m."); the table's keys carry that space.
  // [2] the text rule (sng/models/tokenizer.py, PRE_TOKENIZER_RULE; TextRule()): words, numbers
  //     and single punctuation characters, sng::TbtTokens (cpp/sng/tbt.h). For TBT sentences and
  //     free text alike; the project tokenizer's tables name it.
  static const std::vector<std::string>& KnownRules();
  static const std::string& TextRule();

  // The canonical text of tokens cut by the text rule, its inverse on canonical text
  // (Detokenize(TbtTokens(t)) == t for every TBT sentence and every SNG-QA answer): tokens joined
  // by one space, except none before ) , . : ; ! ? %, none after (, none around /, and none
  // between a sign "-" and the number after it when the "-" starts the text or follows a
  // punctuation token other than ")" ("(2.5, -0.3)"). Throws std::invalid_argument for an empty
  // token or one with whitespace.
  static std::string Detokenize(const std::vector<std::string>& tokens);

 private:
  int max_tokens_ = 0;
  int64_t bos_ = 0, eos_ = 0, pad_ = 0, unk_ = 0;
  std::string pre_tokenizer_;
  std::unordered_map<std::string, std::vector<int64_t>> words_;
};

}  // namespace features
}  // namespace sng
