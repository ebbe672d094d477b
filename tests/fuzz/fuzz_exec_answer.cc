// Fuzzes the exec plugin's answer parser (grop/exec_method.h: ParseExecAnswer, what the `exec`
// method does with each JSON Lines answer of a plugin process).
//
// Input: line 1 is the pair id the answer is for, the rest is the answer line (its newlines
// become spaces: the method reads one line). The parser must never throw, and must give an
// error row with a message for everything that is not a clean answer; a message built from
// valid UTF-8 must stay valid UTF-8 (results rows end up in `grop eval --json`).
#include <algorithm>

#include "fuzz_util.h"
#include "grop/exec_method.h"
#include "grop/json_fields.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text = fuzz::AsText(data, size);
  const size_t nl = text.find('\n');
  const std::string pair_id(text.substr(0, std::min(nl, text.size())));
  std::string line(nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1));
  std::replace(line.begin(), line.end(), '\n', ' ');
  const ExecAnswer a = ParseExecAnswer(line, pair_id);
  const Prediction& p = a.prediction;
  if (a.resync && p.status != Status::kError) fuzz::Bug("a resync that is not an error row");
  if (p.status != Status::kOk && p.message.empty()) fuzz::Bug("an error row without a message");
  // Valid UTF-8 in, valid UTF-8 out (dump throws on invalid UTF-8).
  bool valid_in = true;
  try {
    (void)Json(line).dump();
    (void)Json(pair_id).dump();
  } catch (const Json::exception&) {
    valid_in = false;
  }
  if (valid_in) {
    try {
      (void)Json(p.message).dump();
    } catch (const Json::exception&) {
      fuzz::Bug("the message is not valid UTF-8 although the answer was: " + p.message);
    }
  }
  return 0;
}
