// Fuzzes method options as `grop run` takes them (grop/method.h, grop/method_registry.h): an
// `--options` file (one JSON object) and `--set key=value` arguments, checked against a method's
// declared options by MethodRegistry::MakeOptions.
//
// Input: line 1 picks the method ("exec" — the real exec method's options — or "all", one
// option of every type, with ranges and choices), line 2 is the options file's text (empty:
// none), every further line is one --set argument. Whatever MakeOptions accepts must read back
// with each option's typed getter, in its declared range and choices.
#include "fuzz_util.h"
#include "grop/exec_method.h"
#include "grop/json_fields.h"
#include "grop/method_registry.h"

using namespace grop;

namespace {

const MethodRegistry& Registry() {
  static const MethodRegistry r = [] {
    MethodRegistry reg;
    RegisterExecMethod(reg);
    MethodInfo info;
    info.name = "all";
    info.options = {OptionSpec::Int("count", 10, "an integer in a range", 1, 1000),
                    OptionSpec::Int("seed", 0, "any integer"),
                    OptionSpec::Double("ratio", 0.5, "a number in a range", 0, 1),
                    OptionSpec::Double("scale", 1.0, "any number"),
                    OptionSpec::Bool("flag", false, "a boolean"),
                    OptionSpec::String("mode", "fast", "one of the choices", {"fast", "slow"}),
                    OptionSpec::String("path", "", "any string")};
    reg.Register(info, [](const Options&) -> std::unique_ptr<Method> { return nullptr; });
    return reg;
  }();
  return r;
}

void CheckValues(const Options& o) {
  for (const OptionSpec& s : o.Specs()) {
    double number = 0;
    switch (s.type) {
      case OptionSpec::Type::kInt:
        number = static_cast<double>(o.Int(s.name));
        break;
      case OptionSpec::Type::kDouble:
        number = o.Double(s.name);
        if (!std::isfinite(number)) fuzz::Bug("option " + s.name + " is not finite");
        break;
      case OptionSpec::Type::kBool:
        (void)o.Bool(s.name);
        break;
      case OptionSpec::Type::kString: {
        const std::string v = o.String(s.name);
        if (!s.choices.empty() &&
            std::find(s.choices.begin(), s.choices.end(), v) == s.choices.end())
          fuzz::Bug("option " + s.name + " is not one of its choices");
        break;
      }
    }
    if (number < s.min || number > s.max) fuzz::Bug("option " + s.name + " is out of its range");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text = fuzz::AsText(data, size);
  std::vector<std::string> lines;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t nl = text.find('\n', start);
    const size_t end = nl == std::string_view::npos ? text.size() : nl;
    lines.emplace_back(text.substr(start, end - start));
    if (nl == std::string_view::npos) break;
    start = nl + 1;
  }
  lines.resize(std::max<size_t>(lines.size(), 2));
  const std::string method = lines[0] == "exec" ? "exec" : "all";
  fuzz::ExpectOnly([&] {
    Json file;
    if (!lines[1].empty()) {
      // As `grop run --options F` reads it (cmd_run.cc).
      JsonIn in("options.json");
      file = in.Parse(lines[1]);
      if (!file.is_object())
        throw UsageError("options.json: an options file must hold one JSON object");
    }
    const std::vector<std::string> sets(lines.begin() + 2, lines.end());
    const Options o = Registry().MakeOptions(method, sets, &file);
    CheckValues(o);
    (void)o.Values().dump();
  });
  return 0;
}
