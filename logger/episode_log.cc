#include "logger/episode_log.h"

#include <algorithm>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/camera_frame_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/task_t.hpp"

namespace ems::logger {

namespace {

template <typename Message>
bool Decode(const lcm::LogEvent& event, Message& message) {
  return message.decode(event.data, 0, event.datalen) >= 0;
}

std::vector<uint8_t> ToRgb(const image_t& image) {
  if (image.pixelformat == image_t::PIXEL_FORMAT_RGB) {
    if (static_cast<int>(image.data.size()) != image.width * image.height * 3) {
      throw std::invalid_argument("RGB image of wrong size");
    }
    return image.data;
  }
  if (image.pixelformat == image_t::PIXEL_FORMAT_MJPEG) {
    const cv::Mat bgr = cv::imdecode(image.data, cv::IMREAD_COLOR);
    if (bgr.empty() || bgr.cols != image.width || bgr.rows != image.height) {
      throw std::invalid_argument("JPEG image does not decode");
    }
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    return std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3);
  }
  throw std::invalid_argument("unknown pixel format " + std::to_string(image.pixelformat));
}

struct Partial {
  EpisodeRecordLog record;
  std::map<int, TickRecord> ticks;
  std::map<int, int> parts;  // bit 1 images, 2 state, 4 command
};

}  // namespace

EpisodeLog ReadEpisodes(const std::string& log_path) {
  LcmLogReader reader(log_path);
  EpisodeLog result;
  std::map<int64_t, Partial> episodes;
  auto episode = [&](int64_t id) -> Partial& {
    Partial& partial = episodes[id];
    partial.record.episode_id = id;
    return partial;
  };
  while (const lcm::LogEvent* event = reader.Next()) {
    const std::string& channel = event->channel;
    try {
      if (channel == "TASK") {
        task_t m;
        if (!Decode(*event, m)) throw std::invalid_argument("bad TASK");
        EpisodeRecordLog& r = episode(m.episode_id).record;
        r.suite = m.suite;
        r.task = m.task_name;
        r.instruction = m.instruction;
        r.seed = m.seed;
      } else if (channel == "EPISODE") {
        episode_t m;
        if (!Decode(*event, m)) throw std::invalid_argument("bad EPISODE");
        if (m.event != episode_t::EVENT_END) continue;
        EpisodeRecordLog& r = episode(m.episode_id).record;
        r.ended = true;
        r.success = m.success;
        r.reason = m.reason;
        r.steps = m.steps;
      } else if (channel == "CAMERAS") {
        camera_frame_t m;
        if (!Decode(*event, m)) throw std::invalid_argument("bad CAMERAS");
        Partial& p = episode(m.episode_id);
        if (p.parts[m.tick] & 1) continue;  // re-rendered after a wait
        TickRecord& t = p.ticks[m.tick];
        t.tick = m.tick;
        t.view_names = m.view_names;
        for (const image_t& image : m.images) {
          t.views_rgb.push_back(ToRgb(image));
          t.image_width = image.width;
          t.image_height = image.height;
        }
        p.parts[m.tick] |= 1;
      } else if (channel == "ROBOT_STATE") {
        robot_state_t m;
        if (!Decode(*event, m) || m.num_arms != 1 || m.num_joints != 7) throw std::invalid_argument("bad ROBOT_STATE");
        Partial& p = episode(m.episode_id);
        TickRecord& t = p.ticks[m.tick];
        t.tick = m.tick;
        for (int i = 0; i < 3; ++i) {
          t.ee_position_m[i] = m.ee_position_m[0][i];
          t.ee_axis_angle_rad[i] = m.ee_axis_angle_rad[0][i];
        }
        t.gripper_fingers_m[0] = m.gripper_fingers_m[0][0];
        t.gripper_fingers_m[1] = m.gripper_fingers_m[0][1];
        for (int i = 0; i < 7; ++i) t.joint_position_rad[i] = m.joint_position_rad[i];
        p.parts[m.tick] |= 2;
      } else if (channel == "ARM_COMMAND") {
        arm_command_t m;
        if (!Decode(*event, m) || m.action_dim != 7) throw std::invalid_argument("bad ARM_COMMAND");
        Partial& p = episode(m.episode_id);
        if (p.parts[m.tick] & 4) continue;  // re-sent after a loss: the first one executed
        TickRecord& t = p.ticks[m.tick];
        t.tick = m.tick;
        std::copy(m.action.begin(), m.action.end(), t.action);
        t.action_source = m.source;
        p.parts[m.tick] |= 4;
      } else if (channel == "ACTION_SLOW" || channel == "ACTION_FAST") {
        action_chunk_t m;
        if (!Decode(*event, m)) throw std::invalid_argument("bad action chunk");
        EpisodeRecordLog& r = episode(m.episode_id).record;
        (channel == "ACTION_SLOW" ? r.source_slow : r.source_fast) = m.model;
      }
    } catch (const std::invalid_argument&) {
      ++result.undecodable;
    }
  }
  result.summary = reader.summary();
  for (auto& [id, partial] : episodes) {
    if (id < 0) continue;
    EpisodeRecordLog record = std::move(partial.record);
    const int executed = record.ended ? record.steps : (partial.ticks.empty() ? 0 : partial.ticks.rbegin()->first);
    for (int tick = 0; tick < executed; ++tick) {
      if (partial.parts[tick] == 7) {
        record.ticks.push_back(std::move(partial.ticks[tick]));
      } else {
        record.incomplete_ticks.push_back(tick);
      }
    }
    result.episodes.push_back(std::move(record));
  }
  return result;
}

}  // namespace ems::logger
