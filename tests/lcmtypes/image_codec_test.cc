// The one image_t codec: raw RGB round-trips exactly, JPEG within its loss, and every
// malformed image is refused with the reason.
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "lcmtypes/image_codec.h"

namespace ems::lcmtypes {
namespace {

std::vector<uint8_t> Gradient(int width, int height) {
  std::vector<uint8_t> rgb(static_cast<size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
      p[0] = static_cast<uint8_t>(8 * x), p[1] = static_cast<uint8_t>(8 * y), p[2] = 128;
    }
  }
  return rgb;
}

std::string Refusal(const image_t& image) {
  try {
    DecodeImage(image);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

TEST(ImageCodec, RawRgbRoundTripsExactly) {
  const std::vector<uint8_t> rgb = Gradient(16, 12);
  const image_t image = EncodeImage(16, 12, rgb, 0, 42);
  EXPECT_EQ(image.pixelformat, image_t::PIXEL_FORMAT_RGB);
  EXPECT_EQ(image.width, 16);
  EXPECT_EQ(image.height, 12);
  EXPECT_EQ(image.row_stride, 48);
  EXPECT_EQ(image.size, 16 * 12 * 3);
  EXPECT_EQ(image.utime, 42);
  EXPECT_EQ(DecodeImage(image), rgb);
}

TEST(ImageCodec, JpegDecodesToItsSizeWithinTheQualitysLoss) {
  const std::vector<uint8_t> rgb = Gradient(32, 32);
  const image_t image = EncodeImage(32, 32, rgb, 95, 0);
  EXPECT_EQ(image.pixelformat, image_t::PIXEL_FORMAT_MJPEG);
  EXPECT_LT(image.size, 32 * 32 * 3);
  const std::vector<uint8_t> decoded = DecodeImage(image);
  ASSERT_EQ(decoded.size(), rgb.size());
  double error = 0;
  for (size_t i = 0; i < rgb.size(); ++i) error += std::abs(int(decoded[i]) - int(rgb[i]));
  EXPECT_LT(error / rgb.size(), 3.0);  // mean absolute error per channel, in levels
}

TEST(ImageCodec, MalformedImagesAreRefusedWithTheReason) {
  image_t raw = EncodeImage(16, 12, Gradient(16, 12), 0, 0);
  raw.data.pop_back();
  EXPECT_EQ(Refusal(raw), "RGB image of 575 bytes for 16 x 12");
  image_t jpeg = EncodeImage(16, 12, Gradient(16, 12), 80, 0);
  jpeg.width = 20;
  EXPECT_EQ(Refusal(jpeg), "JPEG image does not decode to 20 x 12");
  image_t garbage = jpeg;
  garbage.width = 16;
  garbage.data.assign(100, 7);
  EXPECT_EQ(Refusal(garbage), "JPEG image does not decode to 16 x 12");
  image_t unknown = raw;
  unknown.pixelformat = 7;
  EXPECT_EQ(Refusal(unknown), "unknown pixel format 7");
  image_t empty = EncodeImage(16, 12, Gradient(16, 12), 0, 0);
  empty.height = 0;
  EXPECT_EQ(Refusal(empty), "image of size 16 x 0");
  EXPECT_THROW(EncodeImage(16, 12, Gradient(16, 11), 0, 0), std::invalid_argument);
  EXPECT_THROW(EncodeImage(16, 12, Gradient(16, 12), 101, 0), std::invalid_argument);
}

}  // namespace
}  // namespace ems::lcmtypes
