// Turns a TBT sentence into the model's token ids with the table the model exports
// (token_table.json inside the TorchScript file), without a tokenizer library.
//
// Table: {"max_tokens": L, "bos": id, "eos": id, "pad": id, "unk": id, "pre_tokenizer": rule,
//         "words": {word: [ids...]}}
// Encoding: pre-tokenize the text into words by `rule` (see PreTokenize), map each word to its ids
// (a word missing from the table gives [unk]), then ids = [bos] + word ids + [eos], cut to L (the
// last kept id is eos when the sentence is longer), padded with pad; mask = 1 for non-padding.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace sng {
namespace runtime {

struct EncodedTbt {
  std::vector<int64_t> ids;   // [L]
  std::vector<uint8_t> mask;  // [L] 1 = real token, 0 = padding
};

class TokenEncoder {
 public:
  // Parses token_table.json text; throws std::invalid_argument naming the bad field.
  static TokenEncoder FromJson(const std::string& json_text);

  EncodedTbt Encode(const std::string& text) const;
  std::vector<std::string> PreTokenize(const std::string& text) const;

  int max_tokens() const { return max_tokens_; }
  const std::string& pre_tokenizer() const { return pre_tokenizer_; }

  // Rules understood by PreTokenize, the value of "pre_tokenizer" in the table:
  //   "lower_whitespace": lowercase ASCII letters, split on ASCII whitespace.
  //   "lower_words_punct": lowercase ASCII letters; a word is a maximal run of [a-z0-9'.] where a
  //      '.' counts only between two digits (so "12.5" stays whole); any other non-space byte
  //      ("," ":" ";" "." "!" "?" "(" ")" ...) is a word of its own; whitespace separates.
  static const std::vector<std::string>& KnownRules();

 private:
  int max_tokens_ = 0;
  int64_t bos_ = 0, eos_ = 0, pad_ = 0, unk_ = 0;
  std::string pre_tokenizer_;
  std::unordered_map<std::string, std::vector<int64_t>> words_;
};

}  // namespace runtime
}  // namespace sng
