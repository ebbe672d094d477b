#include "reports/plots.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "grop/error.h"
#include "grop/files.h"

extern char** environ;

namespace grop::reports {

namespace fs = std::filesystem;

namespace {

// Okabe & Ito (2008) colour-blind-safe colours (yellow left out: unreadable on white), then more.
const char* const kPalette[] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00",
                                "#56b4e9", "#000000", "#8c564b", "#7f7f7f", "#bcbd22"};
constexpr int kPaletteSize = sizeof kPalette / sizeof kPalette[0];
const int kPointTypes[] = {7, 5, 9, 11, 13, 15};

std::string Quote(const std::string& s) {  // gnuplot single-quoted string: only ' is special
  std::string o = "'";
  for (char c : s) {
    if (c == '\'') o += '\'';
    if (c == '\n') {
      o += ' ';
      continue;
    }
    o += c;
  }
  return o + "'";
}

std::string GnuplotNum(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// A temporary folder removed when it goes out of scope.
struct ScratchDir {
  fs::path path;
  explicit ScratchDir(const fs::path& parent) {
    fs::create_directories(parent);
    std::string t = (parent / ".grop-plot-XXXXXX").string();
    if (!::mkdtemp(t.data()))
      throw IoError(parent.string() + ": cannot make a temporary folder: " + std::strerror(errno));
    path = t;
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

}  // namespace

std::string MethodColour(int index) {
  return kPalette[index % kPaletteSize];
}
int MethodPointType(int index) {
  return kPointTypes[(index / kPaletteSize) % (sizeof kPointTypes / sizeof kPointTypes[0])];
}

std::string GnuplotScript(const PlotSpec& s) {
  std::ostringstream o;
  o << "# Made by `grop report`; run `gnuplot " << s.name << ".gp` to redraw " << s.name
    << ".svg and " << s.name << ".png.\n";
  for (size_t i = 0; i < s.series.size(); ++i) {
    o << "$d" << i << " << EOD\n";
    for (const PlotPoint& p : s.series[i].points) {
      o << GnuplotNum(p.x) << " " << GnuplotNum(p.y);
      if (s.series[i].style == PlotSeries::kErrorLines)
        o << " " << GnuplotNum(p.ylo) << " " << GnuplotNum(p.yhi);
      o << "\n";
    }
    o << "EOD\n";
  }
  o << "set title " << Quote(s.title) << "\n"
    << "set xlabel " << Quote(s.xlabel) << "\n"
    << "set ylabel " << Quote(s.ylabel) << "\n"
    << "set xrange [" << GnuplotNum(s.xmin) << ":" << GnuplotNum(s.xmax) << "]\n"
    << "set yrange [" << GnuplotNum(s.ymin) << ":" << GnuplotNum(s.ymax) << "]\n"
    << "set grid xtics ytics lc rgb '#dddddd'\n"
    << "set key outside right top box opaque\n"
    << "set border 3\nset xtics nomirror out\nset ytics nomirror out\n";
  double max_count = 0;
  bool bars = false;
  for (const PlotSeries& ser : s.series)
    if (ser.style == PlotSeries::kCountBars) {
      bars = true;
      for (const PlotPoint& p : ser.points) max_count = std::max(max_count, p.y);
    }
  if (bars) {
    o << "set border 11\nset y2label " << Quote(s.y2label) << "\nset y2tics nomirror out\n"
      << "set y2range [0:" << GnuplotNum(std::max(1.0, std::ceil(max_count * 2.2))) << "]\n"
      << "set boxwidth " << GnuplotNum(s.bar_width) << " absolute\n";
  }
  for (size_t i = 0; i < s.xlines.size(); ++i)
    o << "set arrow " << i + 1 << " from " << GnuplotNum(s.xlines[i]) << ", graph 0 to "
      << GnuplotNum(s.xlines[i]) << ", graph 1 nohead dt 2 lc rgb '#888888'\n";
  std::ostringstream plot;
  bool first = true;
  for (size_t i = 0; i < s.series.size(); ++i) {
    const PlotSeries& ser = s.series[i];
    if (ser.points.empty()) continue;
    plot << (first ? "plot " : ", \\\n     ");
    first = false;
    const std::string colour = "lc rgb " + Quote(MethodColour(ser.colour));
    const std::string pt = " pt " + std::to_string(MethodPointType(ser.colour));
    switch (ser.style) {
      case PlotSeries::kCountBars:
        plot << "$d" << i << " using 1:2 axes x1y2 with boxes fs solid 0.25 noborder lc rgb "
             << "'#999999' title " << Quote(ser.title) << ", \\\n     $d" << i
             << " using 1:2:(sprintf('%d', $2)) axes x1y2 with labels offset 0,0.6 font ',8' "
                "tc rgb '#555555' notitle";
        break;
      case PlotSeries::kLinesPoints:
        plot << "$d" << i << " using 1:2 with linespoints lw 2 ps 0.9" << pt << " " << colour
             << " title " << Quote(ser.title);
        break;
      case PlotSeries::kLines:
        plot << "$d" << i << " using 1:2 with lines lw 2 " << colour << " title "
             << Quote(ser.title);
        break;
      case PlotSeries::kErrorLines:
        plot << "$d" << i << " using 1:2:3:4 with yerrorlines lw 2 ps 0.9" << pt << " " << colour
             << " title " << Quote(ser.title);
        break;
    }
  }
  if (first) plot << "plot NaN notitle";
  o << "set terminal svg size 960,540 noenhanced font 'Sans,12' background rgb 'white'\n"
    << "set output " << Quote(s.name + ".svg") << "\n"
    << plot.str() << "\n"
    << "set terminal pngcairo size 960,540 noenhanced font 'Sans,10' background rgb 'white'\n"
    << "set output " << Quote(s.name + ".png") << "\n"
    << "replot\nunset output\n";
  return o.str();
}

void RenderPlot(const PlotSpec& spec, const fs::path& dir) {
  const std::string script = GnuplotScript(spec);
  ScratchDir tmp(dir);
  const fs::path gp = tmp.path / (spec.name + ".gp");
  WriteFileAtomic(gp, script);
  const std::string err_path = (tmp.path / "stderr").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addchdir_np(&fa, tmp.path.c_str());
  std::string prog = "gnuplot", arg = gp.filename().string();
  char* argv[] = {prog.data(), arg.data(), nullptr};
  pid_t pid;
  const int rc = posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0)
    throw IoError("cannot run gnuplot (" + std::string(std::strerror(rc)) +
                  "): install Debian's gnuplot-nox (scripts/setup.sh), or pass --no-plots");
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::string err;
  try {
    err = ReadFile(err_path);
  } catch (const IoError&) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    // gnuplot's error is several lines (the offending line, a caret, the message): keep the gist.
    std::string gist;
    for (char c : err) gist += (c == '\n' ? ' ' : c);
    throw IoError("gnuplot failed on " + spec.name + ".gp: " + gist.substr(0, 400));
  }
  for (const char* ext : {".svg", ".png"}) {
    const fs::path made = tmp.path / (spec.name + ext);
    WriteFileAtomic(dir / (spec.name + ext), ReadFile(made));
  }
  WriteFileAtomic(dir / (spec.name + ".gp"), script);
}

}  // namespace grop::reports
