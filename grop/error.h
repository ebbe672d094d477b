// Error types at GROP's boundaries.
//
// Bad input (a file, a flag, a plugin's answer) throws one of these with a message that names the
// file and the field, e.g. "pairs.json: pairs[12].reference.K: expected 9 numbers, got 8".
// The command line prints the message on one line and exits 1 (2 for usage errors).
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace grop {

// How much of one quoted value a message keeps (Printable), and of a whole message (OneLine).
inline constexpr std::size_t kMaxQuotedBytes = 200;
inline constexpr std::size_t kMaxMessageBytes = 4096;

// A value taken from input (a field, a name, a path), made fit to quote in a one-line message:
// newlines, tabs and other control characters become C escapes (\n, \t, \x00), bytes that are
// not part of valid UTF-8 become \xHH (valid UTF-8, accents and all, stays as it is), and a value
// longer than `max_bytes` keeps its first `max_bytes` and says how long it was
// ("abc... (1048576 bytes)"). Every message that quotes input goes through this one helper, so
// that no input can make an error span two lines or flood a terminal.
std::string Printable(std::string_view value, std::size_t max_bytes = kMaxQuotedBytes);

// Printable(value) between double quotes, the usual way a message quotes a value.
std::string Quoted(std::string_view value, std::size_t max_bytes = kMaxQuotedBytes);

// A whole message on one line: the same escapes as Printable, and one longer than
// kMaxMessageBytes keeps its beginning and its end (where the "expected ..." part is) with the
// count of bytes left out between them. Every error type below applies it to its message, and the
// program applies it to whatever else it prints as an error (a library's exception), so an error
// is one line whatever the input. Idempotent: a message already so is unchanged.
std::string OneLine(std::string_view message);

// Malformed or inconsistent content of a file.
class FormatError : public std::runtime_error {
 public:
  FormatError(const std::string& file, const std::string& field, const std::string& what)
      : std::runtime_error(OneLine(Compose(file, field, what))) {}

 private:
  static std::string Compose(const std::string& file, const std::string& field,
                             const std::string& what) {
    std::string m = file;
    if (!field.empty()) m += (m.empty() ? "" : ": ") + field;
    return m + (m.empty() ? "" : ": ") + what;
  }
};

// A file that cannot be opened, read or written.
class IoError : public std::runtime_error {
 public:
  explicit IoError(const std::string& what) : std::runtime_error(OneLine(what)) {}
};

// A bad value given by the user (flag, option); the command line exits 2 for these.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& what) : std::runtime_error(OneLine(what)) {}
};

}  // namespace grop
