// Fuzzes the sweep spec parser (reports/sweep.h: ParseSweepSpec, what `grop sweep SPEC.json`
// reads) and the results path of every job it expands to.
#include "fuzz_util.h"
#include "reports/sweep.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text = fuzz::AsText(data, size);
  fuzz::ExpectOnly(
      [&] {
        const reports::SweepSpec spec = reports::ParseSweepSpec(text, "fuzz.json");
        for (const reports::SweepMethod& m : spec.methods)
          (void)reports::SweepResultsPath(spec, m, "list");
      },
      "fuzz.json");
  return 0;
}
