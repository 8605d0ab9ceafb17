#include "analysis/log_metrics.h"

#include "analysis/failure_class.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ems::analysis {

namespace {

int StepsOf(const EpisodeTrace& trace) {
  if (trace.ended) return trace.steps;
  return trace.commands.empty() ? 1 : trace.commands.rbegin()->first + 1;
}

double Mean(double sum, int count) { return count > 0 ? sum / count : 0.0; }

std::string Text(double value) {
  std::ostringstream out;
  out.precision(9);
  out << value;
  return out.str();
}

}  // namespace

namespace {

// Executed actions per source (and idle ticks, holds), and the chunks' actions that never
// ran under their own decision.
void CountCommands(const EpisodeTrace& trace, EpisodeMetrics* m) {
  EpisodeRecord& r = m->record;
  DroppedActionTally dropped;
  for (const ChunkRecord& chunk : trace.chunks) {
    dropped.OnChunk(chunk.decision_id, chunk.source == kSourceSlow, chunk.num_executable);
  }
  for (const auto& [tick, command] : trace.commands) {
    if (command.source == kSourceSlow || command.source == kSourceFast || command.source == kSourceFused) {
      dropped.OnExecuted(command.decision_id);
    }
    switch (command.source) {
      case kSourceSlow:
        ++r.n_slow_actions;
        break;
      case kSourceFast:
        ++r.n_fast_actions;
        break;
      case kSourceFused:
        ++r.n_fused_actions;
        break;
      case kSourceWait:
        ++r.idle_ticks;
        break;
      default:
        ++m->holds;
        break;
    }
  }
  r.dropped_actions = dropped.Count();
}

// Calls, inference time and executable actions per system.
void CountChunks(const EpisodeTrace& trace, EpisodeMetrics* m) {
  EpisodeRecord& r = m->record;
  for (const ChunkRecord& chunk : trace.chunks) {
    const double latency_s = chunk.inference_us * 1e-6;
    if (chunk.source == kSourceSlow) {
      ++r.slow_calls;
      r.inference_s_slow += latency_s;
      m->executable_slow += chunk.num_executable;
      m->latency_ms_slow.push_back(chunk.inference_us * 1e-3);
    } else {
      ++r.fast_calls;
      r.inference_s_fast += latency_s;
      m->executable_fast += chunk.num_executable;
      m->latency_ms_fast.push_back(chunk.inference_us * 1e-3);
    }
  }
}

// Lockstep: the wall time from a boundary's first request to the next command, as the
// runner measures it, on the logger's receive times.
double LockstepWaitS(const EpisodeTrace& trace) {
  struct Mark {
    int64_t log_us;
    bool boundary;
  };
  std::vector<Mark> marks;
  for (const BoundaryRecord& b : trace.boundaries) marks.push_back({b.log_us, true});
  for (const auto& [tick, command] : trace.commands) marks.push_back({command.log_us, false});
  std::stable_sort(marks.begin(), marks.end(), [](const Mark& a, const Mark& b) { return a.log_us < b.log_us; });
  double wait_s = 0;
  int64_t open_us = -1;
  for (const Mark& mark : marks) {
    if (mark.boundary) {
      open_us = mark.log_us;
    } else if (open_us >= 0) {
      wait_s += (mark.log_us - open_us) * 1e-6;
      open_us = -1;
    }
  }
  return wait_s;
}

}  // namespace

EpisodeMetrics MeasureEpisode(const EpisodeTrace& trace, const std::string& clock, bool stalled) {
  if (clock != "lockstep" && clock != "realtime") throw std::invalid_argument("unknown clock '" + clock + "'");
  EpisodeMetrics m;
  m.episode_id = trace.episode_id;
  m.suite = trace.suite;
  m.complete = trace.ended || stalled;
  EpisodeRecord& r = m.record;
  r.task = trace.task;
  r.seed = trace.seed;
  CountCommands(trace, &m);
  CountChunks(trace, &m);
  for (const BoundaryRecord& boundary : trace.boundaries) m.rerequests += boundary.requests > 1;
  // The runner: a failed episode in which the arm was held is a fault; a stalled one is
  // ended by the runner as a fault at the last commanded tick.
  if (trace.ended) {
    r.success = trace.success;
    r.reason = !trace.success && m.holds > 0 ? "fault" : trace.reason;
  } else {
    r.success = false;
    r.reason = stalled ? "fault" : "incomplete";
  }
  r.steps = StepsOf(trace);
  if (trace.start_log_us >= 0 && trace.end_log_us >= trace.start_log_us) {
    m.wall_s = (trace.end_log_us - trace.start_log_us) * 1e-6;
  }
  if (clock == "lockstep") {
    r.completion_s = r.steps * kControlPeriodS;
    r.wait_s = LockstepWaitS(trace);
  } else {
    r.completion_s = m.wall_s;
    const long long idle = std::max<long long>(0, r.steps - static_cast<long long>(trace.commands.size()));
    r.wait_s = idle * kControlPeriodS;
  }
  return m;
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) throw std::invalid_argument("Percentile of an empty set");
  if (!(q >= 0 && q <= 100)) throw std::invalid_argument("Percentile: q must be in [0, 100], got " + Text(q));
  std::sort(values.begin(), values.end());
  const double rank = q / 100.0 * (values.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(rank));
  const size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (rank - below) * (values[above] - values[below]);
}

LatencyStats Latency(const std::vector<double>& latency_ms) {
  LatencyStats stats;
  stats.calls = static_cast<long long>(latency_ms.size());
  if (latency_ms.empty()) return stats;
  stats.p50_ms = Percentile(latency_ms, 50);
  stats.p90_ms = Percentile(latency_ms, 90);
  stats.p99_ms = Percentile(latency_ms, 99);
  double sum = 0;
  for (double value : latency_ms) sum += value;
  stats.mean_ms = sum / latency_ms.size();
  return stats;
}

GroupMetrics Aggregate(const std::vector<const EpisodeMetrics*>& episodes, const std::string& clock) {
  GroupMetrics g;
  std::vector<EpisodeRecord> records;
  std::vector<double> slow_ms, fast_ms;
  double steps = 0, wall_s = 0, inference_slow_s = 0, inference_fast_s = 0;
  long long executable_slow = 0, executable_fast = 0, slow_calls = 0, fast_calls = 0;
  for (const EpisodeMetrics* e : episodes) {
    records.push_back(e->record);
    g.successes += e->record.success;
    g.n_slow += e->record.n_slow_actions;
    g.n_fast += e->record.n_fast_actions;
    g.n_fused += e->record.n_fused_actions;
    g.holds += e->holds;
    g.total_wait_s += e->record.wait_s;
    g.idle_ticks += e->record.idle_ticks;
    g.dropped_actions += e->record.dropped_actions;
    steps += e->record.steps;
    wall_s += e->wall_s;
    inference_slow_s += e->record.inference_s_slow;
    inference_fast_s += e->record.inference_s_fast;
    executable_slow += e->executable_slow;
    executable_fast += e->executable_fast;
    slow_calls += e->record.slow_calls;
    fast_calls += e->record.fast_calls;
    slow_ms.insert(slow_ms.end(), e->latency_ms_slow.begin(), e->latency_ms_slow.end());
    fast_ms.insert(fast_ms.end(), e->latency_ms_fast.begin(), e->latency_ms_fast.end());
    if (!e->failure_class.empty() && e->failure_class != "success") ++g.failure_classes[e->failure_class];
  }
  for (const std::string& name : FailureClasses()) g.failure_classes.emplace(name, 0);
  g.trials = static_cast<int>(episodes.size());
  g.wilson95 = WilsonInterval(g.successes, g.trials);
  const RunSummary summary = Summarize(records, clock);  // the runner's definitions
  g.success_rate = summary.success_rate;
  if (std::isfinite(summary.rho_sw)) g.rho_sw = summary.rho_sw;
  g.f_action_measured_hz = summary.f_action_hz;
  g.mean_completion_s = summary.mean_completion_s;
  g.mean_success_completion_s = summary.mean_success_completion_s;
  const double inference_s = inference_slow_s + inference_fast_s;
  g.f_action_chunk_hz = inference_s > 0 ? (executable_slow + executable_fast) / inference_s : 0;
  g.f_action_chunk_slow_hz = inference_slow_s > 0 ? executable_slow / inference_slow_s : 0;
  g.f_action_chunk_fast_hz = inference_fast_s > 0 ? executable_fast / inference_fast_s : 0;
  g.mean_steps = Mean(steps, g.trials);
  g.mean_wall_s = Mean(wall_s, g.trials);
  g.mean_wait_s = Mean(g.total_wait_s, g.trials);
  g.mean_idle_ticks = Mean(static_cast<double>(g.idle_ticks), g.trials);
  g.mean_dropped_actions = Mean(static_cast<double>(g.dropped_actions), g.trials);
  g.slow_calls_per_episode = Mean(slow_calls, g.trials);
  g.fast_calls_per_episode = Mean(fast_calls, g.trials);
  g.latency_slow = Latency(slow_ms);
  g.latency_fast = Latency(fast_ms);
  return g;
}

namespace {
nlohmann::json ToJson(const LatencyStats& s) {
  return {{"calls", s.calls}, {"p50_ms", s.p50_ms}, {"p90_ms", s.p90_ms}, {"p99_ms", s.p99_ms}, {"mean_ms", s.mean_ms}};
}
}  // namespace

nlohmann::json ToJson(const GroupMetrics& g) {
  return {{"trials", g.trials},
          {"successes", g.successes},
          {"success_rate", g.success_rate},
          {"wilson95", {g.wilson95.low, g.wilson95.high}},
          {"n_slow_actions", g.n_slow},
          {"n_fast_actions", g.n_fast},
          {"n_fused_actions", g.n_fused},
          {"holds", g.holds},
          {"rho_sw", g.rho_sw ? nlohmann::json(*g.rho_sw) : nlohmann::json(nullptr)},
          {"f_action_measured_hz", g.f_action_measured_hz},
          {"f_action_chunk_hz", g.f_action_chunk_hz},
          {"f_action_chunk_slow_hz", g.f_action_chunk_slow_hz},
          {"f_action_chunk_fast_hz", g.f_action_chunk_fast_hz},
          {"mean_steps", g.mean_steps},
          {"mean_completion_s", g.mean_completion_s},
          {"mean_success_completion_s", g.mean_success_completion_s},
          {"mean_wall_s", g.mean_wall_s},
          {"mean_wait_s", g.mean_wait_s},
          {"total_wait_s", g.total_wait_s},
          {"idle_ticks", g.idle_ticks},
          {"mean_idle_ticks", g.mean_idle_ticks},
          {"dropped_actions", g.dropped_actions},
          {"mean_dropped_actions", g.mean_dropped_actions},
          {"slow_calls_per_episode", g.slow_calls_per_episode},
          {"fast_calls_per_episode", g.fast_calls_per_episode},
          {"latency_slow", ToJson(g.latency_slow)},
          {"latency_fast", ToJson(g.latency_fast)},
          {"failure_classes", g.failure_classes}};
}

std::vector<Mismatch> CompareWithResults(const std::vector<EpisodeMetrics>& measured,
                                         const std::vector<EpisodeRecord>& recorded, const std::string& clock) {
  std::vector<Mismatch> mismatches;
  const size_t n = std::max(measured.size(), recorded.size());
  for (size_t i = 0; i < n; ++i) {
    const int64_t id = static_cast<int64_t>(i) + 1;
    if (i >= measured.size()) {
      mismatches.push_back({id, "episode", "missing from the log", recorded[i].task});
      continue;
    }
    if (i >= recorded.size()) {
      mismatches.push_back({id, "episode", measured[i].record.task, "missing from results.json"});
      continue;
    }
    const EpisodeRecord& a = measured[i].record;
    const EpisodeRecord& b = recorded[i];
    auto exact = [&](const std::string& field, const auto& x, const auto& y) {
      if (!(x == y)) {
        std::ostringstream lx, ly;
        lx << x;
        ly << y;
        mismatches.push_back({id, field, lx.str(), ly.str()});
      }
    };
    auto close = [&](const std::string& field, double x, double y, double tolerance, bool timing = false) {
      if (std::abs(x - y) > tolerance) mismatches.push_back({id, field, Text(x), Text(y), timing});
    };
    exact("task", a.task, b.task);
    exact("seed", a.seed, b.seed);
    exact("success", a.success, b.success);
    exact("reason", a.reason, b.reason);
    exact("steps", a.steps, b.steps);
    exact("n_slow_actions", a.n_slow_actions, b.n_slow_actions);
    exact("n_fast_actions", a.n_fast_actions, b.n_fast_actions);
    exact("n_fused_actions", a.n_fused_actions, b.n_fused_actions);
    exact("idle_ticks", a.idle_ticks, b.idle_ticks);
    exact("dropped_actions", a.dropped_actions, b.dropped_actions);
    exact("slow_calls", a.slow_calls, b.slow_calls);
    exact("fast_calls", a.fast_calls, b.fast_calls);
    close("inference_s_slow", a.inference_s_slow, b.inference_s_slow, 1e-6);
    close("inference_s_fast", a.inference_s_fast, b.inference_s_fast, 1e-6);
    const bool lockstep = clock == "lockstep";
    close("completion_s", a.completion_s, b.completion_s, lockstep ? 1e-9 : 0.1, !lockstep);
    const double boundaries = static_cast<double>(a.slow_calls + a.fast_calls);
    close("wait_s", a.wait_s, b.wait_s, lockstep ? 0.002 * boundaries + 0.05 * std::abs(b.wait_s) : 1e-9, lockstep);
  }
  return mismatches;
}

const std::vector<std::string>& TaskPhases() {
  static const std::vector<std::string> phases = {"start",   "approach", "grasp",  "transport",
                                                  "release", "regrasp",  "retreat"};
  return phases;
}

std::vector<std::string> PhaseOfTicks(const EpisodeTrace& trace, int steps) {
  constexpr int kStartTicks = 10, kWindow = 5;
  // Gripper closed per tick (a tick without a logged state keeps the previous one).
  std::vector<bool> closed(std::max(0, steps), false);
  bool last = false;
  for (int tick = 0; tick < steps; ++tick) {
    const auto state = trace.states.find(tick);
    if (state != trace.states.end() && !state->second.gripper_closed.empty()) last = state->second.gripper_closed[0];
    closed[tick] = last;
  }
  std::vector<int> grasps, releases;
  for (int tick = 1; tick < steps; ++tick) {
    if (closed[tick] && !closed[tick - 1]) grasps.push_back(tick);
    if (!closed[tick] && closed[tick - 1]) releases.push_back(tick);
  }
  auto near = [](const std::vector<int>& events, int tick) {
    for (int event : events) {
      if (std::abs(tick - event) <= kWindow) return true;
    }
    return false;
  };
  std::vector<std::string> phases(std::max(0, steps));
  for (int tick = 0; tick < steps; ++tick) {
    const auto grasps_before = std::count_if(grasps.begin(), grasps.end(), [&](int g) { return g <= tick; });
    const bool grasp_later = std::any_of(grasps.begin(), grasps.end(), [&](int g) { return g > tick; });
    if (tick < kStartTicks)
      phases[tick] = "start";
    else if (near(grasps, tick))
      phases[tick] = "grasp";
    else if (near(releases, tick))
      phases[tick] = "release";
    else if (closed[tick])
      phases[tick] = "transport";
    else if (grasps_before == 0)
      phases[tick] = "approach";
    else
      phases[tick] = grasp_later ? "regrasp" : "retreat";
  }
  return phases;
}

SlowCallTiming TimeSlowCalls(const std::vector<const EpisodeTrace*>& traces, int bins) {
  if (bins < 1) throw std::invalid_argument("TimeSlowCalls: bins must be >= 1");
  SlowCallTiming t;
  for (const std::string& phase : TaskPhases()) t.calls_by_phase[phase] = t.ticks_by_phase[phase] = 0;
  t.calls_by_time.assign(bins, 0);
  t.executed_by_time.assign(bins, 0);
  t.slow_executed_by_time.assign(bins, 0);
  auto bin_of = [bins](int tick, int steps) {
    const int bin = static_cast<int>(static_cast<double>(tick) / std::max(1, steps) * bins);
    return std::clamp(bin, 0, bins - 1);
  };
  for (const EpisodeTrace* trace : traces) {
    const int steps = StepsOf(*trace);
    const std::vector<std::string> phases = PhaseOfTicks(*trace, steps);
    for (const std::string& phase : phases) ++t.ticks_by_phase[phase];
    for (const ChunkRecord& chunk : trace->chunks) {
      if (chunk.source != kSourceSlow) continue;
      ++t.calls_by_time[bin_of(chunk.observation_tick, steps)];
      if (chunk.observation_tick >= 0 && chunk.observation_tick < steps)
        ++t.calls_by_phase[phases[chunk.observation_tick]];
      const auto state = trace->states.find(chunk.observation_tick);
      if (state == trace->states.end()) continue;
      if (state->second.gripper_closed.at(0))
        ++t.calls_gripper_closed;
      else
        ++t.calls_gripper_open;
    }
    for (const auto& [tick, command] : trace->commands) {
      if (command.source == kSourceHold) continue;
      ++t.executed_by_time[bin_of(tick, steps)];
      t.slow_executed_by_time[bin_of(tick, steps)] += command.source == kSourceSlow;
    }
    for (const auto& [tick, state] : trace->states) {
      if (tick >= steps) continue;
      if (state.gripper_closed.at(0))
        ++t.ticks_gripper_closed;
      else
        ++t.ticks_gripper_open;
    }
  }
  return t;
}

nlohmann::json ToJson(const SlowCallTiming& t) {
  return {{"slow_calls_by_normalised_time", t.calls_by_time},
          {"executed_by_normalised_time", t.executed_by_time},
          {"slow_executed_by_normalised_time", t.slow_executed_by_time},
          {"slow_calls_gripper_open", t.calls_gripper_open},
          {"slow_calls_gripper_closed", t.calls_gripper_closed},
          {"ticks_gripper_open", t.ticks_gripper_open},
          {"ticks_gripper_closed", t.ticks_gripper_closed},
          {"slow_calls_by_phase", t.calls_by_phase},
          {"ticks_by_phase", t.ticks_by_phase}};
}

}  // namespace ems::analysis
