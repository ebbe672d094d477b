// Progress of a run on a stream: a redrawn one-line bar on a terminal (done/total, percent, rate,
// time left, errors), or plain lines every `interval_s` seconds when the stream is not a terminal
// (logs of cluster jobs). Not thread-safe: the runner calls it under its output lock.
#pragma once

#include <chrono>
#include <cstddef>
#include <iosfwd>
#include <string>

namespace grop {

class Progress {
 public:
  // `total` pairs to do in this run, `label` starts each line ("grop run").
  Progress(std::ostream* out, bool tty, double interval_s, size_t total, std::string label);
  void Add(bool error);  // one pair done
  void Finish();         // final line (and newline after a bar)
  // The text of the current state, without line control characters.
  std::string Line() const;

 private:
  using Clock = std::chrono::steady_clock;
  void Draw(bool final);
  std::ostream* out_;
  bool tty_;
  double interval_s_;
  size_t total_, done_ = 0, errors_ = 0;
  std::string label_;
  Clock::time_point start_, last_draw_;
  bool drawn_ = false, finished_ = false;
};

// "1:02:03" or "2:03".
std::string FormatDuration(double seconds);

}  // namespace grop
