// sng._runtime: the runtime's image preprocessing and TBT token encoder for Python, so tests can
// prove them equal to the model tooling's Python versions.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>

#include "runtime/image_preprocess.h"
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

}  // namespace

PYBIND11_MODULE(_runtime, m) {
  m.doc() = "SNG planner runtime: image preprocessing and TBT token encoding (C++)";
  py::register_exception<std::invalid_argument>(m, "InvalidArgument", PyExc_ValueError);

  m.def(
      "PreprocessImage",
      [](const py::bytes& data, int width, int height, int encoding, int out_width,
         int out_height, const std::array<float, 3>& mean, const std::array<float, 3>& std,
         const std::string& interpolation, const std::string& decode) {
        const std::vector<float> chw =
            PreprocessImage(MakeImage(data, width, height, encoding),
                            MakeSpec(out_width, out_height, mean, std, interpolation, decode));
        py::array_t<float> out({3, out_height, out_width});
        std::copy(chw.begin(), chw.end(), out.mutable_data());
        return out;
      },
      py::arg("data"), py::arg("width"), py::arg("height"), py::arg("encoding"),
      py::arg("out_width"), py::arg("out_height"), py::arg("mean"), py::arg("std"),
      py::arg("interpolation"), py::arg("decode") = "full",
      "Decode (image_t.ENCODING_*), resize, normalise: float32 (3, out_height, out_width).");

  m.def(
      "DecodeAndResize",
      [](const py::bytes& data, int width, int height, int encoding, int out_width,
         int out_height, const std::string& interpolation, const std::string& decode) {
        const std::vector<uint8_t> hwc = DecodeAndResize(
            MakeImage(data, width, height, encoding),
            MakeSpec(out_width, out_height, {0, 0, 0}, {1, 1, 1}, interpolation, decode));
        py::array_t<uint8_t> out({out_height, out_width, 3});
        std::copy(hwc.begin(), hwc.end(), out.mutable_data());
        return out;
      },
      py::arg("data"), py::arg("width"), py::arg("height"), py::arg("encoding"),
      py::arg("out_width"), py::arg("out_height"), py::arg("interpolation"),
      py::arg("decode") = "full",
      "Decode to RGB and resize: uint8 (out_height, out_width, 3).");

  py::class_<TokenEncoder>(m, "TokenEncoder")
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
      .def_property_readonly("max_tokens", &TokenEncoder::max_tokens)
      .def_property_readonly("pre_tokenizer", &TokenEncoder::pre_tokenizer);
}

}  // namespace runtime
}  // namespace sng
