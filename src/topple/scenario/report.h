#pragma once
// `topple report DIR...`: a self-contained HTML page and its Markdown twin per run directory or sweep folder
// (tools/report/report.py: a slope's results beside the seed paper's and the centrifuge test's, a lab test's
// beside Table 3, a sweep's table and group statistics; the PNGs embedded).
#include <string>
#include <vector>

namespace topple::scenario {

/// Writes DIR/report.html and DIR/report.md for each folder; returns an exit code (2 when a folder holds
/// neither a run nor a sweep, or the script is missing). With a `study` folder, also study/report.html and
/// report.md: one page over the slope runs among them (dry, still water, flows) beside the seed's section 4.1
/// and Figure 11.
int write_reports(const std::vector<std::string>& folders, const std::string& study = "");

}  // namespace topple::scenario
