// Fuzzes the pair-list parser (grop/pair_list.h: ParsePairList, what ReadPairList and `grop pairs
// seal` run on a user's file), with and without the seal check. A list that parses must also
// survive the way back: SerializePairList (what `grop pairs seal` writes) read again with the
// seal verified gives the same pairs and hash.
#include "fuzz_util.h"
#include "grop/pair_list.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text = fuzz::AsText(data, size);
  for (const bool seal : {true, false}) {
    fuzz::ExpectOnly(
        [&] {
          PairList list = ParsePairList(text, "fuzz.json", {.verify_seal = seal});
          const std::string written = SerializePairList(list);
          PairList back;
          try {
            back = ParsePairList(written, "written.json");
          } catch (const std::exception& e) {
            fuzz::Bug(std::string("a list SerializePairList wrote does not read back: ") +
                      e.what());
          }
          if (back.sha256 != list.sha256 || back.pairs.size() != list.pairs.size())
            fuzz::Bug("a list changed on its way through SerializePairList");
          for (size_t i = 0; i < back.pairs.size(); ++i)
            if (back.IndexOf(back.pairs[i].id) != static_cast<int>(i))
              fuzz::Bug("IndexOf disagrees with the pairs' order");
          (void)back.Objects();
        },
        "fuzz.json");
  }
  return 0;
}
