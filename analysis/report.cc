#include "analysis/report.h"

#include <csv.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "analysis/failure_class.h"
#include "analysis/frontier.h"

namespace ems::analysis {

namespace {

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

std::string Percent(double fraction) { return Format("%.1f", 100 * fraction); }
std::string Rho(const std::optional<double>& rho) { return rho ? Format("%.3f", *rho) : "&mdash;"; }

std::string Percentiles(const LatencyStats& s) {
  if (s.calls == 0) return "&mdash;";
  return Format("%.2f", s.p50_ms) + " / " + Format("%.2f", s.p90_ms) + " / " + Format("%.2f", s.p99_ms);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path + " (Debian package libjs-d3)");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// JSON inside <script>: "</" would end the element.
std::string ScriptJson(const nlohmann::json& json) {
  std::string text = json.dump();
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/')
      out += "<\\";
    else
      out += text[i];
  }
  return out;
}

void GroupRow(std::ostringstream& html, const std::string& name, const GroupMetrics& g) {
  html << "<tr><td>" << Escape(name) << "</td><td>" << g.successes << "/" << g.trials << "</td><td>"
       << Percent(g.success_rate) << "</td><td>[" << Percent(g.wilson95.low) << ", " << Percent(g.wilson95.high)
       << "]</td><td>" << Rho(g.rho_sw) << "</td><td>" << g.n_slow << " / " << g.n_fast << " / " << g.n_fused
       << "</td><td>" << Format("%.1f", g.f_action_measured_hz) << "</td><td>" << Format("%.1f", g.f_action_chunk_hz)
       << "</td><td>" << Format("%.1f", g.mean_steps) << "</td><td>" << Format("%.2f", g.mean_completion_s)
       << "</td><td>" << Format("%.2f", g.mean_success_completion_s) << "</td><td>" << Format("%.2f", g.mean_wall_s)
       << "</td><td>" << Percentiles(g.latency_slow) << "</td><td>" << Percentiles(g.latency_fast) << "</td><td>"
       << Format("%.3f", g.mean_wait_s) << "</td><td>" << Format("%.1f", g.mean_idle_ticks) << "</td><td>"
       << Format("%.1f", g.mean_dropped_actions) << "</td><td>" << Format("%.2f", g.slow_calls_per_episode)
       << "</td></tr>\n";
}

const char* kGroupHeader =
    "<tr><th></th><th>successes</th><th>S.R. %</th><th>95 % Wilson</th><th>&rho;<sub>sw</sub></th>"
    "<th>actions slow / fast / fused</th><th>f<sub>action</sub> measured (Hz)</th>"
    "<th>f<sub>action</sub> = N<sub>chunk</sub>&times;f<sub>infer</sub> (Hz)</th><th>mean steps</th>"
    "<th>completion (s)</th><th>completion of successes (s)</th><th>wall (s)</th><th>slow latency p50/p90/p99 (ms)</th>"
    "<th>fast latency p50/p90/p99 (ms)</th><th>empty-queue wait (s/episode)</th><th>idle ticks / episode</th>"
    "<th>dropped actions / episode</th><th>slow calls / episode</th></tr>\n";

const char* kStyle = R"(
body{font-family:system-ui,sans-serif;margin:24px;color:#222;max-width:1400px}
h1{font-size:22px}h2{font-size:18px;margin-top:32px;border-bottom:1px solid #ccc}h3{font-size:15px}
table{border-collapse:collapse;font-size:12px;margin:8px 0}
td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}td:first-child,th:first-child{text-align:left}
th{background:#f3f3f3}.ok{color:#1a7f37}.bad{color:#c62828;font-weight:bold}.note{color:#8a6d00}
.legend span{display:inline-block;width:12px;height:12px;margin:0 4px 0 12px;vertical-align:middle}
.timeline text{font-size:10px}.axis path,.axis line{fill:none;stroke:#888}.axis text{font-size:10px}
)";

// The plots: d3 v3 (Debian libjs-d3) over the EMS data object.
const char* kScript = R"JS(
(function(){
var colours={F:'#2e9d44',S:'#f08c00',U:'#7b3fd1',H:'#9e9e9e',W:'#f5d9a8','.':'#ffffff'};
function segments(text){var out=[],start=0;for(var i=1;i<=text.length;i++){if(i==text.length||text[i]!=text[start]){out.push({from:start,to:i,c:text[start]});start=i;}}return out;}
EMS.runs.forEach(function(run,ri){
  var box=d3.select('#timelines-'+ri);
  var maxSteps=d3.max(run.timelines,function(e){return e.steps;})||1;
  var width=1000,left=230,right=20,rowH=26,scale=d3.scale.linear().domain([0,maxSteps]).range([left,width-right]);
  var svg=box.append('svg').attr('class','timeline').attr('width',width).attr('height',run.timelines.length*rowH+30);
  svg.append('g').attr('class','axis').attr('transform','translate(0,'+(run.timelines.length*rowH+4)+')')
     .call(d3.svg.axis().scale(scale).orient('bottom').ticks(10));
  svg.append('text').attr('x',width-right).attr('y',run.timelines.length*rowH+28).attr('text-anchor','end').text('control tick (50 ms)');
  run.timelines.forEach(function(e,i){
    var g=svg.append('g').attr('transform','translate(0,'+(i*rowH)+')');
    g.append('text').attr('x',0).attr('y',11).text('#'+e.id+' '+e.task+' s'+e.seed+(e.success?' \u2713':' \u2717 '+e.reason+(e.failure&&e.failure!='fault'?' ('+e.failure.replace(/_/g,' ')+')':'')))
      .style('fill',e.success?'#222':'#c62828');
    segments(e.src).forEach(function(s){g.append('rect').attr('x',scale(s.from)).attr('y',2).attr('height',11)
      .attr('width',Math.max(0.5,scale(s.to)-scale(s.from))).style('fill',colours[s.c]||'#000')
      .append('title').text(({F:'fast',S:'slow',U:'fused',H:'hold',W:'idle (modelled inference pending)','.':'no command'})[s.c]+' ticks '+s.from+'-'+(s.to-1));});
    segments(e.grip).forEach(function(s){if(s.c!='1')return;g.append('rect').attr('x',scale(s.from)).attr('y',15).attr('height',4)
      .attr('width',scale(s.to)-scale(s.from)).style('fill','#455a64').append('title').text('gripper closed');});
    e.boundaries.forEach(function(b){g.append('line').attr('x1',scale(b[0])).attr('x2',scale(b[0])).attr('y1',13).attr('y2',22)
      .style('stroke',b[2]>1?'#c62828':(b[1]==1?'#f08c00':'#2e9d44')).style('stroke-width',b[2]>1?2:0.7)
      .append('title').text('boundary tick '+b[0]+(b[1]==1?' -> slow':' -> fast')+(b[2]>1?' ('+b[2]+' requests)':''));});
    g.append('text').attr('x',scale(e.steps)+3).attr('y',12).text(e.reason=='success'?'end':e.reason).style('fill','#555');
  });
  var t=run.timing,bins=t.slow_calls_by_normalised_time.length;
  var pw=460,ph=180,pl=40,pb=30;
  function bars(id,values,label,colour,fmt){
    var svg=d3.select('#'+id+'-'+ri).append('svg').attr('width',pw).attr('height',ph);
    var x=d3.scale.ordinal().domain(d3.range(values.length)).rangeBands([pl,pw-10],0.1);
    var y=d3.scale.linear().domain([0,d3.max(values)||1]).range([ph-pb,10]);
    svg.selectAll('rect').data(values).enter().append('rect').attr('x',function(d,i){return x(i);}).attr('width',x.rangeBand())
      .attr('y',function(d){return y(d);}).attr('height',function(d){return ph-pb-y(d);}).style('fill',colour)
      .append('title').text(function(d,i){return label(i)+': '+fmt(d);});
    svg.append('g').attr('class','axis').attr('transform','translate('+pl+',0)').call(d3.svg.axis().scale(y).orient('left').ticks(5));
    svg.append('g').attr('class','axis').attr('transform','translate(0,'+(ph-pb)+')')
      .call(d3.svg.axis().scale(x).orient('bottom').tickFormat(function(i){return label(i);}));
  }
  function binLabel(i){return (i/bins).toFixed(1);}
  bars('slowcalls',t.slow_calls_by_normalised_time,binLabel,'#f08c00',function(d){return d+' slow calls';});
  bars('slowshare',t.executed_by_normalised_time.map(function(n,i){return n?t.slow_executed_by_normalised_time[i]/n:0;}),
       binLabel,'#f08c00',function(d){return (100*d).toFixed(1)+' % slow';});
  var open=t.ticks_gripper_open?100*t.slow_calls_gripper_open/t.ticks_gripper_open:0;
  var closed=t.ticks_gripper_closed?100*t.slow_calls_gripper_closed/t.ticks_gripper_closed:0;
  bars('phase',[open,closed],function(i){return i==0?'gripper open':'gripper closed';},'#f08c00',
       function(d){return d.toFixed(2)+' slow calls per 100 ticks';});
  bars('taskphase',EMS.phases.map(function(p){var n=t.ticks_by_phase[p];return n?100*t.slow_calls_by_phase[p]/n:0;}),
       function(i){return EMS.phases[i];},'#f08c00',function(d){return d.toFixed(2)+' slow calls per 100 ticks';});
});
})();
)JS";

}  // namespace

std::string SourceString(const EpisodeTrace& trace, int steps) {
  std::string text(std::max(0, steps), '.');
  for (const auto& [tick, command] : trace.commands) {
    if (tick < 0 || tick >= steps) continue;
    static const char kCode[] = {'F', 'S', 'U', 'H', 'W'};
    text[tick] = command.source >= 0 && command.source <= 4 ? kCode[command.source] : 'H';
  }
  return text;
}

std::string GripperString(const EpisodeTrace& trace, int steps) {
  std::string text(std::max(0, steps), '.');
  for (const auto& [tick, state] : trace.states) {
    if (tick < 0 || tick >= steps || state.gripper_closed.empty()) continue;
    text[tick] = state.gripper_closed[0] ? '1' : '0';
  }
  return text;
}

namespace {

// The published table's layout: rows = systems, columns = suites.
void SystemsTable(std::ostringstream& html, const std::vector<RunAnalysis>& runs) {
  const std::vector<std::string> suites = SuiteColumns(runs);
  html << "<h2>Systems side by side</h2>\n<table><tr><th>system</th>";
  for (const std::string& suite : suites) html << "<th>" << Escape(suite) << " S.R. %</th>";
  html << "<th>Mean S.R. %</th><th>Mean &rho;<sub>sw</sub></th><th>f<sub>action</sub> measured (Hz)</th>"
          "<th>f<sub>action</sub> N<sub>chunk</sub>&times;f<sub>infer</sub> "
          "(Hz)</th><th>episodes</th><th>clock</th></tr>\n";
  for (const RunAnalysis& run : runs) {
    html << "<tr><td>" << Escape(run.label) << "</td>";
    double sr_sum = 0, rho_sum = 0;
    int sr_count = 0, rho_count = 0;
    for (const std::string& suite : suites) {
      const auto found = run.by_suite.find(suite);
      if (found == run.by_suite.end()) {
        html << "<td>&mdash;</td>";
        continue;
      }
      html << "<td>" << Percent(found->second.success_rate) << "</td>";
      sr_sum += found->second.success_rate;
      ++sr_count;
      if (found->second.rho_sw) {
        rho_sum += *found->second.rho_sw;
        ++rho_count;
      }
    }
    html << "<td>" << (sr_count ? Percent(sr_sum / sr_count) : "&mdash;") << "</td><td>"
         << (rho_count ? Format("%.3f", rho_sum / rho_count) : "&mdash;") << "</td><td>"
         << Format("%.1f", run.overall.f_action_measured_hz) << "</td><td>"
         << Format("%.1f", run.overall.f_action_chunk_hz) << "</td><td>" << run.overall.trials << "</td><td>"
         << Escape(run.clock) << "</td></tr>\n";
  }
  html << "</table>\n<p>Mean S.R. and mean &rho;<sub>sw</sub> are means over the suites, as the published table.</p>\n";
}

// The trade-off: success against the slow share, beside the fixed schedules' line.
void FrontierSection(std::ostringstream& html, const std::vector<RunAnalysis>& systems) {
  html << "<h2>Success against slow calls</h2>\n<p><img src=\"frontier.png\" alt=\"success rate against the slow "
          "share of executed actions\" width=\"900\"></p>\n<table><tr><th>run</th><th>family</th><th>S.R. %</th>"
          "<th>Wilson 95 %</th><th>slow share</th><th>&rho;<sub>sw</sub></th><th>fixed every-k at this share "
          "%</th></tr>\n";
  for (const FrontierPoint& p : Frontier(systems)) {
    html << "<tr><td>" << Escape(p.label) << "</td><td>" << Escape(p.family) << "</td><td>" << Percent(p.success_rate)
         << "</td><td>[" << Percent(p.wilson95.low) << ", " << Percent(p.wilson95.high) << "]</td><td>"
         << Format("%.3f", p.slow_share) << "</td><td>" << (p.rho_sw ? Format("%.3f", *p.rho_sw) : "&infin;")
         << "</td><td>" << (p.fixed_frontier_success ? Percent(*p.fixed_frontier_success) : "&mdash;")
         << "</td></tr>\n";
  }
  html << "</table>\n<p>Slow share = N<sub>slow</sub>/(N<sub>slow</sub>+N<sub>fast</sub>) = &rho;<sub>sw</sub>/(1+"
          "&rho;<sub>sw</sub>), finite for S2 only too. The last column is the fixed schedules' S.R. at the run's "
          "share, linear between the two fixed runs (every-k, S1 only, S2 only) either side of it.</p>\n";
}

// The check against results.json, and the analysis's notes on the run.
void CheckSection(std::ostringstream& html, const RunAnalysis& run) {
  if (!run.has_results) {
    html << "<p class=\"note\">No results.json: nothing to check against.</p>\n";
  } else if (run.mismatches.empty()) {
    html << "<p class=\"ok\">Check against results.json: every recomputed field matches.</p>\n";
  } else {
    size_t wrong = 0;
    for (const Mismatch& m : run.mismatches) wrong += !m.timing;
    html << "<p class=\"" << (wrong ? "bad" : "note") << "\">Check against results.json: " << wrong
         << " mismatch(es) in counts, outcomes or sim time; " << run.mismatches.size() - wrong
         << " wall-clock difference(s) beyond tolerance (the log has the logger's receive times, results.json the "
            "runner's).</p>\n<table><tr><th>episode</th><th>field</th><th>from the log</th><th>results.json</th>"
            "<th>kind</th></tr>\n";
    for (const Mismatch& m : run.mismatches) {
      html << "<tr><td>" << m.episode_id << "</td><td>" << Escape(m.field) << "</td><td>" << Escape(m.logged)
           << "</td><td>" << Escape(m.recorded) << "</td><td>" << (m.timing ? "wall clock" : "mismatch")
           << "</td></tr>\n";
    }
    html << "</table>\n";
  }
  if (!run.notes.empty()) {
    html << "<ul>";
    for (const std::string& note : run.notes) html << "<li class=\"note\">" << Escape(note) << "</li>";
    html << "</ul>\n";
  }
}

// Per suite, per task and the failure classes.
void MetricTables(std::ostringstream& html, const RunAnalysis& run) {
  html << "<h3>Per suite</h3>\n<table>" << kGroupHeader;
  for (const auto& [suite, metrics] : run.by_suite) GroupRow(html, suite, metrics);
  GroupRow(html, "all", run.overall);
  html << "</table>\n<h3>Per task</h3>\n<table>" << kGroupHeader;
  for (const auto& [task, metrics] : run.by_task) GroupRow(html, task, metrics);
  html << "</table>\n";
  html << "<h3>Failure classes</h3>\n<p>Failed episodes by why they failed, from the logged world state and "
          "contacts (first goal not met: never grasped, grasped the wrong object, dropped with the gripper "
          "closed, released away from the target, still holding it at the timeout; faults are stalls).</p>\n"
          "<table><tr><th>task</th><th>failed</th>";
  for (const std::string& name : FailureClasses()) html << "<th>" << Escape(name) << "</th>";
  html << "</tr>\n";
  auto failure_row = [&](const std::string& name, const GroupMetrics& metrics) {
    html << "<tr><td>" << Escape(name) << "</td><td>" << metrics.trials - metrics.successes << "</td>";
    for (const std::string& kind : FailureClasses()) html << "<td>" << metrics.failure_classes.at(kind) << "</td>";
    html << "</tr>\n";
  };
  for (const auto& [task, metrics] : run.by_task) failure_row(task, metrics);
  failure_row("all", run.overall);
  html << "</table>\n";
}

// Where the slow calls fall, the switching timelines (or a sweep setting's runs) and the log's summary.
void SlowCallsTimelinesAndLog(std::ostringstream& html, const RunAnalysis& run, size_t ri) {
  html << "<h3>When is the slow system called</h3>\n<div style=\"display:flex;gap:24px;flex-wrap:wrap\">"
          "<div><b>slow calls by normalised episode time</b><div id=\"slowcalls-"
       << ri
       << "\"></div></div>"
          "<div><b>slow share of executed actions</b><div id=\"slowshare-"
       << ri
       << "\"></div></div>"
          "<div><b>slow calls per 100 ticks, by gripper state</b><div id=\"phase-"
       << ri
       << "\"></div></div>"
          "<div><b>slow calls per 100 ticks, by task phase</b> (from the gripper state: start = first 10 ticks, "
          "grasp/release = 5 ticks either side of a close/open)<div id=\"taskphase-"
       << ri << "\"></div></div></div>\n";
  if (run.combined_from > 0) {
    // A sweep setting: its episodes come from several runs, each with its own log.
    html << "<h3>Runs</h3>\n<p>The episodes of " << run.combined_from << " run folder(s): " << Escape(run.dir)
         << ". Their switching timelines and logs are in each folder's own report (ems analyze RUN_DIR).</p>\n";
  } else {
    html << "<h3>Switching timelines</h3>\n<p class=\"legend\">executed action from:<span style=\"background:#2e9d44\">"
            "</span>fast<span style=\"background:#f08c00\"></span>slow<span style=\"background:#7b3fd1\"></span>fused"
            "<span style=\"background:#9e9e9e\"></span>hold<span style=\"background:#f5d9a8\"></span>idle (modelled "
            "latency); under it: <span style=\"background:#455a64\"></span>gripper "
            "closed, ticks = decision boundaries (colour: system chosen; red: re-requested).</p>\n<details"
         << (run.episodes.size() <= 50 ? " open" : "") << "><summary>" << run.episodes.size()
         << " episodes</summary><div id=\"timelines-" << ri << "\"></div></details>\n";
    const auto& read = run.log.read;
    html << "<h3>Log</h3>\n<p>" << read.summary.events << " events, " << read.summary.bytes_read << " of "
         << read.summary.file_bytes << " bytes read" << (read.summary.complete ? " (complete)" : " (stopped early)")
         << "; skipped: " << read.TotalUnknown() << " on unknown channels, " << read.TotalUndecodable()
         << " undecodable, " << read.TotalRejected() << " malformed.</p>\n";
  }
}

// The run's timelines for the report's script.
nlohmann::json TimelineData(const RunAnalysis& run) {
  nlohmann::json r = {
      {"label", run.label}, {"timing", ToJson(run.slow_timing)}, {"timelines", nlohmann::json::array()}};
  std::map<int64_t, const EpisodeMetrics*> measured;
  for (const EpisodeMetrics& m : run.episodes) measured[m.episode_id] = &m;
  for (const EpisodeTrace& trace : run.log.episodes) {
    const auto m = measured.find(trace.episode_id);
    if (m == measured.end()) continue;
    const int steps = m->second->record.steps;
    nlohmann::json boundaries = nlohmann::json::array();
    for (const BoundaryRecord& b : trace.boundaries) {
      const auto decision = trace.decisions.find(b.decision_id);
      boundaries.push_back({b.tick, decision == trace.decisions.end() ? -1 : decision->second.system, b.requests});
    }
    r["timelines"].push_back({{"id", trace.episode_id},
                              {"task", trace.task},
                              {"seed", trace.seed},
                              {"success", m->second->record.success},
                              {"reason", m->second->record.reason},
                              {"failure", m->second->failure_class},
                              {"steps", steps},
                              {"src", SourceString(trace, steps)},
                              {"grip", GripperString(trace, steps)},
                              {"boundaries", boundaries}});
  }
  return r;
}

}  // namespace

std::string ReportHtml(const std::vector<RunAnalysis>& runs, const std::vector<RunAnalysis>* systems) {
  if (systems == nullptr) systems = &runs;
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>EMS run report</title><style>" << kStyle
       << "</style></head><body>\n<h1>EMS run report</h1>\n";
  html << "<p>Every figure is recomputed from the runs' <code>log.lcm</code> and checked against their "
          "<code>results.json</code>. Definitions: &rho;<sub>sw</sub> = N<sub>slow</sub>/N<sub>fast</sub> over "
          "executed actions (fused in neither); f<sub>action</sub> measured = executed actions &divide; summed "
          "inference wall time (lockstep) or &divide; episode wall time (realtime); f<sub>action</sub> = "
          "N<sub>chunk</sub>&times;f<sub>infer</sub> = executable actions the calls predicted &divide; their "
          "inference time (the paper's definition).</p>\n";
  SystemsTable(html, runs);
  if (systems->size() >= 2) FrontierSection(html, *systems);
  nlohmann::json data = {{"runs", nlohmann::json::array()}, {"phases", TaskPhases()}};
  for (size_t ri = 0; ri < runs.size(); ++ri) {
    const RunAnalysis& run = runs[ri];
    html << "<h2>" << Escape(run.label) << " <small>(" << Escape(run.dir) << ")</small></h2>\n";
    html << "<p>experiment " << Escape(run.experiment) << ", clock " << Escape(run.clock) << ", " << run.episodes.size()
         << " episodes from the log.</p>\n";
    CheckSection(html, run);
    MetricTables(html, run);
    SlowCallsTimelinesAndLog(html, run, ri);
    data["runs"].push_back(TimelineData(run));
  }
  html << "<script>" << ReadText(EMS_D3_JS) << "</script>\n<script>var EMS=" << ScriptJson(data)
       << ";</script>\n<script>" << kScript << "</script>\n</body></html>\n";
  return html.str();
}

void WriteEpisodesCsv(const std::vector<RunAnalysis>& runs, const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!file) throw std::runtime_error("cannot write " + path);
  auto row = [&](const std::vector<std::string>& fields) {
    for (size_t i = 0; i < fields.size(); ++i) {
      if (i > 0) std::fputc(',', file.get());
      csv_fwrite(file.get(), fields[i].data(), fields[i].size());  // quoted, quotes doubled
    }
    std::fputc('\n', file.get());
  };
  row({"run",
       "episode_id",
       "suite",
       "task",
       "seed",
       "success",
       "reason",
       "steps",
       "completion_s",
       "wall_s",
       "wait_s",
       "n_slow_actions",
       "n_fast_actions",
       "n_fused_actions",
       "holds",
       "rho_sw",
       "slow_calls",
       "fast_calls",
       "inference_s_slow",
       "inference_s_fast",
       "slow_latency_p50_ms",
       "fast_latency_p50_ms",
       "rerequests",
       "failure_class",
       "idle_ticks",
       "dropped_actions"});
  auto number = [](double value) { return Format("%.6g", value); };
  for (const RunAnalysis& run : runs) {
    for (const EpisodeMetrics& m : run.episodes) {
      const EpisodeRecord& r = m.record;
      const LatencyStats slow = Latency(m.latency_ms_slow), fast = Latency(m.latency_ms_fast);
      row({run.label,
           std::to_string(m.episode_id),
           m.suite,
           r.task,
           std::to_string(r.seed),
           r.success ? "1" : "0",
           r.reason,
           std::to_string(r.steps),
           number(r.completion_s),
           number(m.wall_s),
           number(r.wait_s),
           std::to_string(r.n_slow_actions),
           std::to_string(r.n_fast_actions),
           std::to_string(r.n_fused_actions),
           std::to_string(m.holds),
           r.n_fast_actions > 0 ? number(static_cast<double>(r.n_slow_actions) / r.n_fast_actions) : "",
           std::to_string(r.slow_calls),
           std::to_string(r.fast_calls),
           number(r.inference_s_slow),
           number(r.inference_s_fast),
           slow.calls ? number(slow.p50_ms) : "",
           fast.calls ? number(fast.p50_ms) : "",
           std::to_string(m.rerequests),
           m.failure_class,
           std::to_string(r.idle_ticks),
           std::to_string(r.dropped_actions)});
    }
  }
  if (std::ferror(file.get())) throw std::runtime_error("error writing " + path);
}

void WriteReport(const std::vector<RunAnalysis>& runs, const std::string& out_dir,
                 const std::vector<RunAnalysis>* systems) {
  if (systems == nullptr) systems = &runs;
  std::filesystem::create_directories(out_dir);
  const std::string html_path = out_dir + "/report.html";
  std::ofstream html(html_path);
  html << ReportHtml(runs, systems);
  if (!html) throw std::runtime_error("cannot write " + html_path);
  const std::string summary_path = out_dir + "/summary.json";
  std::ofstream summary(summary_path);
  nlohmann::json summary_json = SummaryJson(runs);
  if (systems->size() >= 2) {
    const std::vector<FrontierPoint> frontier = Frontier(*systems);
    summary_json["frontier"] = ToJson(frontier);
    WriteFrontierPng(frontier, out_dir + "/frontier.png");
  }
  summary << summary_json.dump(2) << '\n';
  if (!summary) throw std::runtime_error("cannot write " + summary_path);
  WriteEpisodesCsv(runs, out_dir + "/episodes.csv");
}

}  // namespace ems::analysis
