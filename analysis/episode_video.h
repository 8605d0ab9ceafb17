#pragma once

#include <string>
#include <vector>

#include "logger/episode_log.h"

namespace ems::analysis {

struct VideoOptions {
  int scale = 3;                // each 128x128 view shown at scale x its size
  int border_px = 8;            // coloured frame by producing system
  double fps = 20;              // one frame per control tick (50 ms)
  std::string fourcc = "mp4v";  // OpenCV 4.6 + Debian FFmpeg: mp4v (and avc1) for .mp4, MJPG for .avi
};

// RGB of the frame colour per arm_command_t::SOURCE_* (fast green, slow orange, fused
// purple, hold grey), as the report's timelines.
void SourceColourRgb(int source, unsigned char rgb[3]);

// One video frame, H x W x 3 RGB rows top-down: the tick's views side by side, scaled,
// framed in the producing system's colour, with a caption line (tick, system, gripper).
struct Frame {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
};
Frame ComposeFrame(const logger::TickRecord& tick, const std::string& caption, const VideoOptions& options);

struct VideoResult {
  int frames = 0;
  int width = 0, height = 0;
};
// Writes the episode's executed ticks as a video; optionally one frame (index
// `png_frame`, clamped; -1 the middle one), decoded back from the written file, as a
// PNG. Throws std::runtime_error when the episode has no ticks with images or the
// writer cannot open `path` with the fourcc.
VideoResult WriteEpisodeVideo(const logger::EpisodeRecordLog& episode, const std::string& path,
                              const VideoOptions& options, const std::string& png_path = "", int png_frame = -1);

}  // namespace ems::analysis
