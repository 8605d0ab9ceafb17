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

// The first arm's proprio is obs/ee_pos etc. (one-arm datasets as before), arm k's
// obs/robot<k>_ee_pos.
std::string ArmObsName(int arm, const std::string& name) {
  return arm == 0 ? name : "robot" + std::to_string(arm) + "_" + name;
}

ArmTick FirstArm(const TickRecord& t) {
  ArmTick arm;
  std::copy(t.ee_position_m, t.ee_position_m + 3, arm.ee_position_m);
  std::copy(t.ee_axis_angle_rad, t.ee_axis_angle_rad + 3, arm.ee_axis_angle_rad);
  std::copy(t.gripper_fingers_m, t.gripper_fingers_m + 2, arm.gripper_fingers_m);
  std::copy(t.joint_position_rad, t.joint_position_rad + 7, arm.joint_position_rad);
  std::copy(t.action, t.action + 7, arm.action);
  return arm;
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
  int num_arms = 0;                     // of the first demo: every demo of a file has its arms
  std::vector<std::string> view_names;  // and its views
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
  const int arms = e.ticks.front().num_arms();
  for (const TickRecord& t : e.ticks) {
    if (t.num_arms() != arms)
      throw std::invalid_argument("the ticks of episode " + std::to_string(e.episode_id) +
                                  " differ in their arm count");
  }
  if (impl_->num_arms == 0) {
    impl_->num_arms = arms;
    impl_->view_names = e.ticks.front().view_names;
  } else if (arms != impl_->num_arms || e.ticks.front().view_names != impl_->view_names) {
    throw std::invalid_argument("episode " + std::to_string(e.episode_id) + " has other arms or views than the " +
                                "dataset's first demo (" + std::to_string(impl_->num_arms) + " arm(s))");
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
    std::vector<std::vector<double>> ee_pos(arms), ee_ori(arms), gripper(arms), joints(arms);
    std::vector<double> actions, rewards, dones;
    for (size_t k = 0; k < T; ++k) {
      const TickRecord& t = e.ticks[k];
      for (int arm = 0; arm < arms; ++arm) {
        const ArmTick mine = arm == 0 ? FirstArm(t) : t.further_arms[arm - 1];
        ee_pos[arm].insert(ee_pos[arm].end(), mine.ee_position_m, mine.ee_position_m + 3);
        ee_ori[arm].insert(ee_ori[arm].end(), mine.ee_axis_angle_rad, mine.ee_axis_angle_rad + 3);
        gripper[arm].insert(gripper[arm].end(), mine.gripper_fingers_m, mine.gripper_fingers_m + 2);
        joints[arm].insert(joints[arm].end(), mine.joint_position_rad, mine.joint_position_rad + 7);
        actions.insert(actions.end(), mine.action, mine.action + 7);
      }
      const bool last = k + 1 == T;
      rewards.push_back(last && e.success ? 1.0 : 0.0);
      dones.push_back(last ? 1.0 : 0.0);
    }
    for (int arm = 0; arm < arms; ++arm) {
      WriteDoubles(obs, ArmObsName(arm, "ee_pos"), ee_pos[arm], T, 3);
      WriteDoubles(obs, ArmObsName(arm, "ee_ori"), ee_ori[arm], T, 3);
      WriteDoubles(obs, ArmObsName(arm, "gripper_states"), gripper[arm], T, 2);
      WriteDoubles(obs, ArmObsName(arm, "joint_states"), joints[arm], T, 7);
    }
    for (const ObsSeries& series : extra) WriteDoubles(obs, series.name, series.values, T, series.cols);
    WriteDoubles(demo, "actions", actions, T, 7 * arms);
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
    ScalarAttribute(demo, "num_arms", H5::PredType::NATIVE_INT32, static_cast<int32_t>(arms));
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

// A demo's views: obs/*_rgb, agentview first, then the others in name order
// (eye_in_hand; or left_eye_in_hand, right_eye_in_hand for two arms).
std::vector<std::string> ViewNames(const H5::Group& obs) {
  std::vector<std::string> views;
  for (hsize_t i = 0; i < obs.getNumObjs(); ++i) {
    const std::string name = obs.getObjnameByIdx(i);
    if (name.size() > 4 && name.compare(name.size() - 4, 4, "_rgb") == 0 && name != "agentview_rgb") {
      views.push_back(name);
    }
  }
  std::sort(views.begin(), views.end());
  if (obs.nameExists("agentview_rgb")) views.insert(views.begin(), "agentview_rgb");
  return views;
}

TrainingDemos ReadRobomimicHdf5(const std::string& path, int image_size, int max_demos) {
  RequireReadableFile(path);
  TrainingDemos demos;
  demos.image_size = image_size;
  demos.num_arms = 0;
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
      const std::string where = "HDF5 dataset " + path + ", demo_" + std::to_string(d) + ": ";
      if (actions.getSpace().getSimpleExtentNdims() != 2)
        throw std::runtime_error(where + "actions are not (T, 7 x arms)");
      hsize_t action_dims[2];
      actions.getSpace().getSimpleExtentDims(action_dims);
      const hsize_t T = action_dims[0];
      const int arms = static_cast<int>(action_dims[1] / 7);
      if (action_dims[1] % 7 != 0 || arms < 1) throw std::runtime_error(where + "actions are not (T, 7 x arms)");
      const std::vector<std::string> view_names = ViewNames(obs);
      if (view_names.empty()) throw std::runtime_error(where + "no obs/*_rgb views");
      if (demos.num_arms == 0) {
        demos.num_arms = arms;
        demos.view_names = view_names;
      } else if (arms != demos.num_arms || view_names != demos.view_names) {
        throw std::runtime_error(where + std::to_string(arms) + " arm(s) and " + std::to_string(view_names.size()) +
                                 " views, demo_0 " + std::to_string(demos.num_arms) + " and " +
                                 std::to_string(demos.view_names.size()));
      }
      demos.demo_start.push_back(static_cast<int>(demos.samples()));
      demos.demo_length.push_back(static_cast<int>(T));
      demos.instructions.push_back(ReadStringAttribute(demo, "instruction"));
      demos.tasks.push_back(ReadStringAttribute(demo, "task"));
      const std::vector<double> a = ReadDoubles(demo, "actions", T, 7 * arms);
      std::vector<std::vector<double>> pos, ori, grip;
      for (int arm = 0; arm < arms; ++arm) {
        pos.push_back(ReadDoubles(obs, ArmObsName(arm, "ee_pos"), T, 3));
        ori.push_back(ReadDoubles(obs, ArmObsName(arm, "ee_ori"), T, 3));
        grip.push_back(ReadDoubles(obs, ArmObsName(arm, "gripper_states"), T, 2));
      }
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
        for (int arm = 0; arm < arms; ++arm) {
          for (int k = 0; k < 3; ++k) demos.proprio.push_back(static_cast<float>(pos[arm][3 * t + k]));
          for (int k = 0; k < 3; ++k) demos.proprio.push_back(static_cast<float>(ori[arm][3 * t + k]));
          for (int k = 0; k < 2; ++k) demos.proprio.push_back(static_cast<float>(grip[arm][2 * t + k]));
        }
        for (int k = 0; k < 7 * arms; ++k) demos.actions.push_back(static_cast<float>(a[7 * arms * t + k]));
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
    if (!all.demo_start.empty() && (part.num_arms != all.num_arms || part.view_names != all.view_names)) {
      throw std::runtime_error(path + ": its demos have other arms or views than " + paths.front() + "'s");
    }
    all.image_size = part.image_size;
    all.num_arms = part.num_arms;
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
