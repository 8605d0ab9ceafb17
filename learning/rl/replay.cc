#include "learning/rl/replay.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "learning/config_archive.h"

namespace ems::learning::rl {

SumTree::SumTree(int capacity) : capacity_(capacity), leaves_(1) {
  if (capacity < 1) throw std::invalid_argument("SumTree: capacity must be >= 1");
  while (leaves_ < capacity) leaves_ *= 2;
  sum_.assign(2 * leaves_, 0.0);
  min_.assign(2 * leaves_, std::numeric_limits<double>::infinity());
}

void SumTree::Set(int index, double priority) {
  if (index < 0 || index >= capacity_ || !(priority >= 0)) {
    throw std::invalid_argument("SumTree::Set: bad index or priority");
  }
  int node = index + leaves_;
  sum_[node] = priority;
  min_[node] = priority;
  for (node /= 2; node >= 1; node /= 2) {
    sum_[node] = sum_[2 * node] + sum_[2 * node + 1];
    min_[node] = std::min(min_[2 * node], min_[2 * node + 1]);
  }
}

double SumTree::Get(int index) const { return sum_[index + leaves_]; }

int SumTree::Find(double prefix) const {
  int node = 1;
  while (node < leaves_) {
    const int left = 2 * node;
    // Right only if the prefix is past the left subtree and the right one has mass
    // (rounding can carry a prefix to a right subtree of zero).
    if (prefix >= sum_[left] && sum_[left + 1] > 0) {
      prefix -= sum_[left];
      node = left + 1;
    } else {
      node = left;
    }
  }
  return node - leaves_;
}

nlohmann::json ToJson(const ReplayConfig& c) { return ConfigToJson(c); }

ReplayConfig ReplayConfigFromJson(const nlohmann::json& j) { return ConfigFromJson<ReplayConfig>(j, "replay config"); }

double AnnealedBeta(const ReplayConfig& c, long long update) {
  if (c.beta_anneal_updates <= 0) return c.beta_end;
  const double fraction = std::min(1.0, static_cast<double>(update) / static_cast<double>(c.beta_anneal_updates));
  return c.beta_start + fraction * (c.beta_end - c.beta_start);
}

ReplayBuffer::ReplayBuffer(ReplayConfig config) : config_(config), tree_(config.capacity) {}

void ReplayBuffer::Add(Transition transition) {
  if (size() < config_.capacity) {
    items_.push_back(std::move(transition));
    tree_.Set(size() - 1, std::pow(max_priority_, config_.alpha));
    return;
  }
  items_[next_] = std::move(transition);
  tree_.Set(next_, std::pow(max_priority_, config_.alpha));
  next_ = (next_ + 1) % config_.capacity;
}

double ReplayBuffer::Probability(int index) const {
  if (!config_.prioritized) return 1.0 / size();
  return tree_.Get(index) / tree_.Total();
}

SampledBatch ReplayBuffer::Sample(int batch_size, double beta, Rng& rng) const {
  if (items_.empty()) throw std::logic_error("ReplayBuffer::Sample on an empty buffer");
  SampledBatch batch;
  batch.indices.resize(batch_size);
  batch.weights = Vector::Ones(batch_size);
  if (!config_.prioritized) {
    std::uniform_int_distribution<int> pick(0, size() - 1);
    for (int& index : batch.indices) index = pick(rng);
    return batch;
  }
  const double total = tree_.Total();
  const double slice = total / batch_size;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // The largest weight belongs to the smallest priority: normalising by it keeps w <= 1.
  const double max_weight = std::pow(size() * tree_.Min() / total, -beta);
  for (int i = 0; i < batch_size; ++i) {
    const int index = tree_.Find((i + unit(rng)) * slice);
    batch.indices[i] = index;
    batch.weights[i] = std::pow(size() * tree_.Get(index) / total, -beta) / max_weight;
  }
  return batch;
}

void ReplayBuffer::UpdatePriorities(const std::vector<int>& indices, const Vector& abs_td_errors) {
  for (size_t i = 0; i < indices.size(); ++i) {
    const double priority = std::abs(abs_td_errors[i]) + config_.epsilon;
    max_priority_ = std::max(max_priority_, priority);
    tree_.Set(indices[i], std::pow(priority, config_.alpha));
  }
}

std::vector<Transition> NStepTransitions(const std::vector<Transition>& one_step, int n, double gamma) {
  const size_t count = one_step.size();
  const size_t window = n <= 0 ? count : static_cast<size_t>(n);
  std::vector<Transition> out;
  out.reserve(count);
  for (size_t k = 0; k < count; ++k) {
    Transition t = one_step[k];
    t.reward = 0;
    t.slow_calls = 0;
    t.steps = 0;
    double discount = 1;
    const size_t end = std::min(count, k + window);
    for (size_t j = k; j < end; ++j) {
      const Transition& step = one_step[j];
      t.reward += discount * step.reward;
      t.slow_calls += discount * step.SlowCalls();
      t.steps += step.steps;
      discount *= std::pow(gamma, step.steps);
      t.next_state = step.next_state;
      t.done = step.done;
      if (step.done) break;
    }
    out.push_back(std::move(t));
  }
  return out;
}

namespace {

// Version 2 adds each transition's priced slow calls; version 1 files (one-step
// transitions only) are still read.
constexpr char kReplayMagicV1[8] = {'E', 'M', 'S', 'R', 'P', 'L', 'Y', '1'};
constexpr char kReplayMagic[8] = {'E', 'M', 'S', 'R', 'P', 'L', 'Y', '2'};

template <typename T>
void WriteValue(std::ofstream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <typename T>
void ReadValue(std::ifstream& in, T& value) {
  in.read(reinterpret_cast<char*>(&value), sizeof(T));
}

}  // namespace

void ReplayBuffer::Save(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error("cannot write " + path);
  out.write(kReplayMagic, sizeof(kReplayMagic));
  const int32_t count = size(), dim = items_.empty() ? 0 : static_cast<int32_t>(items_[0].state.size());
  WriteValue(out, count);
  WriteValue(out, dim);
  WriteValue(out, static_cast<int32_t>(next_));
  WriteValue(out, max_priority_);
  for (int i = 0; i < count; ++i) {
    const Transition& t = items_[i];
    out.write(reinterpret_cast<const char*>(t.state.data()), sizeof(double) * dim);
    out.write(reinterpret_cast<const char*>(t.next_state.data()), sizeof(double) * dim);
    WriteValue(out, static_cast<int32_t>(t.action));
    WriteValue(out, t.reward);
    WriteValue(out, static_cast<int32_t>(t.done));
    WriteValue(out, static_cast<int32_t>(t.steps));
    WriteValue(out, t.slow_calls);
    WriteValue(out, tree_.Get(i));
  }
  if (!out) throw std::runtime_error("write failed: " + path);
}

void ReplayBuffer::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  char magic[sizeof(kReplayMagic)];
  in.read(magic, sizeof(magic));
  const bool version2 = in && std::equal(magic, magic + sizeof(magic), kReplayMagic);
  if (!version2 && !(in && std::equal(magic, magic + sizeof(magic), kReplayMagicV1))) {
    throw std::runtime_error(path + ": not a replay file");
  }
  int32_t count = 0, dim = 0, next = 0;
  ReadValue(in, count);
  ReadValue(in, dim);
  ReadValue(in, next);
  ReadValue(in, max_priority_);
  if (count > config_.capacity) throw std::runtime_error(path + ": more transitions than the capacity");
  items_.clear();
  tree_ = SumTree(config_.capacity);
  for (int i = 0; i < count; ++i) {
    Transition t;
    t.state.resize(dim);
    t.next_state.resize(dim);
    in.read(reinterpret_cast<char*>(t.state.data()), sizeof(double) * dim);
    in.read(reinterpret_cast<char*>(t.next_state.data()), sizeof(double) * dim);
    int32_t action = 0, done = 0, steps = 0;
    double priority = 0;
    ReadValue(in, action);
    ReadValue(in, t.reward);
    ReadValue(in, done);
    ReadValue(in, steps);
    if (version2) ReadValue(in, t.slow_calls);
    ReadValue(in, priority);
    t.action = action;
    t.done = done != 0;
    t.steps = steps;
    items_.push_back(std::move(t));
    tree_.Set(i, priority);
  }
  next_ = next;
  if (!in) throw std::runtime_error(path + ": truncated replay file");
}

}  // namespace ems::learning::rl
