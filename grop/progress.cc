#include "grop/progress.h"

#include <cmath>
#include <cstdio>
#include <ostream>

namespace grop {

std::string FormatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

Progress::Progress(std::ostream* out, bool tty, double interval_s, size_t total, std::string label)
    : out_(out), tty_(tty), interval_s_(interval_s), total_(total), label_(std::move(label)) {
  start_ = last_draw_ = Clock::now();
}

std::string Progress::Line() const {
  const double el = std::chrono::duration<double>(Clock::now() - start_).count();
  const double rate = el > 0 ? done_ / el : 0.0;
  const double left = rate > 0 ? (total_ - done_) / rate : NAN;
  const double pct = total_ ? 100.0 * done_ / total_ : 100.0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%zu/%zu pairs (%.0f%%), %.1f pairs/s, %s elapsed, %s left", done_,
                total_, pct, rate, FormatDuration(el).c_str(),
                done_ == total_ ? "0:00" : FormatDuration(left).c_str());
  std::string s = buf;
  if (errors_) s += ", " + std::to_string(errors_) + (errors_ == 1 ? " error" : " errors");
  return s;
}

void Progress::Draw(bool final) {
  if (!out_) return;
  if (tty_) {
    constexpr int kWidth = 28;
    const int fill = total_ ? static_cast<int>(kWidth * done_ / total_) : kWidth;
    std::string bar(fill, '#');
    bar.resize(kWidth, '.');
    *out_ << "\r\033[K" << label_ << " [" << bar << "] " << Line();
    if (final) *out_ << "\n";
  } else {
    *out_ << label_ << ": " << Line() << "\n";
  }
  out_->flush();
  drawn_ = true;
  last_draw_ = Clock::now();
}

void Progress::Add(bool error) {
  ++done_;
  errors_ += error;
  const double since = std::chrono::duration<double>(Clock::now() - last_draw_).count();
  if (since >= (tty_ ? 0.1 : interval_s_)) Draw(false);
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  Draw(true);
}

}  // namespace grop
