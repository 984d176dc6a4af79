#include "features/image_preprocess.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace sng {
namespace features {
namespace {

RawImage Raw(int w, int h, ImageEncoding enc, std::vector<uint8_t> data) {
  RawImage im;
  im.width = w;
  im.height = h;
  im.encoding = enc;
  im.data = std::move(data);
  return im;
}

ImageSpec Spec(int w, int h) {
  ImageSpec s;
  s.width = w;
  s.height = h;
  s.mean = {0.5f, 0.25f, 0.0f};
  s.std = {0.5f, 0.25f, 1.0f};
  return s;
}

TEST(ImagePreprocessTest, OnePixelRgbAndBgrNormalise) {
  const RawImage rgb = Raw(1, 1, ImageEncoding::kRgb8, {255, 0, 51});
  const RawImage bgr = Raw(1, 1, ImageEncoding::kBgr8, {51, 0, 255});
  for (const RawImage& im : {rgb, bgr}) {
    const std::vector<float> out = PreprocessImage(im, Spec(1, 1));
    ASSERT_EQ(out.size(), 3u);
    EXPECT_FLOAT_EQ(out[0], (1.0f - 0.5f) / 0.5f);
    EXPECT_FLOAT_EQ(out[1], (0.0f - 0.25f) / 0.25f);
    EXPECT_FLOAT_EQ(out[2], 51.0f / 255.0f);
  }
}

TEST(ImagePreprocessTest, ResizesToSpecAndLaysOutChw) {
  // 4x2 image, left half red, right half blue; area resize to 2x1 keeps the halves.
  std::vector<uint8_t> px;
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      const std::vector<uint8_t> c =
          x < 2 ? std::vector<uint8_t>{255, 0, 0} : std::vector<uint8_t>{0, 0, 255};
      px.insert(px.end(), c.begin(), c.end());
    }
  }
  ImageSpec spec = Spec(2, 1);
  spec.mean = {0, 0, 0};
  spec.std = {1, 1, 1};
  const std::vector<float> out = PreprocessImage(Raw(4, 2, ImageEncoding::kRgb8, px), spec);
  EXPECT_EQ(out, (std::vector<float>{1, 0, 0, 0, 0, 1}));  // R plane, G plane, B plane
}

TEST(ImagePreprocessTest, PngRoundTripEqualsRaw) {
  cv::Mat bgr(3, 5, CV_8UC3);
  for (int i = 0; i < 3 * 5 * 3; ++i) bgr.data[i] = static_cast<uint8_t>(i * 17);
  std::vector<uint8_t> png;
  cv::imencode(".png", bgr, png);
  std::vector<uint8_t> raw(bgr.data, bgr.data + 45);
  const ImageSpec spec = Spec(4, 2);
  EXPECT_EQ(PreprocessImage(Raw(5, 3, ImageEncoding::kPng, png), spec),
            PreprocessImage(Raw(5, 3, ImageEncoding::kBgr8, raw), spec));
}

TEST(ImagePreprocessTest, BadImagesNameTheField) {
  std::vector<uint8_t> png;
  cv::imencode(".png", cv::Mat(3, 5, CV_8UC3, cv::Scalar(1, 2, 3)), png);
  const std::vector<std::pair<RawImage, std::string>> cases = {
      {Raw(0, 1, ImageEncoding::kRgb8, {}), "image.width"},
      {Raw(1, -1, ImageEncoding::kRgb8, {}), "image.height"},
      {Raw(2, 2, ImageEncoding::kRgb8, {1, 2, 3}), "image.size"},
      {Raw(1, 1, ImageEncoding::kUnknown, {1, 2, 3}), "image.encoding"},
      {Raw(1, 1, static_cast<ImageEncoding>(9), {1, 2, 3}), "image.encoding"},
      {Raw(1, 1, ImageEncoding::kJpeg, {}), "image.size"},
      {Raw(1, 1, ImageEncoding::kJpeg, {1, 2, 3, 4}), "image.data"},
      {Raw(6, 3, ImageEncoding::kPng, png), "image.width/height"},
  };
  for (const auto& [im, field] : cases) {
    try {
      PreprocessImage(im, Spec(2, 2));
      FAIL() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ParseInterpolation("cubic"), std::invalid_argument);
  EXPECT_THROW(ParseDecode("fast"), std::invalid_argument);
}

TEST(ImagePreprocessTest, ReducedDecodeFactorTable) {
  struct Case {
    int w, h, out_w, out_h, k;
  };
  for (const Case& c : std::vector<Case>{{512, 256, 128, 64, 4},
                                         {640, 360, 128, 64, 4},
                                         {513, 257, 32, 32, 8},
                                         {4096, 4096, 1, 1, 8},  // never beyond 1/8
                                         {160, 90, 64, 32, 2},
                                         {128, 64, 128, 64, 1},  // same size
                                         {127, 64, 128, 64, 1},  // upscale
                                         {1, 1, 1, 1, 8}}) {     // ceil keeps 1 px
    EXPECT_EQ(ReducedDecodeFactor(c.w, c.h, c.out_w, c.out_h), c.k) << c.w << "x" << c.h;
  }
}

TEST(ImagePreprocessTest, ReducedJpegDecodeIsScaledAndChecked) {
  cv::Mat bgr(256, 512, CV_8UC3);
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(x / 2), static_cast<uint8_t>(y),
                                          static_cast<uint8_t>((x + y) / 3));
    }
  }
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", bgr, jpeg);
  ImageSpec spec = Spec(128, 64);
  spec.decode = Decode::kReduced;
  // At 1/4 the decode is already 128x64: equal to decoding at 1/4 and swapping channels.
  const cv::Mat quarter = cv::imdecode(jpeg, cv::IMREAD_REDUCED_COLOR_4);
  ASSERT_EQ(quarter.cols, 128);
  cv::Mat rgb;
  cv::cvtColor(quarter, rgb, cv::COLOR_BGR2RGB);
  EXPECT_EQ(DecodeAndResize(Raw(512, 256, ImageEncoding::kJpeg, jpeg), spec),
            std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3));
  // A declared size the file does not have is still caught at the reduced scale.
  try {
    DecodeAndResize(Raw(520, 256, ImageEncoding::kJpeg, jpeg), spec);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1/4 scale"), std::string::npos) << e.what();
  }
}

TEST(ImagePreprocessTest, HeaderSizesOfJpegAndPng) {
  cv::Mat bgr(37, 101, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<uint8_t> jpeg, png;
  cv::imencode(".jpg", bgr, jpeg);
  cv::imencode(".png", bgr, png);
  EXPECT_EQ(JpegSize(jpeg.data(), jpeg.size()), std::make_pair(101, 37));
  EXPECT_EQ(PngSize(png.data(), png.size()), std::make_pair(101, 37));
  EXPECT_EQ(JpegSize(png.data(), png.size()), std::nullopt);
  EXPECT_EQ(PngSize(jpeg.data(), jpeg.size()), std::nullopt);
  // cut short: no header to read
  EXPECT_EQ(JpegSize(jpeg.data(), 3), std::nullopt);
  EXPECT_EQ(PngSize(png.data(), 20), std::nullopt);
  const RawImage j = EncodedImage(jpeg), p = EncodedImage(png);
  EXPECT_EQ(j.encoding, ImageEncoding::kJpeg);
  EXPECT_EQ(p.encoding, ImageEncoding::kPng);
  EXPECT_EQ(j.width, 101);
  EXPECT_EQ(p.height, 37);
  for (const std::vector<uint8_t>& bad :
       {std::vector<uint8_t>{}, std::vector<uint8_t>{1, 2, 3}, std::vector<uint8_t>{0xFF, 0xD8}}) {
    try {
      EncodedImage(bad);
      ADD_FAILURE();
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("image: ", 0), 0u) << e.what();
    }
  }
}

TEST(ImagePreprocessTest, TwoStagesComposeToThePreprocessing) {
  cv::Mat bgr(90, 160, CV_8UC3);
  for (int i = 0; i < 90 * 160 * 3; ++i) bgr.data[i] = static_cast<uint8_t>((i * 7919) % 251);
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", bgr, jpeg);
  for (Decode decode : {Decode::kFull, Decode::kReduced}) {
    for (Interpolation interp : {Interpolation::kArea, Interpolation::kLinear}) {
      ImageSpec spec = Spec(64, 32);
      spec.decode = decode;
      spec.interpolation = interp;
      const RawImage im = EncodedImage(jpeg);
      const RgbImage decoded = DecodeRgb(im, spec);
      EXPECT_EQ(decoded.width, decode == Decode::kReduced ? 80 : 160);
      const RgbImage resized = ResizeRgb(decoded, spec);
      EXPECT_EQ(resized.data, DecodeAndResize(im, spec));  // swap before or after the resize
      EXPECT_EQ(Normalize(resized, spec), PreprocessImage(im, spec));
    }
  }
}

TEST(ImagePreprocessTest, NormalizeAndResizeCheckSizes) {
  const ImageSpec spec = Spec(4, 2);
  EXPECT_THROW(Normalize(RgbImage{4, 3, std::vector<uint8_t>(36)}, spec), std::invalid_argument);
  EXPECT_THROW(Normalize(RgbImage{4, 2, std::vector<uint8_t>(23)}, spec), std::invalid_argument);
  EXPECT_THROW(ResizeRgb(RgbImage{0, 2, {}}, spec), std::invalid_argument);
  EXPECT_THROW(ResizeRgb(RgbImage{4, 2, std::vector<uint8_t>(5)}, spec), std::invalid_argument);
  ImageSpec bad = spec;
  bad.std = {1, 0, 1};
  EXPECT_THROW(Normalize(RgbImage{4, 2, std::vector<uint8_t>(24)}, bad), std::invalid_argument);
  // 1 x 1 and same-size inputs are copies
  const RgbImage one{1, 1, {9, 8, 7}};
  EXPECT_EQ(ResizeRgb(one, Spec(1, 1)).data, one.data);
}

}  // namespace
}  // namespace features
}  // namespace sng
