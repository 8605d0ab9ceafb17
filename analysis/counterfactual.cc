#include "analysis/counterfactual.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <utility>

#include "lcmtypes/convert.h"

namespace ems::analysis {

learning::SwitcherConfig ResolveSwitcherSpec(const std::string& spec, const learning::SwitcherConfig& base) {
  namespace fs = std::filesystem;
  learning::SwitcherConfig config = base;
  if (!fs::is_directory(spec)) {
    config.kind = spec;
    return config;
  }
  const fs::path manifest_path = fs::path(spec) / "manifest.json";
  std::ifstream in(manifest_path);
  if (!in) throw std::invalid_argument("switcher model folder '" + spec + "' has no manifest.json");
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    throw std::invalid_argument(manifest_path.string() + ": " + error.what());
  }
  const std::string kind = manifest.value("kind", manifest.value("algorithm", std::string()));
  if (kind.empty()) throw std::invalid_argument(manifest_path.string() + ": no \"algorithm\" or \"kind\" field");
  config.kind = kind;
  config.model_dir = spec;
  return config;
}

CounterfactualReport ReplaySwitcher(const RunLog& log, learning::Switcher& switcher) {
  CounterfactualReport report;
  report.algorithm = switcher.algorithm();
  for (const EpisodeTrace& trace : log.episodes) {
    switcher.StartEpisode();
    for (const BoundaryRecord& boundary : trace.boundaries) {
      // The switcher process decides on the boundary tick's state, or after a wait on
      // the newest one it has.
      auto state = trace.states.upper_bound(boundary.tick);
      if (state == trace.states.begin()) {
        ++report.skipped_no_state;
        continue;
      }
      --state;
      learning::SwitchInput input;
      input.decision_id = boundary.decision_id;
      input.tick = boundary.tick;
      input.max_steps = trace.max_steps;
      input.episode_seed = trace.seed;  // as the switcher process has them from TASK
      input.task_index = trace.task_index;
      input.previous_system = boundary.previous_system;
      input.SetArms(ArmsOf(state->second));
      const learning::SwitchOutput output = switcher.Decide(input);
      CounterfactualDecision d;
      d.episode_id = trace.episode_id;
      d.decision_id = boundary.decision_id;
      d.tick = boundary.tick;
      d.replayed_system = output.system;
      d.q_values = output.q_values;
      d.state_at_tick = state->first == boundary.tick;
      const auto logged = trace.decisions.find(boundary.decision_id);
      if (logged != trace.decisions.end()) {
        d.logged_system = logged->second.system;
        d.logged_q_values = logged->second.q_values;
        ++report.compared;
        report.differ += d.logged_system != d.replayed_system;
        report.logged_slow += d.logged_system == learning::kSystemSlow;
      }
      ++report.boundaries;
      report.replayed_slow += d.replayed_system == learning::kSystemSlow;
      report.decisions.push_back(std::move(d));
    }
  }
  return report;
}

nlohmann::json ToJson(const CounterfactualReport& r) {
  nlohmann::json out = {{"algorithm", r.algorithm},
                        {"boundaries", r.boundaries},
                        {"compared", r.compared},
                        {"differ", r.differ},
                        {"skipped_no_state", r.skipped_no_state},
                        {"logged_slow", r.logged_slow},
                        {"replayed_slow", r.replayed_slow},
                        {"decisions", nlohmann::json::array()}};
  for (const CounterfactualDecision& d : r.decisions) {
    out["decisions"].push_back({{"episode_id", d.episode_id},
                                {"decision_id", d.decision_id},
                                {"tick", d.tick},
                                {"logged_system", d.logged_system},
                                {"replayed_system", d.replayed_system},
                                {"q_values", d.q_values},
                                {"logged_q_values", d.logged_q_values},
                                {"state_at_tick", d.state_at_tick}});
  }
  return out;
}

}  // namespace ems::analysis
