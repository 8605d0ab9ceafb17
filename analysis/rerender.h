#pragma once

#include <cstdint>
#include <string>

#include "logger/episode_log.h"
#include "sim/renderer.h"

namespace ems::analysis {

// One episode of a log whose images were not logged, with its views rendered again
// from the logged SIM_STATE of each executed tick (the state the renderer process
// would have rendered for that tick), the task's own model (sim::World of the logged
// task) and `config`'s cameras. Ticks without a logged state or command are listed in
// incomplete_ticks. Throws std::invalid_argument when the episode or its task is not
// in the log or not registered, or a state does not fit the task's model.
logger::EpisodeRecordLog RerenderEpisode(const std::string& log_path, int64_t episode_id,
                                         const sim::RenderConfig& config = {},
                                         const logger::LogDispatcher::Progress& progress = {});

}  // namespace ems::analysis
