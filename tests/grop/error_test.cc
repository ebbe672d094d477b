// Error messages stay one bounded line whatever the input quotes (grop/error.h).
#include "grop/error.h"

#include <gtest/gtest.h>

#include <string>

namespace grop {
namespace {

bool HasControlCharacter(const std::string& s) {
  for (unsigned char c : s)
    if (c < 0x20 || c == 0x7F) return true;
  return false;
}

TEST(Printable, EscapesNewlinesTabsAndOtherControlCharacters) {
  EXPECT_EQ(Printable("a\nb\rc\td"), "a\\nb\\rc\\td");
  EXPECT_EQ(Printable(std::string("x\0y", 3)), "x\\x00y");
  EXPECT_EQ(Printable("\x1b[31mred"), "\\x1b[31mred");
  EXPECT_EQ(Printable("del\x7f"), "del\\x7f");
}

TEST(Printable, KeepsValidUtf8AndEscapesInvalidBytes) {
  EXPECT_EQ(Printable("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"),
            "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80");
  EXPECT_EQ(Printable("a\xff"
                      "b"),
            "a\\xffb");
  EXPECT_EQ(Printable("\xc3"), "\\xc3");                             // cut short
  EXPECT_EQ(Printable("\xc0\xaf"), "\\xc0\\xaf");                    // overlong '/'
  EXPECT_EQ(Printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");           // a UTF-16 surrogate
  EXPECT_EQ(Printable("\xf4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80");  // past U+10FFFF
}

TEST(Printable, ShortensLongValuesAndSaysHowLongTheyWere) {
  const std::string big(1 << 20, 'x');
  const std::string p = Printable(big);
  EXPECT_EQ(p, std::string(kMaxQuotedBytes, 'x') + "... (1048576 bytes)");
  // The cut never splits a character: 199 ASCII bytes then a two-byte one.
  const std::string accents = std::string(kMaxQuotedBytes - 1, 'a') + "\xc3\xa9" + "tail";
  EXPECT_EQ(Printable(accents), std::string(kMaxQuotedBytes - 1, 'a') + "... (205 bytes)");
  EXPECT_EQ(Quoted("a\nb"), "\"a\\nb\"");
}

TEST(OneLine, BoundsAWholeMessageKeepingItsBeginningAndEnd) {
  const std::string msg = "file.csv: line 2: " + std::string(1 << 20, '\n') + " expected 6 columns";
  const std::string one = OneLine(msg);
  EXPECT_LE(one.size(), kMaxMessageBytes);
  EXPECT_FALSE(HasControlCharacter(one));
  EXPECT_EQ(one.rfind("file.csv: line 2: ", 0), 0u) << one.substr(0, 40);
  EXPECT_NE(one.find("bytes left out"), std::string::npos);
  EXPECT_EQ(one.substr(one.size() - 19), " expected 6 columns") << one.substr(one.size() - 40);
  EXPECT_EQ(OneLine(one), one);  // idempotent: the program applies it once more when printing
  EXPECT_EQ(OneLine("plain message"), "plain message");
}

TEST(ErrorTypes, AreOneLineWhateverTheyQuote) {
  const std::string nasty = std::string("a\nb\0c\xff", 6) + std::string(1 << 20, 'z');
  for (const std::string& what :
       {std::string(FormatError("f\n.json", "pairs[0]\n.id", nasty).what()),
        std::string(UsageError(nasty).what()), std::string(IoError(nasty).what())}) {
    EXPECT_FALSE(HasControlCharacter(what)) << what.substr(0, 80);
    EXPECT_LE(what.size(), kMaxMessageBytes);
    EXPECT_EQ(OneLine(what), what);
  }
  EXPECT_EQ(std::string(FormatError("f\n.json", "id", "bad").what()), "f\\n.json: id: bad");
}

}  // namespace
}  // namespace grop
