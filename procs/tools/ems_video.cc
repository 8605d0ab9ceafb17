// ems video: an episode's camera views from a run's log as a video, each frame framed
// in the colour of the system that produced the executed action.
#include <cstdio>
#include <filesystem>

#include "analysis/episode_video.h"
#include "analysis/progress_bar.h"
#include "analysis/rerender.h"
#include "logger/episode_log.h"
#include "procs/runtime/flags.h"

namespace {

constexpr const char* kUsage = R"(usage: ems video RUN_DIR|LOG --episode K [--out FILE.mp4] [--scale S] [--fourcc CODE]
                 [--png FILE.png] [--png-frame N] [--rerender]

Episode K is the episode id of the log and the report (1 = first episode). Frames
are the logged views side by side (scale S, default 3), framed green (fast), orange
(slow), purple (fused) or grey (hold), at 20 fps (one frame per control tick).
  --out FILE   default RUN_DIR/episode_K.mp4
  --fourcc     mp4v (default, .mp4), avc1 (.mp4), MJPG (.avi)
  --png FILE   also write one frame as PNG (frame N, default the middle one), decoded
               back from the written video
  --rerender   render the views again from the logged SIM_STATE (the default when the
               log has no images for the episode, e.g. a run without CAMERAS)
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  return ems::procs::RunMain("ems video", [&] {
    procs::Flags flags(argc, argv, kUsage, {"episode", "out", "scale", "fourcc", "png", "png-frame"}, {"rerender"});
    if (flags.positional().size() != 1 || !flags.Has("episode")) {
      std::fputs(kUsage, stderr);
      return 2;
    }
    const std::filesystem::path input = flags.positional()[0];
    const std::filesystem::path log = std::filesystem::is_directory(input) ? input / "log.lcm" : input;
    const std::filesystem::path folder = std::filesystem::is_directory(input) ? input : input.parent_path();
    const int episode_id = flags.GetInt("episode", 1);
    const std::string out = flags.Get("out", (folder / ("episode_" + std::to_string(episode_id) + ".mp4")).string());
    analysis::VideoOptions options;
    options.scale = flags.GetInt("scale", options.scale);
    options.fourcc = flags.Get("fourcc", options.fourcc);
    if (options.scale < 1 || options.scale > 16) throw std::invalid_argument("--scale must be in 1..16");
    logger::LogDispatcher::Progress progress;
    analysis::ProgressBar bar("reading " + log.string());
    progress = [&](int64_t done, int64_t total) { bar.Update(done, total); };
    logger::EpisodeRecordLog episode;
    bool rerender = flags.Has("rerender");
    if (!rerender) {
      logger::ReadEpisodesOptions read;
      read.only_episode_id = episode_id;
      read.progress = progress;
      logger::EpisodeLog episodes = logger::ReadEpisodes(log.string(), read);
      bar.Finish();
      if (episodes.episodes.empty()) {
        throw std::invalid_argument("no episode " + std::to_string(episode_id) + " in " + log.string());
      }
      if (!episodes.summary.complete) {
        std::printf("note: log stops at byte offset %lld of %lld; the episode may be cut short\n",
                    static_cast<long long>(episodes.summary.bytes_read),
                    static_cast<long long>(episodes.summary.file_bytes));
      }
      episode = std::move(episodes.episodes.front());
      if (episode.ticks.empty()) {
        std::printf("note: no logged images for episode %d; rendering them from SIM_STATE\n", episode_id);
        rerender = true;
      }
    }
    if (rerender) {
      episode = analysis::RerenderEpisode(log.string(), episode_id, {}, progress);
      bar.Finish();
    }
    const analysis::VideoResult result =
        analysis::WriteEpisodeVideo(episode, out, options, flags.Get("png", ""), flags.GetInt("png-frame", -1));
    std::printf("wrote %s: episode %d (%s seed %lld, %s), %d frames %dx%d, %zu ticks without all parts skipped\n",
                out.c_str(), episode_id, episode.task.c_str(), static_cast<long long>(episode.seed),
                episode.ended ? episode.reason.c_str() : "not ended", result.frames, result.width, result.height,
                episode.incomplete_ticks.size());
    if (flags.Has("png")) std::printf("wrote %s\n", flags.Get("png", "").c_str());
    return 0;
  });
}
