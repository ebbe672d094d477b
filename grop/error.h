// Error types at GROP's boundaries.
//
// Bad input (a file, a flag, a plugin's answer) throws one of these with a message that names the
// file and the field, e.g. "pairs.json: pairs[12].reference.K: expected 9 numbers, got 8".
// The command line prints the message on one line and exits 1 (2 for usage errors).
#pragma once

#include <stdexcept>
#include <string>

namespace grop {

// Malformed or inconsistent content of a file.
class FormatError : public std::runtime_error {
 public:
  FormatError(const std::string& file, const std::string& field, const std::string& what)
      : std::runtime_error(Compose(file, field, what)) {}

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
  using std::runtime_error::runtime_error;
};

// A bad value given by the user (flag, option); the command line exits 2 for these.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace grop
