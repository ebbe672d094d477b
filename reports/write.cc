// WriteReport: every output file of `grop report`.
#include <map>

#include "grop/files.h"
#include "reports/curves.h"
#include "reports/html.h"
#include "reports/report.h"

namespace grop::reports {

namespace fs = std::filesystem;

std::vector<std::string> WriteReport(const Report& r, const fs::path& out) {
  const OutputLock output_lock = OutputLock::Acquire(out);
  std::vector<std::string> written;
  auto put = [&](const std::string& rel, const std::string& content) {
    WriteFileAtomic(out / rel, content);
    written.push_back(rel);
  };
  put("leaderboard.csv", LeaderboardCsv(r));
  put("leaderboard.md", LeaderboardMarkdown(r));
  put("leaderboard.tex", LeaderboardLatex(r));
  put("significance.csv", SignificanceCsv(r));
  bool per_object = false;
  for (const ListSection& s : r.sections)
    per_object |= !s.rows.empty() && r.inputs.lists[s.list].averaging == Averaging::kPerObject;
  if (per_object) put("per_object.csv", PerObjectCsv(r));

  const std::vector<Figure> figs = MakeFigures(r);
  std::map<std::string, std::string> svg;
  for (const Figure& f : figs) {
    put("curves/" + f.plot.name + ".csv", f.csv);
    if (!r.options.plots) continue;
    RenderPlot(f.plot, out / "plots");
    for (const char* ext : {".svg", ".png", ".gp"}) written.push_back("plots/" + f.plot.name + ext);
    svg[f.plot.name] = ReadFile(out / "plots" / (f.plot.name + ".svg"));
  }
  put("index.html", IndexHtml(r, figs, svg));
  return written;
}

}  // namespace grop::reports
