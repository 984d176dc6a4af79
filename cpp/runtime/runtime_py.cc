// sng._runtime: the runtime's side of the model inputs for Python, so tests can prove the three
// call sites (training, evaluation, the runtime's Plan()) build the same inputs.
// - PreprocessImage / DecodeAndResize: the image preprocessing on an image_t-like image (declared
//   size and encoding), the feature library's code (sng._features has the same functions).
// - TokenEncoder: the feature library's class (sng._features.TokenEncoder), re-exported.
// - PlanModelInputs: one runtime cycle, Plan() exactly as the node runs it, from LCM-encoded
//   messages through the node's converters, with a model that records what it is given.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>

#include "runtime/converters.h"
#include "runtime/image_preprocess.h"
#include "runtime/model.h"
#include "runtime/planner.h"
#include "runtime/token_encoder.h"

namespace py = pybind11;

namespace sng {
namespace runtime {
namespace {

RawImage MakeImage(const py::bytes& data, int width, int height, int encoding) {
  RawImage im;
  const std::string s = data;
  im.data.assign(s.begin(), s.end());
  im.width = width;
  im.height = height;
  im.encoding = static_cast<ImageEncoding>(encoding);
  return im;
}

ImageSpec MakeSpec(int out_width, int out_height, const std::array<float, 3>& mean,
                   const std::array<float, 3>& std, const std::string& interpolation,
                   const std::string& decode) {
  ImageSpec spec;
  spec.width = out_width;
  spec.height = out_height;
  spec.mean = mean;
  spec.std = std;
  spec.interpolation = ParseInterpolation(interpolation);
  spec.decode = ParseDecode(decode);
  return spec;
}

// Records the inputs of its one Predict call and plans standing still.
class RecordingModel final : public TrajectoryModel {
 public:
  RecordingModel(const std::string& metadata_json, const std::string& token_table_json)
      : metadata_(ParseModelMetadata(metadata_json)),
        encoder_(TokenEncoder::FromJson(token_table_json)) {}
  const ModelMetadata& metadata() const override { return metadata_; }
  const TokenEncoder& encoder() const override { return encoder_; }
  ModelPlan Predict(const ModelInputs& in) override {
    inputs = in;
    called = true;
    return ModelPlan(static_cast<size_t>(metadata_.num_poses), {0.0, 0.0, 0.0});
  }
  ModelInputs inputs;
  bool called = false;

 private:
  ModelMetadata metadata_;
  TokenEncoder encoder_;
};

template <typename T>
T Decode(const py::bytes& data, const char* what) {
  const std::string s = data;
  T msg;
  if (msg.decode(s.data(), 0, static_cast<int>(s.size())) < 0) {
    throw std::invalid_argument(std::string(what) + ": not an encoded message of this type");
  }
  return msg;
}

template <typename T>
py::array_t<T> Array(const std::vector<T>& v, std::vector<py::ssize_t> shape) {
  py::array_t<T> a(shape);
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::dict PlanModelInputs(const py::bytes& route, const py::bytes& ego_state, const py::bytes& image,
                         const std::string& metadata_json, const std::string& token_table_json,
                         const py::object& traffic_lights) {
  RecordingModel model(metadata_json, token_table_json);
  PlannerInputs in;
  const ego_state_t ego_msg = Decode<ego_state_t>(ego_state, "ego_state");
  in.now_utime = ego_msg.utime;
  in.ego_state.value = EgoStateFromLcm(ego_msg);
  in.route.value = RouteFromLcm(Decode<route_t>(route, "route"));
  in.image.value = ImageFromLcm(Decode<image_t>(image, "image"));
  in.objects.value = ObjectList{ego_msg.utime, {}};
  for (int64_t* r : {&in.ego_state.receive_utime, &in.route.receive_utime, &in.image.receive_utime,
                     &in.objects.receive_utime}) {
    *r = in.now_utime;
  }
  if (!traffic_lights.is_none()) {
    in.traffic_lights.value = TrafficLightsFromLcm(
        Decode<traffic_light_list_t>(traffic_lights.cast<py::bytes>(), "traffic_lights"));
    in.traffic_lights.receive_utime = in.now_utime;
  }
  const PlannerOutput out = Plan(in, PlannerParams(), PlannerState(), &model);
  py::dict d;
  d["status"] = static_cast<int>(out.status);
  d["reason"] = out.reason;
  d["text"] = out.sng.text;
  d["called"] = model.called;
  if (model.called) {
    const ModelInputs& mi = model.inputs;
    const auto L = static_cast<py::ssize_t>(mi.tbt_ids.size());
    const auto N = static_cast<py::ssize_t>(mi.path_mask.size());
    d["tbt_ids"] = Array(mi.tbt_ids, {L});
    py::array_t<bool> mask(L);
    for (py::ssize_t i = 0; i < L; ++i) mask.mutable_data()[i] = mi.tbt_mask[i] != 0;
    d["tbt_mask"] = mask;
    d["path"] = Array(mi.path, {N, 2});
    d["path_mask"] = Array(mi.path_mask, {N});
    d["command"] = mi.command;
    d["ego"] = Array(std::vector<float>(mi.ego.begin(), mi.ego.end()), {4});
    const ImageSpec& spec = model.metadata().image;
    d["image"] = Array(mi.image, {3, spec.height, spec.width});
    if (!mi.lights.empty()) d["lights"] = Array(mi.lights, {features::kLightChannels});
  }
  return d;
}

}  // namespace

PYBIND11_MODULE(_runtime, m) {
  m.doc() = "SNG planner runtime: image preprocessing, TBT token encoding, the Plan() inputs";
  py::register_exception<std::invalid_argument>(m, "InvalidArgument", PyExc_ValueError);
  // One binding of the TokenEncoder class (pybind11 registers a C++ type once per process).
  m.attr("TokenEncoder") = py::module_::import("sng._features").attr("TokenEncoder");

  m.def(
      "PreprocessImage",
      [](const py::bytes& data, int width, int height, int encoding, int out_width, int out_height,
         const std::array<float, 3>& mean, const std::array<float, 3>& std,
         const std::string& interpolation, const std::string& decode) {
        const std::vector<float> chw =
            PreprocessImage(MakeImage(data, width, height, encoding),
                            MakeSpec(out_width, out_height, mean, std, interpolation, decode));
        return Array(chw, {3, out_height, out_width});
      },
      py::arg("data"), py::arg("width"), py::arg("height"), py::arg("encoding"),
      py::arg("out_width"), py::arg("out_height"), py::arg("mean"), py::arg("std"),
      py::arg("interpolation"), py::arg("decode") = "full",
      "Decode (image_t.ENCODING_*), resize, normalise: float32 (3, out_height, out_width).");

  m.def(
      "DecodeAndResize",
      [](const py::bytes& data, int width, int height, int encoding, int out_width, int out_height,
         const std::string& interpolation, const std::string& decode) {
        const std::vector<uint8_t> hwc = DecodeAndResize(
            MakeImage(data, width, height, encoding),
            MakeSpec(out_width, out_height, {0, 0, 0}, {1, 1, 1}, interpolation, decode));
        return Array(hwc, {out_height, out_width, 3});
      },
      py::arg("data"), py::arg("width"), py::arg("height"), py::arg("encoding"),
      py::arg("out_width"), py::arg("out_height"), py::arg("interpolation"),
      py::arg("decode") = "full", "Decode to RGB and resize: uint8 (out_height, out_width, 3).");

  m.def("PlanModelInputs", &PlanModelInputs, py::arg("route"), py::arg("ego_state"),
        py::arg("image"), py::arg("metadata_json"), py::arg("token_table_json"),
        py::arg("traffic_lights") = py::none(),
        "One Plan() cycle from encoded route_t, ego_state_t, image_t and optionally "
        "traffic_light_list_t (received with the ego state; an empty object list, default "
        "PlannerParams, no previous state) with a model that records its inputs: dict status, "
        "reason, text, called, and when called tbt_ids int64 (L,), tbt_mask bool (L,), path "
        "float32 (N, 2), path_mask float32 (N,), command, ego float32 (4,), image float32 "
        "(3, H, W), lights float32 (4,) (a model whose metadata reads lights).");
}

}  // namespace runtime
}  // namespace sng
