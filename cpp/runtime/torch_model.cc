// The only translation unit that includes torch headers.
#include <ATen/Context.h>
#include <ATen/Parallel.h>
#include <torch/script.h>

#include <fstream>
#include <stdexcept>

#include "runtime/answer_model.h"
#include "runtime/model.h"

namespace sng {
namespace runtime {

namespace {

std::vector<std::string> ExpectedArguments(const ModelMetadata& meta) {
  std::vector<std::string> names = {"tbt_ids", "tbt_mask", "path", "path_mask",
                                    "command", "image",    "ego"};
  if (meta.reads_front_narrow) names.push_back("image_front_narrow");
  if (meta.reads_lights) names.push_back("lights");
  return names;
}

std::string Joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

void Check(bool ok, const std::string& what) {
  if (!ok) throw std::runtime_error("model: " + what);
}

std::string ShapeString(const torch::Tensor& t) {
  std::string s = "[";
  for (int64_t d = 0; d < t.dim(); ++d) s += (d ? ", " : "") + std::to_string(t.size(d));
  return s + "]";
}

// The forward inputs of `in` as batch-of-one tensors, checked against the metadata. from_blob
// does not copy: `in` must outlive the call that reads them (const_cast: read only).
std::vector<torch::IValue> ForwardArgs(const ModelInputs& in, const ModelMetadata& meta,
                                       int64_t L) {
  const int64_t N = meta.path_num_points;
  const int64_t H = meta.image.height;
  const int64_t W = meta.image.width;
  Check(in.tbt_ids.size() == static_cast<size_t>(L) && in.tbt_mask.size() == in.tbt_ids.size(),
        "tbt_ids/tbt_mask length " + std::to_string(in.tbt_ids.size()) + ", expected " +
            std::to_string(L));
  Check(
      in.path.size() == static_cast<size_t>(2 * N) && in.path_mask.size() == static_cast<size_t>(N),
      "path length " + std::to_string(in.path.size() / 2) + ", expected " + std::to_string(N));
  Check(in.image.size() == static_cast<size_t>(3 * H * W),
        "image length " + std::to_string(in.image.size()) + ", expected " +
            std::to_string(3 * H * W));
  const size_t narrow_size = meta.reads_front_narrow ? static_cast<size_t>(3 * H * W) : 0;
  Check(in.image_front_narrow.size() == narrow_size,
        "image_front_narrow length " + std::to_string(in.image_front_narrow.size()) +
            ", expected " + std::to_string(narrow_size));
  const size_t lights_size = meta.reads_lights ? static_cast<size_t>(features::kLightChannels) : 0;
  Check(in.lights.size() == lights_size, "lights length " + std::to_string(in.lights.size()) +
                                             ", expected " + std::to_string(lights_size));
  auto i64 = torch::TensorOptions().dtype(torch::kInt64);
  auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  torch::Tensor ids = torch::from_blob(const_cast<int64_t*>(in.tbt_ids.data()), {1, L}, i64);
  torch::Tensor mask = torch::from_blob(const_cast<uint8_t*>(in.tbt_mask.data()), {1, L},
                                        torch::TensorOptions().dtype(torch::kUInt8))
                           .to(torch::kBool);
  torch::Tensor path = torch::from_blob(const_cast<float*>(in.path.data()), {1, N, 2}, f32);
  torch::Tensor path_mask = torch::from_blob(const_cast<float*>(in.path_mask.data()), {1, N}, f32);
  torch::Tensor command = torch::full({1}, in.command, i64);
  torch::Tensor image = torch::from_blob(const_cast<float*>(in.image.data()), {1, 3, H, W}, f32);
  torch::Tensor ego = torch::from_blob(const_cast<float*>(in.ego.data()), {1, 4}, f32);
  std::vector<torch::IValue> args{ids, mask, path, path_mask, command, image, ego};
  if (meta.reads_front_narrow) {
    args.emplace_back(
        torch::from_blob(const_cast<float*>(in.image_front_narrow.data()), {1, 3, H, W}, f32));
  }
  if (meta.reads_lights) {  // the last argument, after ego and image_front_narrow
    args.emplace_back(
        torch::from_blob(const_cast<float*>(in.lights.data()), {1, features::kLightChannels}, f32));
  }
  return args;
}

// An exported model file (python/sng/training/export.py), in eval mode, with its extra files
// metadata.json and token_table.json read into *extra; every failure names the file.
torch::jit::Module LoadExported(const std::string& path, torch::jit::ExtraFilesMap* extra) {
  if (!std::ifstream(path).good()) {
    throw std::runtime_error("model file '" + path +
                             "' not found: expected a TorchScript file exported by the model "
                             "tooling (models/<name>.pt)");
  }
  *extra = {{"metadata.json", ""}, {"token_table.json", ""}};
  torch::jit::Module module;
  try {
    module = torch::jit::load(path, torch::kCPU, *extra);
  } catch (const std::exception& e) {
    throw std::runtime_error("model file '" + path +
                             "' is not a loadable TorchScript module: " + e.what());
  }
  module.eval();
  for (const char* name : {"metadata.json", "token_table.json"}) {
    if ((*extra)[name].empty()) {
      throw std::runtime_error("model file '" + path + "' has no extra file '" + name +
                               "' (expected torch.jit.save(..., _extra_files={'" + name +
                               "': ...}))");
    }
  }
  return module;
}

class TorchScriptModel final : public TrajectoryModel {
 public:
  TorchScriptModel(const std::string& path, int num_threads, bool optimize) {
    if (num_threads < 1) {
      throw std::runtime_error("model threads: expected >= 1, got " + std::to_string(num_threads));
    }
    at::set_num_threads(num_threads);
    torch::jit::ExtraFilesMap extra;
    module_ = LoadExported(path, &extra);
    try {
      metadata_ = ParseModelMetadata(extra["metadata.json"]);
      encoder_ = TokenEncoder::FromJson(extra["token_table.json"]);
    } catch (const std::exception& e) {
      throw std::runtime_error("model file '" + path + "': " + e.what());
    }
    if (!module_.find_method("forward")) {
      throw std::runtime_error("model file '" + path + "' has no forward() method");
    }
    std::vector<std::string> got;
    const auto& args = module_.get_method("forward").function().getSchema().arguments();
    for (size_t i = 1; i < args.size(); ++i) got.push_back(args[i].name());  // [0] is self
    if (got != ExpectedArguments(metadata_)) {
      throw std::runtime_error("model file '" + path + "': forward(" + Joined(got) +
                               ") does not match the expected forward(" +
                               Joined(ExpectedArguments(metadata_)) +
                               ") of its metadata.json input_spec");
    }
    if (optimize) {
      // The MKLDNN rewrite of optimize_for_inference is left out: for the shipped model at
      // batch 1 the graph with it was slower than without (6.2-6.3 vs 5.9 ms p50, 2 threads);
      // the rest of the pass (weights folded, attention fused) is ~10-15 % faster than the saved
      // module (python/benchmarks/runtime_model_optimize.py).
      const bool mkldnn = at::globalContext().userEnabledMkldnn();
      at::globalContext().setUserEnabledMkldnn(false);
      try {
        module_ = torch::jit::optimize_for_inference(module_);
        at::globalContext().setUserEnabledMkldnn(mkldnn);
      } catch (const std::exception& e) {
        at::globalContext().setUserEnabledMkldnn(mkldnn);
        throw std::runtime_error("model file '" + path +
                                 "': torch.jit.optimize_for_inference failed (set "
                                 "model_optimize = false to run it as saved): " +
                                 e.what());
      }
    }
    // One trial forward proves dtypes and the output shape before the node starts serving.
    ModelInputs trial;
    trial.tbt_ids.assign(static_cast<size_t>(encoder_.max_tokens()), 0);
    trial.tbt_mask.assign(static_cast<size_t>(encoder_.max_tokens()), 1);
    trial.path.assign(static_cast<size_t>(metadata_.path_num_points) * 2, 0.0f);
    trial.path_mask.assign(static_cast<size_t>(metadata_.path_num_points), 1.0f);
    trial.image.assign(static_cast<size_t>(3 * metadata_.image.width * metadata_.image.height),
                       0.0f);
    if (metadata_.reads_front_narrow) trial.image_front_narrow = trial.image;
    if (metadata_.reads_lights) {
      const std::array<float, features::kLightChannels> none = features::NoLightChannels();
      trial.lights.assign(none.begin(), none.end());
    }
    try {
      Predict(trial);
    } catch (const std::exception& e) {
      throw std::runtime_error("model file '" + path + "': trial forward failed: " + e.what());
    }
  }

  const ModelMetadata& metadata() const override { return metadata_; }
  const TokenEncoder& encoder() const override { return encoder_; }

  ModelPlan Predict(const ModelInputs& in) override {
    c10::InferenceMode guard;
    const torch::IValue out = module_.forward(ForwardArgs(in, metadata_, encoder_.max_tokens()));
    Check(out.isTensor(), "forward() returned a non-tensor");
    const torch::Tensor t = out.toTensor().to(torch::kFloat64).contiguous();
    Check(t.dim() == 3 && t.size(0) == 1 && t.size(1) == metadata_.num_poses && t.size(2) == 3,
          "forward() returned shape " + ShapeString(t) + ", expected [1, " +
              std::to_string(metadata_.num_poses) + ", 3]");
    ModelPlan plan(static_cast<size_t>(metadata_.num_poses));
    const double* p = t.data_ptr<double>();
    for (size_t k = 0; k < plan.size(); ++k) plan[k] = {p[3 * k], p[3 * k + 1], p[3 * k + 2]};
    return plan;
  }

 private:
  torch::jit::Module module_;
  ModelMetadata metadata_;
  TokenEncoder encoder_;
};

// The QA methods of a QA-capable file (sng/training/export.py): qa_prefill(prompt_ids,
// prompt_valid, <forward inputs>) -> (logits, k, v, key_valid, next_position) and
// qa_step(token, position, k, v, key_valid) -> (logits, k, v, key_valid); the greedy loop is
// here, as sng/models/sng_vla.py generate_answer runs it.
class TorchScriptAnswerModel final : public AnswerModel {
 public:
  explicit TorchScriptAnswerModel(const std::string& path) {
    torch::jit::ExtraFilesMap extra;
    module_ = LoadExported(path, &extra);
    try {
      metadata_ = ParseModelMetadata(extra["metadata.json"]);
      qa_ = ParseQaMetadata(extra["metadata.json"]);
      encoder_ = TokenEncoder::FromJson(extra["token_table.json"]);
    } catch (const std::exception& e) {
      throw std::runtime_error("model file '" + path + "': " + e.what());
    }
    for (const char* name : {"qa_prefill", "qa_step"}) {
      if (!module_.find_method(name)) {
        throw std::runtime_error("model file '" + path + "' has no " + name +
                                 "() method (export a model trained with model.qa: true)");
      }
    }
  }

  const QaMetadata& qa() const override { return qa_; }
  const TokenEncoder& encoder() const override { return encoder_; }

  std::vector<int64_t> Generate(const ModelInputs& in, const std::vector<int64_t>& prompt_ids,
                                int max_new_tokens) override {
    c10::InferenceMode guard;
    const auto n = static_cast<int64_t>(prompt_ids.size());
    Check(n >= 1, "empty prompt");
    torch::Tensor prompt = torch::from_blob(const_cast<int64_t*>(prompt_ids.data()), {1, n},
                                            torch::TensorOptions().dtype(torch::kInt64));
    std::vector<torch::IValue> args{prompt, torch::ones({1, n}, torch::kBool)};
    for (auto& a : ForwardArgs(in, metadata_, encoder_.max_tokens())) args.push_back(a);
    auto out = module_.get_method("qa_prefill")(args).toTuple()->elements();
    Check(out.size() == 5,
          "qa_prefill() returned " + std::to_string(out.size()) + " values, expected 5");
    torch::Tensor logits = out[0].toTensor();
    torch::IValue k = out[1], v = out[2], valid = out[3];
    const torch::Tensor position = out[4].toTensor();
    std::vector<int64_t> ids;
    const int64_t eos = encoder_.eos();
    for (int t = 0; t < max_new_tokens; ++t) {
      Check(logits.dim() == 2 && logits.size(0) == 1,
            "qa logits of shape " + ShapeString(logits) + ", expected [1, vocab]");
      const int64_t token = logits.argmax(-1).item<int64_t>();
      ids.push_back(token);
      if (token == eos || t + 1 == max_new_tokens) break;
      auto step = module_
                      .get_method("qa_step")(std::vector<torch::IValue>{
                          torch::full({1, 1}, token, torch::kInt64), position + t, k, v, valid})
                      .toTuple()
                      ->elements();
      Check(step.size() == 4,
            "qa_step() returned " + std::to_string(step.size()) + " values, expected 4");
      logits = step[0].toTensor();
      k = step[1];
      v = step[2];
      valid = step[3];
    }
    return ids;
  }

 private:
  torch::jit::Module module_;
  ModelMetadata metadata_;
  QaMetadata qa_;
  TokenEncoder encoder_;
};

}  // namespace

std::unique_ptr<TrajectoryModel> LoadTorchScriptModel(const std::string& path, int num_threads,
                                                      bool optimize) {
  return std::make_unique<TorchScriptModel>(path, num_threads, optimize);
}

std::unique_ptr<AnswerModel> LoadTorchScriptAnswerModel(const std::string& path) {
  return std::make_unique<TorchScriptAnswerModel>(path);
}

}  // namespace runtime
}  // namespace sng
