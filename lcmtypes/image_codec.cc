#include "lcmtypes/image_codec.h"

#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ems::lcmtypes {

image_t EncodeImage(int width, int height, std::vector<uint8_t> rgb, int jpeg_quality, int64_t utime) {
  if (width <= 0 || height <= 0 || rgb.size() != static_cast<size_t>(width) * height * 3) {
    throw std::invalid_argument("EncodeImage: " + std::to_string(rgb.size()) + " bytes do not fill " +
                                std::to_string(width) + " x " + std::to_string(height) + " RGB");
  }
  if (jpeg_quality < 0 || jpeg_quality > 100) throw std::invalid_argument("EncodeImage: JPEG quality must be 0..100");
  image_t image{};
  image.utime = utime;
  image.width = width;
  image.height = height;
  if (jpeg_quality > 0) {
    // OpenCV encodes BGR.
    const cv::Mat view(height, width, CV_8UC3, rgb.data());
    cv::Mat bgr;
    cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
    std::vector<uint8_t> encoded;
    cv::imencode(".jpg", bgr, encoded, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality});
    image.pixelformat = image_t::PIXEL_FORMAT_MJPEG;
    image.row_stride = 0;
    image.data = std::move(encoded);
  } else {
    image.pixelformat = image_t::PIXEL_FORMAT_RGB;
    image.row_stride = width * 3;
    image.data = std::move(rgb);
  }
  image.size = static_cast<int32_t>(image.data.size());
  image.nmetadata = 0;
  return image;
}

std::vector<uint8_t> DecodeImage(const image_t& image) {
  const std::string size = std::to_string(image.width) + " x " + std::to_string(image.height);
  if (image.width <= 0 || image.height <= 0) throw std::invalid_argument("image of size " + size);
  if (image.pixelformat == image_t::PIXEL_FORMAT_RGB) {
    if (image.data.size() != static_cast<size_t>(image.width) * image.height * 3) {
      throw std::invalid_argument("RGB image of " + std::to_string(image.data.size()) + " bytes for " + size);
    }
    return image.data;
  }
  if (image.pixelformat == image_t::PIXEL_FORMAT_MJPEG) {
    const cv::Mat bgr = cv::imdecode(image.data, cv::IMREAD_COLOR);
    if (bgr.empty() || bgr.cols != image.width || bgr.rows != image.height) {
      throw std::invalid_argument("JPEG image does not decode to " + size);
    }
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    return std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3);
  }
  throw std::invalid_argument("unknown pixel format " + std::to_string(image.pixelformat));
}

}  // namespace ems::lcmtypes
