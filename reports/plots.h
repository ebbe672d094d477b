// Plots drawn by gnuplot (Debian's gnuplot-nox: its svg and pngcairo terminals).
//
// A PlotSpec is turned into one self-contained gnuplot script (data inline as datablocks) that
// writes NAME.svg and NAME.png into the folder it runs in; the script is kept beside the plots so a
// figure can be restyled by hand. Text is drawn with `noenhanced`, so method names show as written.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace grop::reports {

// One colour per method, stable across every plot of a report: the colour of the method's index
// in Report::method_keys (Okabe-Ito palette, then further distinct colours, then repeating with
// another point shape).
std::string MethodColour(int index);
int MethodPointType(int index);

struct PlotPoint {
  double x = 0, y = 0, ylo = 0, yhi = 0;  // ylo, yhi: only for kErrorLines
};

struct PlotSeries {
  enum Style { kLinesPoints, kLines, kErrorLines, kCountBars };
  std::string title;
  int colour = 0;  // MethodColour index; ignored for kCountBars (grey)
  Style style = kLinesPoints;
  std::vector<PlotPoint> points;
};

struct PlotSpec {
  std::string name;                            // file stem: NAME.svg, NAME.png, NAME.gp
  std::string title, xlabel, ylabel, y2label;  // y2label: the count bars' axis
  double xmin = 0, xmax = 1, ymin = 0, ymax = 100;
  double bar_width = 1;            // kCountBars' box width, x units
  std::vector<double> xlines;      // dashed vertical reference lines
  std::vector<PlotSeries> series;  // drawn in order (count bars first, so lines are on top)
};

std::string GnuplotScript(const PlotSpec& spec);

// Runs gnuplot on the spec's script in a temporary folder and writes NAME.svg, NAME.png and
// NAME.gp into `dir` atomically. Throws IoError when gnuplot is missing or fails (with its
// message).
void RenderPlot(const PlotSpec& spec, const std::filesystem::path& dir);

}  // namespace grop::reports
