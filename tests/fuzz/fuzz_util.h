// Shared helpers of the libFuzzer targets (tests/fuzz/*.cc, scripts/fuzz.sh).
//
// Each target feeds its bytes to one parser of a user's file or a plugin's answer. What the
// parser is allowed to do with bad input is to throw one of its documented errors with a clear
// message: grop::FormatError, UsageError, IoError, or std::invalid_argument. Those are caught by
// ExpectOnly; anything else escapes and libFuzzer reports it as a crash: a nlohmann::json
// exception, std::out_of_range from std::stoi, std::bad_alloc, and of course every ASan / UBSan
// report, hang (-timeout) or leak. An expected error with an unclear message ("stoi", or one
// that does not name the file) aborts too: the user would see exactly that one line. So does one
// that quotes the input raw, so that a newline or a megabyte in a field would reach the terminal.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "grop/error.h"

namespace grop::fuzz {

// Stops the fuzzer with a message: libFuzzer saves the input as crash-*.
[[noreturn]] inline void Bug(const std::string& what) {
  std::fprintf(stderr, "fuzz: BUG: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

inline void CheckMessage(const char* kind, const std::string& message, std::string_view file) {
  // The shortest clear message names a field and what is wrong with it; the standard library's
  // own (std::stoi's "stoi") are shorter than that.
  if (message.size() < 12) Bug(std::string(kind) + " with an unclear message: \"" + message + "\"");
  // One line, whatever the input: no newline or control character, no byte that is not UTF-8,
  // bounded in length (OneLine leaves such a message as it is; grop/error.h).
  if (OneLine(message) != message)
    Bug(std::string(kind) + " that is not one bounded line: " + Quoted(message));
  if (!file.empty() && message.find(file) == std::string::npos)
    Bug(std::string(kind) + " that does not name the file " + std::string(file) + ": \"" + message +
        "\"");
}

// Runs f; the parser's documented errors are fine, everything else propagates. `file`, when not
// empty, must appear in a FormatError's message (the name the parser was given for errors).
template <typename F>
bool ExpectOnly(F&& f, std::string_view file = {}) {
  try {
    f();
    return true;
  } catch (const FormatError& e) {
    CheckMessage("FormatError", e.what(), file);
  } catch (const UsageError& e) {
    CheckMessage("UsageError", e.what(), {});
  } catch (const IoError& e) {
    CheckMessage("IoError", e.what(), {});
  } catch (const std::invalid_argument& e) {
    CheckMessage("std::invalid_argument", e.what(), {});
  }
  return false;
}

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Splits the input at each occurrence of `sep` (at most `max_parts` parts; the last part keeps
// the rest): one input drives several files or calls. Missing parts are empty.
inline std::vector<std::string> SplitParts(std::string_view text, std::string_view sep,
                                           size_t max_parts) {
  std::vector<std::string> parts;
  while (parts.size() + 1 < max_parts) {
    const size_t at = text.find(sep);
    if (at == std::string_view::npos) break;
    parts.emplace_back(text.substr(0, at));
    text.remove_prefix(at + sep.size());
  }
  parts.emplace_back(text);
  parts.resize(max_parts);
  return parts;
}

// A private temporary folder for targets that must go through files, made once per process
// and removed at exit. libFuzzer runs inputs one after another in one process, so the targets
// may reuse fixed names inside it.
inline const std::filesystem::path& TempDir() {
  static const std::filesystem::path dir = [] {
    std::string tmpl = (std::filesystem::temp_directory_path() / "grop-fuzz-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) Bug("mkdtemp failed");
    static std::filesystem::path keep = tmpl;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(keep, ec);
    });
    return std::filesystem::path(tmpl);
  }();
  return dir;
}

}  // namespace grop::fuzz
