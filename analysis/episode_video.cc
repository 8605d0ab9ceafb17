#include "analysis/episode_video.h"

#include <algorithm>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace ems::analysis {

namespace {

constexpr int kCaptionPx = 26;

const char* SourceName(int source) {
  switch (source) {
    case 0:
      return "fast";
    case 1:
      return "slow";
    case 2:
      return "fused";
    default:
      return "hold";
  }
}

cv::Mat ToBgr(const Frame& frame) {
  cv::Mat rgb(frame.height, frame.width, CV_8UC3, const_cast<unsigned char*>(frame.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

}  // namespace

void SourceColourRgb(int source, unsigned char rgb[3]) {
  static const unsigned char kColours[4][3] = {
      {0x2e, 0x9d, 0x44}, {0xf0, 0x8c, 0x00}, {0x7b, 0x3f, 0xd1}, {0x9e, 0x9e, 0x9e}};
  const int index = source >= 0 && source <= 2 ? source : 3;
  std::copy(kColours[index], kColours[index] + 3, rgb);
}

Frame ComposeFrame(const logger::TickRecord& tick, const std::string& caption, const VideoOptions& options) {
  if (tick.views_rgb.empty()) throw std::runtime_error("tick " + std::to_string(tick.tick) + " has no images");
  const int view_w = tick.image_width * options.scale, view_h = tick.image_height * options.scale;
  const int views = static_cast<int>(tick.views_rgb.size());
  const int b = options.border_px;
  // Even sizes: some encoders need them.
  const int width = (views * view_w + 2 * b + 1) / 2 * 2;
  const int height = (view_h + 2 * b + kCaptionPx + 1) / 2 * 2;
  unsigned char colour[3];
  SourceColourRgb(tick.action_source, colour);
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(colour[0], colour[1], colour[2]));
  for (int v = 0; v < views; ++v) {
    cv::Mat view(tick.image_height, tick.image_width, CV_8UC3, const_cast<uint8_t*>(tick.views_rgb[v].data()));
    cv::Mat scaled;
    cv::resize(view, scaled, cv::Size(view_w, view_h), 0, 0, cv::INTER_NEAREST);
    scaled.copyTo(canvas(cv::Rect(b + v * view_w, b, view_w, view_h)));
  }
  const int caption_top = b + view_h;
  cv::rectangle(canvas, cv::Rect(b, caption_top, width - 2 * b, height - caption_top - b), cv::Scalar(255, 255, 255),
                cv::FILLED);
  const std::string text = "tick " + std::to_string(tick.tick) + "  " + SourceName(tick.action_source) + "  gripper " +
                           (tick.action[6] > 0 ? "closed" : "open") + (caption.empty() ? "" : "  " + caption);
  cv::putText(canvas, text, cv::Point(b + 6, caption_top + 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(20, 20, 20),
              1, cv::LINE_AA);
  Frame frame;
  frame.width = width;
  frame.height = height;
  frame.rgb.assign(canvas.data, canvas.data + canvas.total() * 3);
  return frame;
}

VideoResult WriteEpisodeVideo(const logger::EpisodeRecordLog& episode, const std::string& path,
                              const VideoOptions& options, const std::string& png_path, int png_frame) {
  std::vector<const logger::TickRecord*> ticks;
  for (const logger::TickRecord& tick : episode.ticks) {
    if (!tick.views_rgb.empty()) ticks.push_back(&tick);
  }
  if (ticks.empty()) {
    throw std::runtime_error("episode " + std::to_string(episode.episode_id) + " has no executed tick with images");
  }
  if (options.fourcc.size() != 4)
    throw std::runtime_error("fourcc must have 4 characters, got '" + options.fourcc + "'");
  const std::string caption = episode.task + " seed " + std::to_string(episode.seed);
  const Frame first = ComposeFrame(*ticks.front(), caption, options);
  const int fourcc =
      cv::VideoWriter::fourcc(options.fourcc[0], options.fourcc[1], options.fourcc[2], options.fourcc[3]);
  cv::VideoWriter writer(path, cv::CAP_FFMPEG, fourcc, options.fps, cv::Size(first.width, first.height));
  if (!writer.isOpened()) {
    throw std::runtime_error("OpenCV VideoWriter cannot write '" + path + "' with fourcc " + options.fourcc);
  }
  const int png_index =
      png_frame < 0 ? static_cast<int>(ticks.size()) / 2 : std::min(png_frame, static_cast<int>(ticks.size()) - 1);
  VideoResult result{0, first.width, first.height};
  for (size_t i = 0; i < ticks.size(); ++i) {
    const Frame frame = i == 0 ? first : ComposeFrame(*ticks[i], caption, options);
    if (frame.width != first.width || frame.height != first.height) {
      throw std::runtime_error("tick " + std::to_string(ticks[i]->tick) + ": views changed size within the episode");
    }
    writer.write(ToBgr(frame));
    ++result.frames;
  }
  writer.release();
  if (!png_path.empty()) {
    // From the written file, so the PNG shows what the video holds after encoding.
    cv::VideoCapture capture(path, cv::CAP_FFMPEG);
    cv::Mat decoded;
    for (int i = 0; i <= png_index; ++i) {
      if (!capture.read(decoded))
        throw std::runtime_error("cannot read frame " + std::to_string(i) + " back from " + path);
    }
    if (!cv::imwrite(png_path, decoded)) throw std::runtime_error("cannot write " + png_path);
  }
  return result;
}

}  // namespace ems::analysis
