#include "tests/analysis/synthetic_run.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "analysis/run_results.h"
#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/boundary_t.hpp"
#include "ems/camera_frame_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "lcmtypes/channels.h"

namespace ems::analysis_test {

namespace {

struct Event {
  int64_t log_us;
  std::string channel;
  std::vector<uint8_t> data;
};

template <typename Message>
Event Encode(int64_t log_us, const std::string& channel, const Message& message) {
  Event event{log_us, channel, std::vector<uint8_t>(message.getEncodedSize())};
  message.encode(event.data.data(), 0, static_cast<int>(event.data.size()));
  return event;
}

struct Decision {
  int8_t system;   // 0 fast, 1 slow
  int executable;  // actions executed from it
  int64_t latency_us;
  bool fused_first;                // the first executed action is fused
  int64_t answered_after_us = -1;  // >= 0: no chunk in time, HOLD this long after the boundary
};

struct EpisodeSpec {
  int64_t id;
  std::string suite, task;
  int64_t seed;
  bool success;
  std::string reason;
  std::vector<Decision> decisions;
  int gripper_closed_from, gripper_closed_to;  // ticks [from, to) closed
};

robot_state_t State(int64_t episode_id, int tick, bool closed) {
  robot_state_t m{};
  m.utime = tick * 50000;
  m.episode_id = episode_id;
  m.tick = tick;
  m.num_arms = 1;
  m.ee_position_m = {{0.1 + 0.01 * tick, 0.0, 1.0}};
  m.ee_quaternion_wxyz = {{0, 1, 0, 0}};
  m.ee_axis_angle_rad = {{3.14159, 0, 0}};
  m.ee_linear_velocity_m_s = {{0, 0, 0}};
  m.ee_angular_velocity_rad_s = {{0, 0, 0}};
  m.gripper_fingers_m = {{closed ? 0.01 : 0.04, closed ? 0.01 : 0.04}};
  m.gripper_closed = {static_cast<int8_t>(closed)};
  m.num_joints = 7;
  m.joint_position_rad = {0, -0.3, 0, -2.2, 0, 2.0, 0.8};
  m.joint_velocity_rad_s = std::vector<double>(7, 0.0);
  return m;
}

camera_frame_t Cameras(int64_t episode_id, int tick) {
  camera_frame_t m{};
  m.utime = tick * 50000;
  m.episode_id = episode_id;
  m.tick = tick;
  m.num_views = 2;
  m.view_names = {"agentview", "eye_in_hand"};
  for (int v = 0; v < 2; ++v) {
    image_t image{};
    image.utime = m.utime;
    image.width = image.height = 8;
    image.row_stride = 24;
    image.pixelformat = image_t::PIXEL_FORMAT_RGB;
    image.size = 8 * 8 * 3;
    image.data.resize(image.size);
    for (int i = 0; i < image.size; ++i) image.data[i] = static_cast<uint8_t>((tick * 20 + v * 100 + i) % 256);
    image.nmetadata = 0;
    m.images.push_back(image);
  }
  m.render_ms = 1.0f;
  return m;
}

// One episode's events as the rig would publish them, in the logger's receive times.
class EpisodeEvents {
 public:
  EpisodeEvents(const EpisodeSpec& spec, std::vector<Event>& events) : spec_(spec), events_(events) {}

  // TASK and EPISODE start at start_us; the first boundary 10 ms later.
  void Start(int64_t start_us) {
    task_t task{};
    task.utime = start_us;
    task.episode_id = spec_.id;
    task.suite = spec_.suite;
    task.task_name = spec_.task;
    task.instruction = "do " + spec_.task;
    task.seed = spec_.seed;
    task.max_steps = 220;
    events_.push_back(Encode(start_us, channels::kTask, task));
    start_ = episode_t{};
    start_.utime = 0;
    start_.episode_id = spec_.id;
    start_.event = episode_t::EVENT_START;
    start_.suite = spec_.suite;
    start_.task_name = spec_.task;
    start_.seed = spec_.seed;
    start_.reason = "running";
    events_.push_back(Encode(start_us + 1000, channels::kEpisode, start_));
    t_ = start_us + 10000;
  }

  // A boundary, the switcher's answer, the chunks and the commands of one decision.
  void Add(const Decision& d) {
    ++decision_id_;
    StateAndImages(tick_, t_);
    boundary_t boundary = Boundary();
    events_.push_back(Encode(t_, channels::kBoundary, boundary));
    const bool fast_fusion_step = d.system == 1 && previous_ == 0;
    events_.push_back(Encode(t_ + 100, channels::kSwitchDecision, SwitchDecision(d.system, fast_fusion_step)));
    if (d.answered_after_us >= 0) {
      // No chunk in time: the boundary is re-requested and the tick is held.
      for (int request = 2; request <= 11; ++request) {
        boundary.request_count = request;
        events_.push_back(Encode(t_ + request * 90000, channels::kBoundary, boundary));
      }
      Command(tick_, t_ + d.answered_after_us, 3);
      t_ += d.answered_after_us + 10000;
      ++tick_;
      StateAndImages(tick_, t_);
    }
    if (fast_fusion_step) Chunk(t_ + 150, 0, 1, 2000);  // the fast extra step
    Chunk(t_ + 200 + d.latency_us - 700, d.system, d.executable, d.latency_us);
    // The first command leaves latency + 0.5 ms after the boundary (the runner's wait).
    int64_t command_us = d.answered_after_us >= 0 ? t_ + 300 : t_ + d.latency_us + 500;
    for (int k = 0; k < d.executable; ++k) {
      if (k > 0) {
        command_us += 10000;
        StateAndImages(tick_, command_us);
      }
      Command(tick_, command_us, k == 0 && d.fused_first ? 2 : d.system);
      ++tick_;
    }
    previous_ = d.system;
    t_ = command_us + 10000;
  }

  // The terminal state and EPISODE end.
  void End() {
    StateAndImages(tick_, t_);
    episode_t end = start_;
    end.utime = tick_ * 50000;
    end.event = episode_t::EVENT_END;
    end.steps = tick_;
    end.success = spec_.success;
    end.reason = spec_.reason;
    end.reward = spec_.success ? 1.0f : -1.0f;
    events_.push_back(Encode(t_ + 1000, channels::kEpisode, end));
  }

 private:
  bool Closed(int tick) const { return tick >= spec_.gripper_closed_from && tick < spec_.gripper_closed_to; }

  void StateAndImages(int tick, int64_t at_us) {
    events_.push_back(Encode(at_us - 200, channels::kRobotState, State(spec_.id, tick, Closed(tick))));
    events_.push_back(Encode(at_us - 100, channels::kCameras, Cameras(spec_.id, tick)));
  }

  void Command(int tick, int64_t at_us, int8_t source) {
    arm_command_t m{};
    m.utime = tick * 50000;
    m.episode_id = spec_.id;
    m.tick = tick;
    m.decision_id = decision_id_;
    m.source = source;
    m.action_dim = 7;
    m.action = {0.1f, 0, 0, 0, 0, 0, Closed(tick) ? 1.f : -1.f};
    events_.push_back(Encode(at_us, channels::kArmCommand, m));
  }

  void Chunk(int64_t at_us, int8_t source, int executable, int64_t latency_us) {
    action_chunk_t m{};
    m.utime = tick_ * 50000;
    m.episode_id = spec_.id;
    m.observation_tick = tick_;
    m.decision_id = decision_id_;
    m.source = source;
    m.num_actions = executable + 1;
    m.action_dim = 7;
    m.actions.assign(m.num_actions, std::vector<float>(7, 0.0f));
    m.num_executable = executable;
    m.inference_us = latency_us;
    m.model = source == 1 ? "expert-chunk" : "expert";
    events_.push_back(Encode(at_us, source == 1 ? channels::kActionSlow : channels::kActionFast, m));
  }

  boundary_t Boundary() const {
    boundary_t boundary{};
    boundary.utime = tick_ * 50000;
    boundary.episode_id = spec_.id;
    boundary.tick = tick_;
    boundary.decision_id = decision_id_;
    boundary.previous_system = previous_;
    boundary.request_count = 1;
    boundary.fusion_enabled = true;
    return boundary;
  }

  switch_decision_t SwitchDecision(int8_t system, bool fast_fusion_step) const {
    switch_decision_t decision{};
    decision.utime = tick_ * 50000;
    decision.episode_id = spec_.id;
    decision.tick = tick_;
    decision.decision_id = decision_id_;
    decision.system = system;
    decision.previous_system = previous_;
    decision.fast_fusion_step = fast_fusion_step;
    decision.num_q = 0;
    decision.state_dim = 0;
    decision.algorithm = "scripted";
    return decision;
  }

  const EpisodeSpec& spec_;
  std::vector<Event>& events_;
  episode_t start_{};
  int64_t t_ = 0;
  int tick_ = 0;
  int64_t decision_id_ = 0;
  int8_t previous_ = -1;
};

void AddEpisode(const EpisodeSpec& spec, int64_t start_us, std::vector<Event>& events) {
  EpisodeEvents episode(spec, events);
  episode.Start(start_us);
  for (const Decision& d : spec.decisions) episode.Add(d);
  episode.End();
}

analysis::EpisodeRecord Record(const std::string& task, long long seed, bool success, const std::string& reason,
                               int steps, long long slow, long long fast, long long fused, long long slow_calls,
                               long long fast_calls, double inference_slow_s, double inference_fast_s, double wait_s) {
  analysis::EpisodeRecord r;
  r.task = task;
  r.seed = seed;
  r.success = success;
  r.reason = reason;
  r.steps = steps;
  r.n_slow_actions = slow;
  r.n_fast_actions = fast;
  r.n_fused_actions = fused;
  r.slow_calls = slow_calls;
  r.fast_calls = fast_calls;
  r.inference_s_slow = inference_slow_s;
  r.inference_s_fast = inference_fast_s;
  r.completion_s = steps * 0.05;
  r.wait_s = wait_s;
  return r;
}

}  // namespace

void WriteSyntheticRun(const std::string& dir) {
  std::filesystem::create_directories(dir);
  const std::vector<EpisodeSpec> episodes = {
      {1,
       "spatial",
       "red_cube_on_plate",
       100000,
       true,
       "success",
       {{1, 5, 20000, false},
        {0, 1, 2000, true},
        {0, 1, 2000, false},
        {0, 1, 3000, false},
        {0, 1, 2000, false},
        {1, 5, 30000, true}},
       3,
       10},
      {2,
       "spatial",
       "bottle_in_basket",
       100001,
       false,
       "timeout",
       {{0, 1, 1000, false},
        {0, 1, 1000, false},
        {0, 1, 1000, false},
        {0, 1, 1000, false},
        {0, 1, 1000, false, 1000000}},
       99,
       99},
      {3, "goal", "put_bowl_on_plate", 100000, true, "success", {{1, 5, 25000, false}, {1, 5, 25000, false}}, 2, 8},
  };
  std::vector<Event> events;
  events.push_back({0, "LCM_SELF_TEST", {1, 2, 3, 4}});
  int64_t start_us = 1'000'000;
  for (const EpisodeSpec& spec : episodes) {
    AddEpisode(spec, start_us, events);
    start_us = events.back().log_us + 1'000'000;
  }
  for (int i = 0; i < 3; ++i) events.push_back({2'000'000 + i, "MYSTERY_CHANNEL", {9, 9, 9}});
  // Another version of robot_state_t: its fingerprint is not this build's.
  for (int i = 0; i < 2; ++i)
    events.push_back({2'500'000 + i, ems::channels::kRobotState, std::vector<uint8_t>(40, 0x5a)});
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.log_us < b.log_us; });
  const std::string log_path = dir + "/log.lcm";
  std::filesystem::remove(log_path);
  lcm::LogFile log(log_path, "w");
  if (!log.good()) throw std::runtime_error("cannot write " + log_path);
  int64_t eventnum = 0;
  for (Event& e : events) {
    lcm::LogEvent event;
    event.eventnum = eventnum++;
    event.timestamp = e.log_us;
    event.channel = e.channel;
    event.datalen = static_cast<int32_t>(e.data.size());
    event.data = e.data.data();
    if (log.writeEvent(&event) != 0) throw std::runtime_error("cannot write an event to " + log_path);
  }
  // The runner's results.json for the same run, with the values worked out by hand:
  // wait = latency + 0.5 ms per boundary; the held boundary of episode 2 waits 1 s.
  const std::vector<analysis::EpisodeRecord> records = {
      Record("red_cube_on_plate", 100000, true, "success", 14, 9, 3, 2, 2, 5, 0.050, 0.011, 0.0620),
      Record("bottle_in_basket", 100001, false, "fault", 6, 0, 5, 0, 0, 5, 0.0, 0.005, 1.0060),
      Record("put_bowl_on_plate", 100000, true, "success", 10, 10, 0, 0, 2, 0, 0.050, 0.0, 0.0510),
  };
  std::ofstream(dir + "/results.json") << analysis::ResultsJson("synthetic", "lockstep", "scripted", records).dump(2)
                                       << '\n';
  std::ofstream(dir + "/config.yaml") << "experiment: synthetic\nsystem: scripted\nclock: lockstep\nsuite: spatial\n";
}

}  // namespace ems::analysis_test
