#pragma once

#include <string>
#include <vector>

#include "analysis/run_analysis.h"

namespace ems::analysis {

// Writes out_dir/report.html (one self-contained page: tables, the published-table
// layout, switching timelines and the slow-call timing plots, d3 inlined),
// out_dir/summary.json (SummaryJson) and out_dir/episodes.csv (one row per episode).
// Throws std::runtime_error naming a file that cannot be written or read.
// With two or more systems (`systems`: the runs combined by label, CombineByLabel; by
// default the runs themselves) it adds the success / slow-share frontier over them:
// out_dir/frontier.png, a report section and summary.json "frontier".
void WriteReport(const std::vector<RunAnalysis>& runs, const std::string& out_dir,
                 const std::vector<RunAnalysis>* systems = nullptr);

// The report's pieces, for tests.
std::string ReportHtml(const std::vector<RunAnalysis>& runs, const std::vector<RunAnalysis>* systems = nullptr);
void WriteEpisodesCsv(const std::vector<RunAnalysis>& runs, const std::string& path);
// Per-tick strings of one episode: executed system ('F' fast, 'S' slow, 'U' fused,
// 'H' hold, '.' no command) and gripper ('1' closed, '0' open, '.' no state).
std::string SourceString(const EpisodeTrace& trace, int steps);
std::string GripperString(const EpisodeTrace& trace, int steps);

}  // namespace ems::analysis
