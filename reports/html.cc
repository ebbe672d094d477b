#include "reports/html.h"

#include <cmath>
#include <sstream>

#include "reports/tables_internal.h"
#include "reports/text.h"

namespace grop::reports {

using namespace detail;

namespace {

constexpr const char* kStyle = R"(
body { font-family: sans-serif; margin: 2em auto; max-width: 1200px; color: #222; padding: 0 1em; }
h1 { margin-bottom: 0.2em; }
table { border-collapse: collapse; margin: 0.8em 0 1.5em; font-size: 0.9em; }
th, td { padding: 0.25em 0.6em; border-bottom: 1px solid #ddd; text-align: right; }
th { border-bottom: 2px solid #444; background: #f6f6f6; }
td.name, th.name { text-align: left; }
td.best { font-weight: bold; }
span.ci { color: #666; font-size: 0.85em; white-space: nowrap; }
figure { margin: 1em 0 2em; }
figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #444; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.8em; }
p.note { color: #555; font-size: 0.9em; }
)";

// Counts the images that decoded; headless checks read the body's data attributes.
constexpr const char* kScript = R"(
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; ++i) if (imgs[i].complete && imgs[i].naturalWidth > 0) ++ok;
  document.body.setAttribute('data-images-total', imgs.length);
  document.body.setAttribute('data-images-loaded', ok);
  document.getElementById('status').textContent =
      ok + ' of ' + imgs.length + ' plots shown, ' + document.getElementsByTagName('table').length +
      ' tables.';
});
)";

std::string H(const std::string& s) {
  return HtmlEscape(s);
}

std::string Cell(const std::string& text, bool name = false, bool best = false) {
  const char* open = name ? (best ? "<td class=\"name best\">" : "<td class=\"name\">")
                          : (best ? "<td class=\"best\">" : "<td>");
  std::string o(open);
  o.append(text);
  o.append("</td>");
  return o;
}

std::string ProvField(const Run& run, std::initializer_list<const char*> keys) {
  if (!run.provenance || !run.provenance->is_object()) return "";
  for (const char* k : keys) {
    auto it = run.provenance->find(k);
    if (it == run.provenance->end() || it->is_null()) continue;
    if (it->is_string()) return it->get<std::string>();
    return it->dump();
  }
  return "";
}

std::string Machine(const Run& run) {
  if (!run.provenance || !run.provenance->is_object()) return "";
  auto it = run.provenance->find("machine");
  if (it == run.provenance->end()) return "";
  if (it->is_string()) return it->get<std::string>();
  if (!it->is_object()) return it->dump();
  std::string s;
  for (const char* k : {"hostname", "cpu", "logical_cores", "gpu"}) {
    auto f = it->find(k);
    if (f == it->end() || f->is_null()) continue;
    s += (s.empty() ? "" : ", ") + (f->is_string() ? f->get<std::string>() : f->dump());
  }
  return s;
}

void WriteFigures(std::ostringstream& o, const std::vector<Figure>& figs,
                  const std::map<std::string, std::string>& svg, int list, int family) {
  for (const Figure& f : figs) {
    if (f.list != list || f.family != family) continue;
    const std::string& n = f.plot.name;
    o << "<figure class=\"plot\" id=\"fig-" << H(n) << "\">\n";
    auto it = svg.find(n);
    if (it != svg.end())
      o << "<img alt=\"" << H(f.plot.title) << "\" width=\"960\" height=\"540\" "
        << "src=\"data:image/svg+xml;base64," << Base64(it->second) << "\">\n";
    else
      o << "<p class=\"note\">Plot not drawn (--no-plots).</p>\n";
    o << "<figcaption>" << H(f.caption);
    if (it != svg.end())
      o << " <a href=\"plots/" << H(n) << ".svg\">SVG</a> <a href=\"plots/" << H(n)
        << ".png\">PNG</a>";
    o << " <a href=\"curves/" << H(n) << ".csv\">data</a></figcaption>\n</figure>\n";
  }
}

}  // namespace

std::string IndexHtml(const Report& r, const std::vector<Figure>& figs,
                      const std::map<std::string, std::string>& svg) {
  const Inputs& in = r.inputs;
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<title>GROP report</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n"
    << "<h1>GROP report</h1>\n<p>" << in.runs.size() << " results file"
    << (in.runs.size() == 1 ? "" : "s") << " on " << in.lists.size() << " pair list"
    << (in.lists.size() == 1 ? "" : "s")
    << ". Angular error in degrees; Acc@15 and Acc@30: percentage of pairs with an error strictly "
       "below 15 and 30 degrees. Brackets: 95% bootstrap intervals ("
    << r.options.bootstrap << " resamples, seed " << r.options.seed
    << "; pairs resampled, within objects for per-object lists). Bold: best per column. Paired "
       "tests: exact McNemar on per-pair success, paired bootstrap for differences (alpha "
    << r.options.alpha << ", uncorrected).</p>\n<p id=\"status\"></p>\n<nav><ul>\n";
  for (const ListSection& s : r.sections)
    if (!s.rows.empty())
      o << "<li><a href=\"#list-" << H(Slug(in.lists[s.list].name)) << "\">"
        << H(in.lists[s.list].name) << "</a></li>\n";
  if (!r.jitter_families.empty()) o << "<li><a href=\"#jitter\">Box jitter</a></li>\n";
  if (!r.gallery.empty()) {
    size_t tiles = 0;
    for (const GallerySection& g : r.gallery) tiles += g.tiles.size();
    o << "<li><a href=\"gallery.html\">Gallery</a> (" << tiles << " pairs drawn)</li>\n";
  }
  o << "<li><a href=\"#provenance\">Provenance</a></li>\n</ul></nav>\n";

  const auto cols = PaperColumns();
  for (const ListSection& s : r.sections) {
    if (s.rows.empty()) continue;
    const PairList& l = in.lists[s.list];
    const std::string slug = Slug(l.name);
    o << "<section id=\"list-" << H(slug) << "\">\n<h2>" << H(l.name) << "</h2>\n<p>"
      << H(ListHeadline(r, s)) << "</p>\n";
    o << "<table class=\"leaderboard\" id=\"leaderboard-" << H(slug)
      << "\">\n<tr><th class=\"name\">Method</th><th>n</th><th>Failures</th><th>Fallbacks</th>";
    for (const Column& c : cols) o << "<th>" << H(c.md) << "</th>";
    o << "<th>Median time (s/pair)</th><th>Threads</th><th>Acc@30 vs best</th></tr>\n";
    const auto best = BestMask(s.rows, cols);
    for (size_t i = 0; i < s.rows.size(); ++i) {
      const LeaderboardRow& row = s.rows[i];
      o << "<tr>" << Cell(H(in.runs[row.run].label), true) << Cell(std::to_string(row.n))
        << Cell(std::to_string(row.failures)) << Cell(std::to_string(row.fallbacks));
      for (size_t c = 0; c < cols.size(); ++c) {
        const Estimate e = cols[c].get(row);
        std::string t = OrDash(cols[c].Text(e.value));
        if (cols[c].has_ci && std::isfinite(e.ci.lo))
          t.append(" <span class=\"ci\">").append(CiText(e.ci)).append("</span>");
        o << Cell(t, false, best[i][c]);
      }
      const std::string mt = Sig3(row.median_time_s);
      o << Cell(mt.empty() ? "-" : mt) << Cell(H(OrDash(row.threads))) << Cell(H(row.acc30_vs_best))
        << "</tr>\n";
    }
    o << "</table>\n";
    if (!s.comparisons.empty()) {
      o << "<h3>Paired tests</h3>\n<table class=\"significance\" id=\"significance-" << H(slug)
        << "\">\n<tr><th class=\"name\">A</th><th class=\"name\">B</th><th>Acc@30 diff (pp)</th>"
        << "<th>McNemar (A-only/B-only)</th><th>Acc@15 diff (pp)</th><th>McNemar (A-only/B-only)"
        << "</th><th>Mean err. diff (deg)</th><th>Bootstrap</th><th class=\"name\">Significant"
        << "</th></tr>\n";
      auto d = [](const Estimate& e) {
        return Fixed(e.value, 1) + " <span class=\"ci\">" + CiText(e.ci) + "</span>";
      };
      for (const Comparison& c : s.comparisons)
        o << "<tr>" << Cell(H(in.runs[c.a].label), true) << Cell(H(in.runs[c.b].label), true)
          << Cell(d(c.d_acc30_pct))
          << Cell(FormatP(c.acc30.p) + " (" + std::to_string(c.acc30.only_a) + "/" +
                  std::to_string(c.acc30.only_b) + ")")
          << Cell(d(c.d_acc15_pct))
          << Cell(FormatP(c.acc15.p) + " (" + std::to_string(c.acc15.only_a) + "/" +
                  std::to_string(c.acc15.only_b) + ")")
          << Cell(d(c.d_mean_err_deg)) << Cell(BootstrapP(c.p_mean_err, r.options.bootstrap))
          << Cell(H(Significant(c, r.options.alpha)), true) << "</tr>\n";
      o << "</table>\n";
    }
    if (l.averaging == Averaging::kPerObject) {
      const auto objects = l.Objects();
      o << "<h3>Per object</h3>\n";
      for (const PerObjectMetric& pm : kPerObjectMetrics) {
        o << "<table class=\"per-object\">\n<caption>" << H(pm.md)
          << "</caption>\n<tr><th class=\"name\">Method</th>";
        for (const auto& obj : objects) o << "<th>" << H(obj) << "</th>";
        o << "<th>Mean</th></tr>\n";
        for (const LeaderboardRow& row : s.rows) {
          const Run& run = in.runs[row.run];
          o << "<tr>" << Cell(H(run.label), true);
          for (const auto& obj : objects) {
            auto it = run.eval.per_object.find(obj);
            o << Cell(it == run.eval.per_object.end() ? "-" : Fixed(it->second.*pm.field, 1));
          }
          o << Cell(Fixed(run.eval.overall.*pm.field, 1)) << "</tr>\n";
        }
        o << "</table>\n";
      }
    }
    WriteFigures(o, figs, svg, s.list, -1);
    o << "</section>\n";
  }

  if (!r.jitter_families.empty()) {
    o << "<section id=\"jitter\">\n<h2>Box jitter</h2>\n";
    for (size_t f = 0; f < r.jitter_families.size(); ++f) {
      const JitterFamily& fam = r.jitter_families[f];
      o << "<h3>" << H(fam.name) << "</h3>\n<table class=\"jitter\">\n<tr><th>Jitter level</th>"
        << "<th class=\"name\">List</th>";
      for (const auto& label : fam.labels) o << "<th>" << H(label) << " Acc@30 (%)</th>";
      o << "</tr>\n";
      for (size_t li = 0; li < fam.lists.size(); ++li) {
        o << "<tr>" << Cell(Sig3(fam.levels[li])) << Cell(H(in.lists[fam.lists[li]].name), true);
        for (const auto& pts : fam.acc30) {
          const Estimate& e = pts[li];
          o << Cell(std::isfinite(e.value)
                        ? Fixed(e.value, 1) + " <span class=\"ci\">" + CiText(e.ci) + "</span>"
                        : "-");
        }
        o << "</tr>\n";
      }
      o << "</table>\n";
      WriteFigures(o, figs, svg, -1, static_cast<int>(f));
    }
    o << "</section>\n";
  }

  o << "<section id=\"provenance\">\n<h2>Provenance</h2>\n<table class=\"provenance\">\n<tr>"
    << "<th class=\"name\">Results</th><th class=\"name\">Method</th><th class=\"name\">Options"
    << "</th><th class=\"name\">Pair list</th><th class=\"name\">List sha256</th>"
    << "<th class=\"name\">Version</th><th class=\"name\">Git revision</th>"
    << "<th class=\"name\">Machine</th><th>Threads</th><th class=\"name\">Start</th>"
    << "<th class=\"name\">End</th></tr>\n";
  for (const Run& run : in.runs) {
    const PairList& l = in.lists[run.list];
    o << "<tr>" << Cell(H(run.results_path.string()), true) << Cell(H(run.method), true)
      << Cell("<code>" + H(run.options.dump()) + "</code>", true) << Cell(H(l.name), true)
      << Cell("<code title=\"" + H(l.sha256) + "\">" + H(l.sha256.substr(0, 16)) + "...</code>",
              true)
      << Cell(H(ProvField(run, {"grop_version", "version"})), true)
      << Cell(H(ProvField(run, {"git_revision", "revision"})), true) << Cell(H(Machine(run)), true)
      << Cell(H(ProvField(run, {"threads"})))
      << Cell(H(ProvField(run, {"start_time", "started", "start"})), true)
      << Cell(H(ProvField(run, {"end_time", "finished", "end"})), true) << "</tr>\n";
  }
  o << "</table>\n";
  for (const Run& run : in.runs) {
    o << "<details><summary>" << H(run.results_path.string()) << "</summary>\n<pre>"
      << H(run.provenance ? run.provenance->dump(2) : std::string("(no provenance file)"))
      << "</pre></details>\n";
  }
  o << "</section>\n";
  if (!in.warnings.empty()) {
    o << "<section id=\"warnings\">\n<h2>Warnings</h2>\n<ul>\n";
    for (const auto& w : in.warnings) o << "<li>" << H(w) << "</li>\n";
    o << "</ul>\n</section>\n";
  }
  o << "<script>" << kScript << "</script>\n</body>\n</html>\n";
  return o.str();
}

}  // namespace grop::reports
