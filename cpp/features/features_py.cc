// sng._features: the feature library for Python (facade python/sng/features.py). Argument names
// are those of the C++ API; bad input raises ValueError naming the field.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "features/feature_builder.h"
#include "features/feature_config.h"
#include "features/image_preprocess.h"
#include "features/light_features.h"
#include "features/plan_smoothing.h"
#include "features/token_encoder.h"
#include "runtime/json.h"

namespace py = pybind11;

namespace sng {
namespace features {
namespace {

std::vector<uint8_t> BytesOf(const py::object& data, const char* what) {
  if (!(py::isinstance<py::bytes>(data) || py::isinstance<py::bytearray>(data) ||
        py::isinstance<py::memoryview>(data))) {
    throw std::invalid_argument(std::string(what) + ": expected encoded image bytes, got " +
                                std::string(py::str(py::type::of(data).attr("__name__"))));
  }
  const std::string s = py::bytes(data);
  return std::vector<uint8_t>(s.begin(), s.end());
}

// (H, W, 3) uint8 RGB array -> RgbImage (a copy).
RgbImage RgbOf(const py::object& obj, const char* what) {
  if (!py::isinstance<py::array>(obj)) {
    throw std::invalid_argument(std::string(what) + ": expected a (H, W, 3) uint8 RGB array");
  }
  const py::array a = py::reinterpret_borrow<py::array>(obj);
  if (a.ndim() != 3 || a.shape(2) != 3 || !a.dtype().is(py::dtype::of<uint8_t>())) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) {
      shape += (i ? ", " : "") + std::to_string(a.shape(i));
    }
    throw std::invalid_argument(std::string(what) + ": expected (H, W, 3) uint8 RGB, got " + shape +
                                ") " + std::string(py::str(a.dtype())));
  }
  const auto c = py::array_t<uint8_t, py::array::c_style>::ensure(a);
  RgbImage rgb;
  rgb.height = static_cast<int>(a.shape(0));
  rgb.width = static_cast<int>(a.shape(1));
  rgb.data.assign(c.data(), c.data() + c.size());
  return rgb;
}

py::array_t<uint8_t> RgbArray(const RgbImage& rgb) {
  py::array_t<uint8_t> out({rgb.height, rgb.width, 3});
  std::copy(rgb.data.begin(), rgb.data.end(), out.mutable_data());
  return out;
}

template <typename T>
py::array_t<T> Array(const std::vector<T>& v, std::vector<py::ssize_t> shape) {
  py::array_t<T> a(shape);
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// bytes -> the encoded file; (H, W, 3) uint8 array -> raw RGB pixels.
RawImage RawOf(const py::object& image) {
  if (py::isinstance<py::array>(image)) {
    RgbImage rgb = RgbOf(image, "image");
    RawImage raw;
    raw.width = rgb.width;
    raw.height = rgb.height;
    raw.encoding = ImageEncoding::kRgb8;
    raw.data = std::move(rgb.data);
    return raw;
  }
  return EncodedImage(BytesOf(image, "image"));
}

Pose2 PoseOf(const py::object& obj) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1 || a.shape(0) != 3) {
    throw std::invalid_argument("ego_pose: expected a (3,) array [x, y, yaw]");
  }
  return Pose2{a.data()[0], a.data()[1], a.data()[2]};
}

EgoMotion MotionOf(const py::object& obj) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1 || a.shape(0) != 4) {
    throw std::invalid_argument("ego_motion: expected a (4,) array [vx, vy, ax, ay]");
  }
  return EgoMotion{a.data()[0], a.data()[1], a.data()[2], a.data()[3]};
}

std::string ShapeOf(const py::array& a) {
  std::string shape = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape(i));
  return shape + (a.ndim() == 1 ? ",)" : ")");
}

// (n, 3) array [x, y, color code] -> the light list; the code must be 0..3 (LightColor).
std::vector<LightObservation> LightsOf(const py::object& obj) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) {
    throw std::invalid_argument(
        "lights: expected an (n, 3) float array [x, y, color code 0..3], got " +
        std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  if (a.ndim() != 2 || a.shape(1) != 3) {
    throw std::invalid_argument(
        "lights: expected an (n, 3) float array [x, y, color code 0..3], got shape " + ShapeOf(a));
  }
  std::vector<LightObservation> lights(static_cast<size_t>(a.shape(0)));
  const double* d = a.data();
  for (size_t i = 0; i < lights.size(); ++i) {
    const double code = d[3 * i + 2];
    if (!(code == 0.0 || code == 1.0 || code == 2.0 || code == 3.0)) {
      throw std::invalid_argument("lights[" + std::to_string(i) + ", 2]: color code " +
                                  py::str(py::float_(code)).cast<std::string>() +
                                  " is not one of 0 (unknown), 1 (red), 2 (yellow), 3 (green)");
    }
    lights[i] = LightObservation{d[3 * i], d[3 * i + 1], static_cast<LightColor>(code)};
  }
  return lights;
}

py::array_t<float> LightArray(const std::array<float, kLightChannels>& c) {
  return Array(std::vector<float>(c.begin(), c.end()), {kLightChannels});
}

py::dict FeaturesDict(const ModelFeatures& f, const FeatureConfig& config) {
  const ModelInputs& in = f.inputs;
  const auto L = static_cast<py::ssize_t>(in.tbt_ids.size());
  py::dict d;
  d["tbt_ids"] = Array(in.tbt_ids, {L});
  py::array_t<bool> mask(L);
  for (py::ssize_t i = 0; i < L; ++i) mask.mutable_data()[i] = in.tbt_mask[i] != 0;
  d["tbt_mask"] = mask;
  const auto N = static_cast<py::ssize_t>(in.path_mask.size());
  d["path"] = Array(in.path, {N, 2});
  d["path_mask"] = Array(in.path_mask, {N});
  d["command"] = in.command;
  d["ego"] = Array(std::vector<float>(in.ego.begin(), in.ego.end()), {4});
  if (!in.lights.empty()) d["lights"] = Array(in.lights, {kLightChannels});
  if (!in.image.empty()) {
    d["image"] = Array(in.image, {3, config.image.height, config.image.width});
  }
  d["text"] = f.sng.text;
  d["sng"] = py::cast(f.sng);
  return d;
}

// What the Python FeatureBuilder owns: the builder and its encoder.
class PyFeatureBuilder {
 public:
  PyFeatureBuilder(const std::string& metadata_json, const std::string& token_table_json,
                   bool path_noise)
      : builder_(WithNoise(ParseFeatureConfig(metadata_json), path_noise),
                 std::make_shared<const TokenEncoder>(TokenEncoder::FromJson(token_table_json))) {}

  py::dict Build(const Route& route, const py::object& ego_pose, const py::object& ego_motion,
                 const py::object& s_hint, const py::object& image, uint64_t noise_seed,
                 const std::string& counterfactual, const py::object& lights) const {
    const Counterfactual cf = ParseCounterfactual(counterfactual);
    const Pose2 pose = PoseOf(ego_pose);
    const EgoMotion motion = MotionOf(ego_motion);
    const std::optional<double> hint =
        s_hint.is_none() ? std::nullopt : std::optional<double>(s_hint.cast<double>());
    std::optional<RawImage> raw;
    if (!image.is_none()) raw = RawOf(image);
    std::optional<std::vector<LightObservation>> obs;
    if (!lights.is_none()) obs = LightsOf(lights);
    ModelFeatures f;
    std::array<float, kLightChannels> light_channels{};
    {
      py::gil_scoped_release release;
      f = builder_.Build(route, pose, motion, hint, raw ? &*raw : nullptr, noise_seed, cf,
                         obs ? &*obs : nullptr);
      // a model that does not read lights: the channels all the same (training computes them)
      if (obs && !builder_.config().lights) {
        light_channels = builder_.Lights(route, f.sng.localization.s, &*obs);
      }
    }
    py::dict d = FeaturesDict(f, builder_.config());
    if (obs && !builder_.config().lights) d["lights"] = LightArray(light_channels);
    return d;
  }

  const FeatureBuilder& builder() const { return builder_; }

 private:
  static FeatureConfig WithNoise(FeatureConfig config, bool path_noise) {
    config.sng.noise.enabled = path_noise;
    return config;
  }
  FeatureBuilder builder_;
};

ImageSpec SpecFromJson(const std::string& json_text) {
  return ParseImageSpec(runtime::Json::Parse(json_text), "image_preprocessing");
}

}  // namespace

PYBIND11_MODULE(_features, m) {
  m.doc() = "SNG planner feature builder (C++): model inputs, image preprocessing, TBT ids";
  py::register_exception<std::invalid_argument>(m, "InvalidArgument", PyExc_ValueError);
  // Route, Sng, Tbt ... are the SNG core's types, registered by its module.
  py::module_::import("sng._sng_core");

  py::class_<ImageSpec>(m, "ImageSpec", "The image_preprocessing block of metadata.json.")
      .def_static("FromJson", &SpecFromJson, py::arg("json_text"),
                  "Parses an image_preprocessing block (JSON text); ValueError naming the field.")
      .def_readonly("width", &ImageSpec::width)
      .def_readonly("height", &ImageSpec::height)
      .def_readonly("mean", &ImageSpec::mean)
      .def_readonly("std", &ImageSpec::std)
      .def_property_readonly("interpolation",
                             [](const ImageSpec& s) { return InterpolationName(s.interpolation); })
      .def_property_readonly("decode", [](const ImageSpec& s) { return DecodeName(s.decode); })
      .def("__repr__", [](const ImageSpec& s) {
        return "ImageSpec(width=" + std::to_string(s.width) +
               ", height=" + std::to_string(s.height) + ", interpolation='" +
               InterpolationName(s.interpolation) + "', decode='" + DecodeName(s.decode) + "')";
      });

  py::class_<TokenEncoder>(m, "TokenEncoder", "TBT text -> token ids with a token_table.json.")
      .def_static("FromJson", &TokenEncoder::FromJson, py::arg("json_text"))
      .def(
          "Encode",
          [](const TokenEncoder& enc, const std::string& text) {
            const EncodedTbt e = enc.Encode(text);
            py::array_t<int64_t> ids(static_cast<py::ssize_t>(e.ids.size()));
            py::array_t<bool> mask(static_cast<py::ssize_t>(e.mask.size()));
            std::copy(e.ids.begin(), e.ids.end(), ids.mutable_data());
            for (size_t i = 0; i < e.mask.size(); ++i) mask.mutable_data()[i] = e.mask[i] != 0;
            return py::make_tuple(ids, mask);
          },
          py::arg("text"), "(ids int64[L], mask bool[L])")
      .def("PreTokenize", &TokenEncoder::PreTokenize, py::arg("text"))
      .def("EncodeText", &TokenEncoder::EncodeText, py::arg("text"), py::arg("max_ids"))
      .def("Decode", &TokenEncoder::Decode, py::arg("ids"))
      .def("decodable",
           [](const TokenEncoder& enc) {
             std::string why;
             const bool ok = enc.decodable(&why);
             return py::make_tuple(ok, why);
           })
      .def_property_readonly("max_tokens", &TokenEncoder::max_tokens)
      .def_property_readonly("pre_tokenizer", &TokenEncoder::pre_tokenizer)
      .def_static("KnownRules", &TokenEncoder::KnownRules)
      .def_static("TextRule", &TokenEncoder::TextRule)
      .def_static("Detokenize", &TokenEncoder::Detokenize, py::arg("tokens"));

  m.def("MirrorTbt", &MirrorTbt, py::arg("tbt"),
        "turn left <-> right, keep left <-> right, left <-> right turn lane; the rest kept.");
  m.def(
      "ApplyCounterfactual",
      [](const std::string& counterfactual, const Sng& sng) {
        Sng out = sng;
        ApplyCounterfactual(ParseCounterfactual(counterfactual), &out);
        return out;
      },
      py::arg("counterfactual"), py::arg("sng"), "A copy of sng with the counterfactual applied.");
  py::tuple names(5);
  for (int i = 0; i < 5; ++i) names[i] = CounterfactualName(static_cast<Counterfactual>(i));
  m.attr("COUNTERFACTUALS") = names;

  m.def("ReducedDecodeFactor", &ReducedDecodeFactor, py::arg("width"), py::arg("height"),
        py::arg("out_width"), py::arg("out_height"));
  m.def(
      "JpegSize",
      [](const py::object& data) -> std::optional<std::pair<int, int>> {
        const std::vector<uint8_t> b = BytesOf(data, "data");
        return JpegSize(b.data(), b.size());
      },
      py::arg("data"), "(width, height) from a JPEG's start-of-frame header, or None.");
  m.def(
      "DecodeRgb",
      [](const py::object& data, const ImageSpec& spec) {
        const RawImage raw = EncodedImage(BytesOf(data, "image"));
        RgbImage rgb;
        {
          py::gil_scoped_release release;
          rgb = DecodeRgb(raw, spec);
        }
        return RgbArray(rgb);
      },
      py::arg("data"), py::arg("spec"),
      "JPEG/PNG bytes -> uint8 (h, w, 3) RGB at the decode scale (1/k for a reduced JPEG).");
  m.def(
      "DecodeResize",
      [](const py::object& data, const ImageSpec& spec) {
        const RawImage raw = EncodedImage(BytesOf(data, "image"));
        std::vector<uint8_t> hwc;
        {
          py::gil_scoped_release release;
          hwc = DecodeAndResize(raw, spec);
        }
        return Array(hwc, {spec.height, spec.width, 3});
      },
      py::arg("data"), py::arg("spec"),
      "JPEG/PNG bytes -> uint8 (height, width, 3) RGB at the model resolution.");
  m.def(
      "ResizeRgb",
      [](const py::object& rgb, const ImageSpec& spec) {
        return RgbArray(ResizeRgb(RgbOf(rgb, "image"), spec));
      },
      py::arg("rgb"), py::arg("spec"), "uint8 (h, w, 3) RGB -> uint8 (height, width, 3).");
  m.def(
      "Normalize",
      [](const py::object& rgb, const ImageSpec& spec) {
        return Array(Normalize(RgbOf(rgb, "image"), spec), {3, spec.height, spec.width});
      },
      py::arg("rgb"), py::arg("spec"),
      "uint8 (height, width, 3) RGB at the model resolution -> float32 (3, height, width).");

  const PlanSmoothingParams smoothing_defaults;
  m.def(
      "SmoothPlan",
      [](const py::array_t<double, py::array::c_style | py::array::forcecast>& plan,
         const std::vector<double>& times, double vx, double vy, int degree, double max_deviation_m,
         double max_relative_deviation, double min_heading_speed_mps) {
        if (plan.ndim() != 2 || plan.shape(1) != 3) {
          throw std::invalid_argument("plan smoothing: plan: expected an (n, 3) array, got " +
                                      std::to_string(plan.ndim()) + " dimensions");
        }
        std::vector<std::array<double, 3>> poses(static_cast<size_t>(plan.shape(0)));
        const auto r = plan.unchecked<2>();
        for (py::ssize_t k = 0; k < plan.shape(0); ++k) {
          for (py::ssize_t j = 0; j < 3; ++j)
            poses[static_cast<size_t>(k)][static_cast<size_t>(j)] = r(k, j);
        }
        PlanSmoothingParams p;
        p.degree = degree;
        p.max_deviation_m = max_deviation_m;
        p.max_relative_deviation = max_relative_deviation;
        p.min_heading_speed_mps = min_heading_speed_mps;
        const PlanSmoothing out = SmoothPlan(poses, times, vx, vy, p);
        py::array_t<double> arr({static_cast<py::ssize_t>(out.poses.size()), py::ssize_t{3}});
        auto w = arr.mutable_unchecked<2>();
        for (size_t k = 0; k < out.poses.size(); ++k) {
          for (size_t j = 0; j < 3; ++j)
            w(static_cast<py::ssize_t>(k), static_cast<py::ssize_t>(j)) = out.poses[k][j];
        }
        py::dict d;
        d["poses"] = arr;
        d["smoothed"] = out.smoothed;
        d["max_deviation_m"] = out.max_deviation_m;
        d["why_not"] = out.why_not;
        return d;
      },
      py::arg("plan"), py::arg("times"), py::arg("vx"), py::arg("vy"),
      py::arg("degree") = smoothing_defaults.degree,
      py::arg("max_deviation_m") = smoothing_defaults.max_deviation_m,
      py::arg("max_relative_deviation") = smoothing_defaults.max_relative_deviation,
      py::arg("min_heading_speed_mps") = smoothing_defaults.min_heading_speed_mps,
      "The model's plan (n, 3) at times (n,) smoothed from the ego's velocity (vx, vy) in its "
      "frame (features/plan_smoothing.h): {poses (n, 3), smoothed, max_deviation_m, why_not}.");

  m.attr("kLightChannels") = kLightChannels;
  const LightFeatureParams light_defaults;
  m.def(
      "LightChannels",
      [](const Route& route, double s_ego, const py::object& lights, double range_m,
         double lateral_m, double nose_offset_m) {
        LightFeatureParams p;
        p.range_m = range_m;
        p.lateral_m = lateral_m;
        p.nose_offset_m = nose_offset_m;
        const std::vector<LightObservation> obs = LightsOf(lights);
        return LightArray(LightChannels(route, s_ego, obs, p));
      },
      py::arg("route"), py::arg("s_ego"), py::arg("lights"),
      py::arg("range_m") = light_defaults.range_m, py::arg("lateral_m") = light_defaults.lateral_m,
      py::arg("nose_offset_m") = light_defaults.nose_offset_m,
      "float32 (4,) [red, yellow, green, ahead_m / range_m] of the nearest red, yellow or green "
      "light whose stop-line centre lies on the route within lateral_m, 0 < ahead_m <= range_m "
      "past the nose (s_ego + nose_offset_m; s_ego the rear axle's arc length); none: "
      "[0, 0, 0, 1]. lights: (n, 3) [x, y, color code 0 unknown / 1 red / 2 yellow / 3 green].");

  py::class_<PyFeatureBuilder>(m, "FeatureBuilder",
                               "The model inputs from a model's metadata.json and token table.")
      .def(py::init<const std::string&, const std::string&, bool>(), py::arg("metadata_json"),
           py::arg("token_table_json"), py::arg("path_noise") = false)
      .def("Build", &PyFeatureBuilder::Build, py::arg("route"), py::arg("ego_pose"),
           py::arg("ego_motion"), py::arg("s_hint") = py::none(), py::arg("image") = py::none(),
           py::arg("noise_seed") = 0, py::arg("counterfactual") = "none",
           py::arg("lights") = py::none(),
           "dict: tbt_ids int64 (L,), tbt_mask bool (L,), path float32 (N, 2), path_mask "
           "float32 (N,), command int, ego float32 (4,), image float32 (3, H, W) (when an image "
           "is given: JPEG/PNG bytes or a (H, W, 3) uint8 RGB array), lights float32 (4,) (when "
           "lights are given or the model reads them; None: [0, 0, 0, 1]), text str, sng "
           "core.Sng. counterfactual: none | mirror | mirror_path | mirror_text | swap_command. "
           "lights: None or (n, 3) [x, y, color code 0..3] (LightChannels).")
      .def_property_readonly(
          "num_points",
          [](const PyFeatureBuilder& b) { return b.builder().config().sng.num_points; })
      .def_property_readonly(
          "spacing_m", [](const PyFeatureBuilder& b) { return b.builder().config().sng.spacing_m; })
      .def_property_readonly(
          "path_noise",
          [](const PyFeatureBuilder& b) { return b.builder().config().sng.noise.enabled; })
      .def_property_readonly("reads_lights",
                             [](const PyFeatureBuilder& b) { return b.builder().config().lights; })
      .def_property_readonly("light_params",
                             [](const PyFeatureBuilder& b) {
                               const LightFeatureParams& p = b.builder().config().light_params;
                               py::dict d;
                               d["range_m"] = p.range_m;
                               d["lateral_m"] = p.lateral_m;
                               d["nose_offset_m"] = p.nose_offset_m;
                               return d;
                             })
      .def_property_readonly("image_spec",
                             [](const PyFeatureBuilder& b) { return b.builder().config().image; })
      .def_property_readonly(
          "max_tokens",
          [](const PyFeatureBuilder& b) { return b.builder().encoder().max_tokens(); })
      .def_static(
          "TbtSpeedMps",
          [](const py::object& ego_motion) {
            return FeatureBuilder::TbtSpeedMps(MotionOf(ego_motion));
          },
          py::arg("ego_motion"));
}

}  // namespace features
}  // namespace sng
