// ems replay: re-publishes a run's log on an LCM URL (deterministic order and
// content, timing scaled), or replays its decision boundaries to another switcher
// (counterfactual) and reports where the decisions differ.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "analysis/counterfactual.h"
#include "analysis/progress_bar.h"
#include "analysis/run_log.h"
#include "logger/log_replayer.h"
#include "procs/runtime/flags.h"
#include "lcmtypes/convert.h"

namespace {

constexpr const char* kUsage = R"(usage: ems replay LOG|RUN_DIR [--speed X] [--lcm-url URL] [--channels A,B] [--stock]
       ems replay LOG|RUN_DIR --switcher MODEL_DIR|KIND [--every-k K] [--slow-chunk N] [--json FILE]

Re-publish: every event of the log in log order, byte for byte, spaced by the logged
receive times / X (default 1; 0 = as fast as possible), on URL (default
udpm://239.255.76.67:7667?ttl=0: packets stay on this machine). A run's bus logs
(log.CAMERAS.lcm beside log.lcm) are merged in and replayed on the same URL. --stock
runs the stock lcm-logplayer instead (same speed and URL; no truncation report; the
one file given, so log.lcm without the CAMERAS bus).

Counterfactual (nothing is published): each logged decision boundary, with the logged
robot state of its tick, is given to the switcher MODEL_DIR (a trained switcher folder
with manifest.json) or KIND (a registered kind: always-fast, always-slow, every-k);
prints where its decisions differ from the logged ones, with its predicted values.
Open loop: after the first difference the logged states are not the ones the replayed
switcher would have reached.
)";

constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

const char* SystemName(int system) { return system == 1 ? "slow" : system == 0 ? "fast" : "none"; }

std::string Values(const std::vector<float>& values) {
  std::string text = "[";
  char number[32];
  for (size_t i = 0; i < values.size(); ++i) {
    std::snprintf(number, sizeof(number), "%s%.3f", i ? ", " : "", values[i]);
    text += number;
  }
  return text + "]";
}

int Counterfactual(const std::string& log_path, const ems::procs::Flags& flags) {
  using namespace ems;
  learning::SwitcherConfig base;
  base.every_k = flags.GetInt("every-k", base.every_k);
  base.slow_chunk_length = flags.GetInt("slow-chunk", base.slow_chunk_length);
  const learning::SwitcherConfig config = analysis::ResolveSwitcherSpec(flags.Get("switcher", ""), base);
  std::unique_ptr<learning::Switcher> switcher = learning::MakeSwitcher(config);
  analysis::ProgressBar bar("reading " + log_path);
  const analysis::RunLog log = analysis::ReadRunLog(log_path, [&](int64_t d, int64_t t) { bar.Update(d, t); });
  bar.Finish();
  const analysis::CounterfactualReport report = analysis::ReplaySwitcher(log, *switcher);
  std::printf("%-8s %-8s %-6s %-7s %-9s %s\n", "episode", "decision", "tick", "logged", "replayed", "replayed values");
  for (const analysis::CounterfactualDecision& d : report.decisions) {
    if (d.logged_system == d.replayed_system) continue;
    std::printf("%-8lld %-8lld %-6d %-7s %-9s %s%s\n", static_cast<long long>(d.episode_id),
                static_cast<long long>(d.decision_id), d.tick, SystemName(d.logged_system),
                SystemName(d.replayed_system), Values(d.q_values).c_str(), d.state_at_tick ? "" : " (earlier state)");
  }
  std::printf(
      "\n%s vs the log: %lld boundaries, %lld compared, %lld differ (%.1f %%); slow chosen: logged %lld, "
      "replayed %lld%s\n",
      report.algorithm.c_str(), report.boundaries, report.compared, report.differ,
      report.compared ? 100.0 * report.differ / report.compared : 0.0, report.logged_slow, report.replayed_slow,
      report.skipped_no_state ? (", " + std::to_string(report.skipped_no_state) + " without a state skipped").c_str()
                              : "");
  if (!log.read.summary.complete) {
    std::printf("note: log stops at byte offset %lld of %lld\n", static_cast<long long>(log.read.summary.bytes_read),
                static_cast<long long>(log.read.summary.file_bytes));
  }
  if (flags.Has("json")) {
    std::ofstream out(flags.Get("json", ""));
    out << analysis::ToJson(report).dump(2) << '\n';
    if (!out) throw std::runtime_error("cannot write " + flags.Get("json", ""));
  }
  return 0;
}

int Republish(const std::string& log_path, const ems::procs::Flags& flags) {
  using namespace ems;
  const double speed = flags.GetDouble("speed", 1.0);
  if (speed < 0) throw std::invalid_argument("--speed must be >= 0");
  const std::string url = flags.Get("lcm-url", kDefaultUrl);
  if (flags.Has("stock")) {
    if (flags.Has("channels")) throw std::invalid_argument("--channels is not supported with --stock");
    // lcm-logplayer has no as-fast-as-possible mode; a large factor comes close.
    const std::string speed_arg = "--speed=" + std::to_string(speed > 0 ? speed : 1e6);
    const std::string url_arg = "--lcm-url=" + url;
    execlp("lcm-logplayer", "lcm-logplayer", speed_arg.c_str(), url_arg.c_str(), log_path.c_str(), nullptr);
    throw std::runtime_error("cannot run lcm-logplayer (Debian package liblcm-bin)");
  }
  logger::ReplayOptions options;
  options.speed = speed;
  for (const std::string& channel : flags.GetList("channels", {})) options.channels.insert(channel);
  lcm::LCM lcm(url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM on '" + url + "' (multicast route? see ./ems)");
  logger::LcmLogReader reader(log_path);
  analysis::ProgressBar bar("replaying " + log_path);
  const logger::ReplayReport report =
      logger::ReplayLog(reader, lcm, options, [&](int64_t d, int64_t t) { bar.Update(d, t); });
  bar.Finish();
  long long total = 0;
  for (const auto& [channel, count] : report.published) total += count;
  std::printf("published %lld events on %s (%zu channels), %lld failed\n", total, url.c_str(), report.published.size(),
              static_cast<long long>(report.failed));
  for (const auto& [channel, count] : report.published)
    std::printf("  %-16s %lld\n", channel.c_str(), static_cast<long long>(count));
  if (!report.summary.complete) {
    std::printf("note: log stops at byte offset %lld of %lld; the rest was not replayed\n",
                static_cast<long long>(report.summary.bytes_read), static_cast<long long>(report.summary.file_bytes));
  }
  return report.failed == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  return ems::procs::RunMain("ems replay", [&] {
    ems::procs::Flags flags(argc, argv, kUsage,
                            {"speed", "lcm-url", "channels", "switcher", "every-k", "slow-chunk", "json"}, {"stock"});
    if (flags.positional().size() != 1) {
      std::fputs(kUsage, stderr);
      return 2;
    }
    std::filesystem::path log = flags.positional()[0];
    if (std::filesystem::is_directory(log)) log /= "log.lcm";
    return flags.Has("switcher") ? Counterfactual(log.string(), flags) : Republish(log.string(), flags);
  });
}
