#include "grop/error.h"

#include <cstdint>

namespace grop {

namespace {

// The length of the valid UTF-8 sequence that starts at s[i], or 0 when the bytes there are not
// one (a stray continuation byte, an overlong form, a surrogate, past U+10FFFF, cut short).
// Written out here because the dependencies have no UTF-8 validator with this shape: OpenCV and
// nlohmann-json only throw on a whole string, and the message must keep the valid parts as they
// are. The ranges are RFC 3629's table (section 4).
std::size_t Utf8SequenceLength(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  const std::size_t left = s.size() - i;
  const auto cont = [&](std::size_t k) { return k < left && (b(k) & 0xC0) == 0x80; };
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) return cont(1) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {
    if (!cont(1) || !cont(2)) return 0;
    if (c == 0xE0 && b(1) < 0xA0) return 0;  // overlong
    if (c == 0xED && b(1) > 0x9F) return 0;  // UTF-16 surrogates
    return 3;
  }
  if (c >= 0xF0 && c <= 0xF4) {
    if (!cont(1) || !cont(2) || !cont(3)) return 0;
    if (c == 0xF0 && b(1) < 0x90) return 0;  // overlong
    if (c == 0xF4 && b(1) > 0x8F) return 0;  // past U+10FFFF
    return 4;
  }
  return 0;
}

void AppendHex(std::string& out, unsigned char c) {
  static const char kDigits[] = "0123456789abcdef";
  out += "\\x";
  out += kDigits[c >> 4];
  out += kDigits[c & 0xF];
}

// Appends s[begin, end) escaped; a UTF-8 sequence that straddles `end` is left out whole.
// Returns where it stopped.
std::size_t AppendEscaped(std::string& out, std::string_view s, std::size_t begin,
                          std::size_t end) {
  std::size_t i = begin;
  while (i < end) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    switch (c) {
      case '\n':
        out += "\\n";
        ++i;
        continue;
      case '\r':
        out += "\\r";
        ++i;
        continue;
      case '\t':
        out += "\\t";
        ++i;
        continue;
      default:
        break;
    }
    if (c < 0x20 || c == 0x7F) {
      AppendHex(out, c);
      ++i;
      continue;
    }
    const std::size_t n = Utf8SequenceLength(s, i);
    if (n == 0) {
      AppendHex(out, c);
      ++i;
      continue;
    }
    if (i + n > end) break;
    out.append(s.substr(i, n));
    i += n;
  }
  return i;
}

}  // namespace

std::string Printable(std::string_view value, std::size_t max_bytes) {
  std::string out;
  const std::size_t end = value.size() > max_bytes ? max_bytes : value.size();
  AppendEscaped(out, value, 0, end);
  if (end < value.size()) out += "... (" + std::to_string(value.size()) + " bytes)";
  return out;
}

std::string Quoted(std::string_view value, std::size_t max_bytes) {
  // Built by appends: GCC 12 -O3 reports a false -Wrestrict for "\"" + std::string&&.
  std::string out = "\"";
  out += Printable(value, max_bytes);
  out += '"';
  return out;
}

std::string OneLine(std::string_view message) {
  std::string esc;
  AppendEscaped(esc, message, 0, message.size());
  if (esc.size() <= kMaxMessageBytes) return esc;
  // Beginning and end, cut in the escaped text (valid UTF-8, so a cut before a byte that is not a
  // continuation byte keeps it valid): the file and field come first, what was expected last.
  // head + tail + the marker fit kMaxMessageBytes, so a second OneLine leaves the result as it is.
  const auto boundary = [&](std::size_t i) {
    while (i < esc.size() && (static_cast<unsigned char>(esc[i]) & 0xC0) == 0x80) ++i;
    return i;
  };
  const std::size_t head = boundary(kMaxMessageBytes * 3 / 4 - 64);
  const std::size_t tail = boundary(esc.size() - (kMaxMessageBytes / 4 - 64));
  return esc.substr(0, head) + " [... " + std::to_string(tail - head) + " bytes left out ...] " +
         esc.substr(tail);
}

}  // namespace grop
