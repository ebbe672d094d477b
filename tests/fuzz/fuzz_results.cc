// Fuzzes the results CSV parser (grop/results.h: ParseResults, what ReadResults runs for `grop
// eval`, `merge`, `report` and `run --resume`). Rows that parse must survive the way back:
// FormatResultRow (what the runner appends) read again gives the same rows.
#include <cmath>

#include "fuzz_util.h"
#include "grop/results.h"

using namespace grop;

namespace {
bool Same(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || a == b;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text = fuzz::AsText(data, size);
  fuzz::ExpectOnly(
      [&] {
        const ResultsFile f = ParseResults(text, "fuzz.csv");
        if (f.complete_bytes + f.truncated_tail_bytes > text.size())
          fuzz::Bug("complete_bytes + truncated_tail_bytes exceed the file");
        std::string written = std::string(kResultsHeader) + "\n";
        for (const ResultRow& r : f.rows) written += FormatResultRow(r);
        ResultsFile back;
        try {
          back = ParseResults(written, "written.csv");
        } catch (const std::exception& e) {
          fuzz::Bug(std::string("rows FormatResultRow wrote do not read back: ") + e.what());
        }
        if (back.rows.size() != f.rows.size() || back.truncated_tail_bytes)
          fuzz::Bug("rows changed on their way through FormatResultRow");
        for (size_t i = 0; i < f.rows.size(); ++i) {
          const ResultRow &a = f.rows[i], &b = back.rows[i];
          if (a.pair_id != b.pair_id || a.status != b.status || a.message != b.message ||
              !Same(a.score, b.score) || !Same(a.time_s, b.time_s) ||
              a.R.has_value() != b.R.has_value())
            fuzz::Bug("row " + std::to_string(i) + " changed on its way through FormatResultRow");
        }
      },
      "fuzz.csv");
  return 0;
}
