// A QA-capable model's generation interface (SNG-VLA-QA, exported with model.qa): what the
// explainer (explainer.h) needs from the file. Only torch_model.cc implements it with torch.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "runtime/model.h"

namespace sng {
namespace runtime {

// metadata.json["qa"] of a QA-capable file (sng/training/export.py qa_metadata).
struct QaMetadata {
  int max_prompt_tokens = 0;                   // [-] question incl. [bos], [eos]
  int max_answer_tokens = 0;                   // [-] answer incl. [bos], [eos]
  std::map<std::string, std::string> prompts;  // question type -> the question the runtime asks
};

// Parses the "qa" block of metadata.json text; throws std::invalid_argument naming the missing
// or bad field ("metadata.json has no 'qa' block" for a file exported without model.qa).
QaMetadata ParseQaMetadata(const std::string& metadata_json);

// The model's generation interface (the file's qa_prefill / qa_step, torch_model.cc).
class AnswerModel {
 public:
  virtual ~AnswerModel() = default;
  virtual const QaMetadata& qa() const = 0;
  virtual const TokenEncoder& encoder() const = 0;
  // Greedy answer ids after `prompt_ids` ([bos] question [eos] [bos]) on `inputs`: at most
  // `max_new_tokens` ids, the last one the table's eos when the model ended the answer. Throws
  // std::runtime_error when inference fails.
  virtual std::vector<int64_t> Generate(const ModelInputs& inputs,
                                        const std::vector<int64_t>& prompt_ids,
                                        int max_new_tokens) = 0;
};

// Loads the TorchScript file's QA methods (not frozen or optimized: one module of its own, so
// the explainer thread shares nothing with the planning forward). Throws std::runtime_error
// naming the file and what is missing (no qa block, no qa_prefill / qa_step method).
std::unique_ptr<AnswerModel> LoadTorchScriptAnswerModel(const std::string& path);

}  // namespace runtime
}  // namespace sng
