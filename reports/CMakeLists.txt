# grop_reports: leaderboards, paper tables, paired tests, robustness curves (gnuplot), HTML report.
# Depends on grop_core only; the command line (grop_cli) links it for `grop report`.
add_library(grop_reports
  curves.cc
  gallery.cc
  html.cc
  inputs.cc
  plots.cc
  report.cc
  stats.cc
  sweep.cc
  tables.cc
  text.cc
  write.cc
)
target_link_libraries(grop_reports PUBLIC grop_core)
