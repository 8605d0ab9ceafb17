#include "logger/hdf5_dataset.h"

#include <H5Cpp.h>

#include <algorithm>
#include <deque>
#include <filesystem>
#include <memory>
#include <stdexcept>

namespace ems::logger {

namespace {

void StringAttribute(H5::H5Object& object, const std::string& name, const std::string& value) {
  const H5::StrType type(H5::PredType::C_S1, std::max<size_t>(1, value.size()));
  H5::Attribute attribute = object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  attribute.write(type, value.empty() ? std::string(" ") : value);
}

template <typename T>
void ScalarAttribute(H5::H5Object& object, const std::string& name, const H5::PredType& type, T value) {
  H5::Attribute attribute = object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  attribute.write(type, &value);
}

void WriteDoubles(H5::Group& group, const std::string& name, const std::vector<double>& values, hsize_t rows,
                  hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  H5::DataSpace space(cols == 1 ? 1 : 2, dims);
  H5::DataSet set = group.createDataSet(name, H5::PredType::NATIVE_DOUBLE, space);
  set.write(values.data(), H5::PredType::NATIVE_DOUBLE);
}

void WriteImages(H5::Group& group, const std::string& name, const std::vector<uint8_t>& pixels, hsize_t frames,
                 hsize_t height, hsize_t width) {
  const hsize_t dims[4] = {frames, height, width, 3};
  H5::DataSpace space(4, dims);
  H5::DSetCreatPropList properties;
  const hsize_t chunk[4] = {std::min<hsize_t>(frames, 16), height, width, 3};
  properties.setChunk(4, chunk);
  properties.setDeflate(4);
  H5::DataSet set = group.createDataSet(name, H5::PredType::NATIVE_UINT8, space, properties);
  set.write(pixels.data(), H5::PredType::NATIVE_UINT8);
}

std::string ObsName(const std::string& view) {
  if (view == "agentview") return "agentview_rgb";
  if (view == "eye_in_hand") return "eye_in_hand_rgb";
  return view + "_rgb";
}

}  // namespace

struct RobomimicWriter::Impl {
  explicit Impl(const std::string& path) : file(path, H5F_ACC_TRUNC), data(file.createGroup("data")) {}
  H5::H5File file;
  H5::Group data;
};

RobomimicWriter::RobomimicWriter(const std::string& path) : path_(path), partial_(path + ".partial") {
  try {
    H5::Exception::dontPrint();
    impl_ = std::make_unique<Impl>(partial_);
  } catch (const H5::Exception& error) {
    throw std::runtime_error("cannot write HDF5 dataset " + partial_ + ": " + error.getDetailMsg());
  }
}

RobomimicWriter::~RobomimicWriter() {
  if (!impl_) return;
  impl_.reset();  // closes the file
  std::error_code ignored;
  std::filesystem::remove(partial_, ignored);
}

void RobomimicWriter::Add(const EpisodeRecordLog& e, const std::string& run_name, const std::vector<ObsSeries>& extra) {
  if (!impl_) throw std::logic_error("RobomimicWriter::Add after Finish");
  if (e.ticks.empty()) return;
  for (const ObsSeries& series : extra) {  // checked before the demo's group exists
    if (series.cols < 1 || series.values.size() != e.ticks.size() * static_cast<size_t>(series.cols)) {
      throw std::invalid_argument("obs/" + series.name + " has " + std::to_string(series.values.size()) +
                                  " values, expected " + std::to_string(e.ticks.size()) + " ticks x " +
                                  std::to_string(series.cols));
    }
  }
  try {
    const hsize_t T = e.ticks.size();
    H5::Group demo = impl_->data.createGroup("demo_" + std::to_string(stats_.demos));
    H5::Group obs = demo.createGroup("obs");
    const TickRecord& first = e.ticks.front();
    for (size_t v = 0; v < first.view_names.size(); ++v) {
      std::vector<uint8_t> pixels;
      pixels.reserve(T * first.image_width * first.image_height * 3);
      for (const TickRecord& t : e.ticks) pixels.insert(pixels.end(), t.views_rgb[v].begin(), t.views_rgb[v].end());
      WriteImages(obs, ObsName(first.view_names[v]), pixels, T, first.image_height, first.image_width);
    }
    std::vector<double> ee_pos, ee_ori, gripper, joints, actions, rewards, dones;
    for (size_t k = 0; k < T; ++k) {
      const TickRecord& t = e.ticks[k];
      ee_pos.insert(ee_pos.end(), t.ee_position_m, t.ee_position_m + 3);
      ee_ori.insert(ee_ori.end(), t.ee_axis_angle_rad, t.ee_axis_angle_rad + 3);
      gripper.insert(gripper.end(), t.gripper_fingers_m, t.gripper_fingers_m + 2);
      joints.insert(joints.end(), t.joint_position_rad, t.joint_position_rad + 7);
      actions.insert(actions.end(), t.action, t.action + 7);
      const bool last = k + 1 == T;
      rewards.push_back(last && e.success ? 1.0 : 0.0);
      dones.push_back(last ? 1.0 : 0.0);
    }
    WriteDoubles(obs, "ee_pos", ee_pos, T, 3);
    WriteDoubles(obs, "ee_ori", ee_ori, T, 3);
    WriteDoubles(obs, "gripper_states", gripper, T, 2);
    WriteDoubles(obs, "joint_states", joints, T, 7);
    for (const ObsSeries& series : extra) WriteDoubles(obs, series.name, series.values, T, series.cols);
    WriteDoubles(demo, "actions", actions, T, 7);
    WriteDoubles(demo, "rewards", rewards, T, 1);
    WriteDoubles(demo, "dones", dones, T, 1);
    StringAttribute(demo, "task", e.task);
    StringAttribute(demo, "suite", e.suite);
    StringAttribute(demo, "instruction", e.instruction);
    StringAttribute(demo, "source_policy", !e.source_slow.empty() ? e.source_slow : e.source_fast);
    StringAttribute(demo, "run", run_name);
    ScalarAttribute(demo, "seed", H5::PredType::NATIVE_INT64, static_cast<int64_t>(e.seed));
    ScalarAttribute(demo, "episode_id", H5::PredType::NATIVE_INT64, e.episode_id);
    ScalarAttribute(demo, "success", H5::PredType::NATIVE_INT8, static_cast<int8_t>(e.success));
    ScalarAttribute(demo, "num_samples", H5::PredType::NATIVE_INT64, static_cast<int64_t>(T));
    ++stats_.demos;
    stats_.samples += static_cast<long long>(T);
  } catch (const H5::Exception& error) {
    throw std::runtime_error("cannot write HDF5 dataset " + path_ + ": " + error.getDetailMsg());
  }
}

DatasetStats RobomimicWriter::Finish() {
  if (!impl_) return stats_;
  const std::unique_ptr<Impl> impl = std::move(impl_);  // released whatever happens below
  try {
    ScalarAttribute(impl->data, "total", H5::PredType::NATIVE_INT64, static_cast<int64_t>(stats_.samples));
    StringAttribute(impl->data, "env_name", "ems_rig_mujoco");
    impl->data.close();
    impl->file.close();
  } catch (const H5::Exception& error) {
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);
    throw std::runtime_error("cannot write HDF5 dataset " + path_ + ": " + error.getDetailMsg());
  }
  std::filesystem::rename(partial_, path_);
  return stats_;
}

DatasetStats WriteRobomimicHdf5(const std::string& path, const std::vector<const EpisodeRecordLog*>& episodes,
                                const std::vector<std::string>& run_names) {
  RobomimicWriter writer(path);
  for (size_t i = 0; i < episodes.size(); ++i) writer.Add(*episodes[i], i < run_names.size() ? run_names[i] : "");
  return writer.Finish();
}

}  // namespace ems::logger

#include <opencv2/imgproc.hpp>

namespace ems::logger {

namespace {

std::vector<double> ReadDoubles(const H5::Group& group, const std::string& name, hsize_t rows, hsize_t cols) {
  H5::DataSet set = group.openDataSet(name);
  hsize_t dims[2] = {0, 0};
  const int rank = set.getSpace().getSimpleExtentDims(dims);
  if (dims[0] != rows || (rank == 2 ? dims[1] : 1) != cols) {
    throw std::runtime_error("dataset " + name + " has the wrong shape");
  }
  std::vector<double> values(rows * cols);
  set.read(values.data(), H5::PredType::NATIVE_DOUBLE);
  return values;
}

std::string ReadStringAttribute(const H5::Group& group, const std::string& name) {
  H5::Attribute attribute = group.openAttribute(name);
  std::string value;
  attribute.read(attribute.getStrType(), value);
  return value;
}

}  // namespace

namespace {

// HDF5's own message for a missing file is "H5Fopen failed": say what is wrong instead.
void RequireReadableFile(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw std::runtime_error("HDF5 dataset " + path +
                             (std::filesystem::exists(path, error) ? " is not a file" : " does not exist"));
  }
}

}  // namespace

TrainingDemos ReadRobomimicHdf5(const std::string& path, int image_size, int max_demos) {
  RequireReadableFile(path);
  TrainingDemos demos;
  demos.image_size = image_size;
  demos.view_names = {"agentview_rgb", "eye_in_hand_rgb"};
  try {
    H5::Exception::dontPrint();
    H5::H5File file(path, H5F_ACC_RDONLY);
    H5::Group data = file.openGroup("data");
    if (!data.attrExists("total")) {
      throw std::runtime_error("HDF5 dataset " + path + " has no data/total attribute (an unfinished build?)");
    }
    const hsize_t count = data.getNumObjs();
    bool has_goal_positions = true;
    for (hsize_t d = 0; d < count && (max_demos < 0 || static_cast<int>(d) < max_demos); ++d) {
      H5::Group demo = data.openGroup("demo_" + std::to_string(d));
      H5::Group obs = demo.openGroup("obs");
      H5::DataSet actions = demo.openDataSet("actions");
      hsize_t action_dims[2];
      actions.getSpace().getSimpleExtentDims(action_dims);
      const hsize_t T = action_dims[0];
      demos.demo_start.push_back(static_cast<int>(demos.samples()));
      demos.demo_length.push_back(static_cast<int>(T));
      demos.instructions.push_back(ReadStringAttribute(demo, "instruction"));
      demos.tasks.push_back(ReadStringAttribute(demo, "task"));
      const std::vector<double> a = ReadDoubles(demo, "actions", T, 7);
      const std::vector<double> pos = ReadDoubles(obs, "ee_pos", T, 3);
      const std::vector<double> ori = ReadDoubles(obs, "ee_ori", T, 3);
      const std::vector<double> grip = ReadDoubles(obs, "gripper_states", T, 2);
      // Privileged goal positions (training targets only): kept when every demo has them.
      const bool goals = obs.nameExists("goal_object_pos") && obs.nameExists("goal_destination_pos");
      if (!goals) {
        has_goal_positions = false;
      } else if (has_goal_positions) {
        const std::vector<double> object = ReadDoubles(obs, "goal_object_pos", T, 3);
        const std::vector<double> destination = ReadDoubles(obs, "goal_destination_pos", T, 3);
        for (hsize_t t = 0; t < T; ++t) {
          for (int k = 0; k < 3; ++k) demos.goal_positions.push_back(static_cast<float>(object[3 * t + k]));
          for (int k = 0; k < 3; ++k) demos.goal_positions.push_back(static_cast<float>(destination[3 * t + k]));
        }
      }
      std::vector<std::vector<uint8_t>> views;
      int height = 0, width = 0;
      for (const std::string& view : demos.view_names) {
        H5::DataSet set = obs.openDataSet(view);
        hsize_t dims[4];
        set.getSpace().getSimpleExtentDims(dims);
        if (dims[0] != T || dims[3] != 3) throw std::runtime_error("dataset " + view + " has the wrong shape");
        height = static_cast<int>(dims[1]);
        width = static_cast<int>(dims[2]);
        views.emplace_back(T * dims[1] * dims[2] * 3);
        set.read(views.back().data(), H5::PredType::NATIVE_UINT8);
      }
      const size_t frame = static_cast<size_t>(height) * width * 3;
      for (hsize_t t = 0; t < T; ++t) {
        for (auto& view : views) {
          const cv::Mat source(height, width, CV_8UC3, view.data() + t * frame);
          cv::Mat resized;
          cv::resize(source, resized, cv::Size(image_size, image_size), 0, 0, cv::INTER_AREA);
          demos.images.insert(demos.images.end(), resized.data, resized.data + resized.total() * 3);
        }
        for (int k = 0; k < 3; ++k) demos.proprio.push_back(static_cast<float>(pos[3 * t + k]));
        for (int k = 0; k < 3; ++k) demos.proprio.push_back(static_cast<float>(ori[3 * t + k]));
        for (int k = 0; k < 2; ++k) demos.proprio.push_back(static_cast<float>(grip[2 * t + k]));
        for (int k = 0; k < 7; ++k) demos.actions.push_back(static_cast<float>(a[7 * t + k]));
      }
    }
    if (!has_goal_positions) demos.goal_positions.clear();
  } catch (const H5::Exception& error) {
    throw std::runtime_error("cannot read HDF5 dataset " + path + ": " + error.getDetailMsg());
  }
  if (demos.demo_start.empty()) throw std::runtime_error("HDF5 dataset " + path + " has no demos");
  return demos;
}

TrainingDemos ReadRobomimicHdf5Files(const std::vector<std::string>& paths, int image_size, int max_demos) {
  if (paths.empty()) throw std::runtime_error("no dataset files given");
  TrainingDemos all;
  bool every_file_has_goals = true;
  for (const std::string& path : paths) {
    const int left = max_demos < 0 ? -1 : max_demos - static_cast<int>(all.demo_start.size());
    if (left == 0) break;
    TrainingDemos part = ReadRobomimicHdf5(path, image_size, left);
    all.image_size = part.image_size;
    all.view_names = part.view_names;
    const int offset = static_cast<int>(all.samples());
    for (const int start : part.demo_start) all.demo_start.push_back(start + offset);
    all.demo_length.insert(all.demo_length.end(), part.demo_length.begin(), part.demo_length.end());
    all.instructions.insert(all.instructions.end(), part.instructions.begin(), part.instructions.end());
    all.tasks.insert(all.tasks.end(), part.tasks.begin(), part.tasks.end());
    all.images.insert(all.images.end(), part.images.begin(), part.images.end());
    all.proprio.insert(all.proprio.end(), part.proprio.begin(), part.proprio.end());
    all.actions.insert(all.actions.end(), part.actions.begin(), part.actions.end());
    every_file_has_goals = every_file_has_goals && (!part.goal_positions.empty() || part.samples() == 0);
    all.goal_positions.insert(all.goal_positions.end(), part.goal_positions.begin(), part.goal_positions.end());
  }
  if (!every_file_has_goals) all.goal_positions.clear();
  return all;
}

std::map<std::string, int> DemoCountsPerTask(const std::string& path) {
  RequireReadableFile(path);
  std::map<std::string, int> counts;
  try {
    H5::Exception::dontPrint();
    H5::H5File file(path, H5F_ACC_RDONLY);
    H5::Group data = file.openGroup("data");
    const hsize_t count = data.getNumObjs();
    for (hsize_t d = 0; d < count; ++d) {
      ++counts[ReadStringAttribute(data.openGroup("demo_" + std::to_string(d)), "task")];
    }
  } catch (const H5::Exception& error) {
    throw std::runtime_error("cannot read HDF5 dataset " + path + ": " + error.getDetailMsg());
  }
  return counts;
}

std::vector<size_t> MatchCounts(const std::vector<std::string>& tasks, const std::map<std::string, int>& caps) {
  std::map<std::string, int> kept;
  std::map<std::string, std::deque<size_t>> spare;  // episodes over their task's cap
  std::vector<size_t> selected;
  int total = 0;
  for (const auto& [task, cap] : caps) total += cap;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const auto cap = caps.find(tasks[i]);
    if (cap == caps.end()) continue;
    if (kept[tasks[i]] < cap->second) {
      ++kept[tasks[i]];
      selected.push_back(i);
    } else {
      spare[tasks[i]].push_back(i);
    }
  }
  for (bool added = true; added && static_cast<int>(selected.size()) < total;) {
    added = false;
    for (auto& [task, queue] : spare) {
      if (queue.empty() || static_cast<int>(selected.size()) >= total) continue;
      selected.push_back(queue.front());
      queue.pop_front();
      added = true;
    }
  }
  std::sort(selected.begin(), selected.end());
  return selected;
}

std::vector<std::vector<size_t>> SplitByInput(const std::vector<size_t>& picked, const std::vector<size_t>& input_of,
                                              size_t inputs) {
  std::vector<size_t> first(inputs + 1, input_of.size());  // first episode of each input
  for (size_t k = input_of.size(); k-- > 0;) {
    if (input_of[k] >= inputs || (k > 0 && input_of[k - 1] > input_of[k])) {
      throw std::invalid_argument("SplitByInput: input_of must be non-decreasing and below the input count");
    }
    first[input_of[k]] = k;
  }
  for (size_t i = inputs; i-- > 0;) first[i] = std::min(first[i], first[i + 1]);
  std::vector<std::vector<size_t>> local(inputs);
  for (size_t k : picked) {
    if (k >= input_of.size()) throw std::invalid_argument("SplitByInput: picked index out of range");
    local[input_of[k]].push_back(k - first[input_of[k]]);
  }
  return local;
}

}  // namespace ems::logger
