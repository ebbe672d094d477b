// Fuzzes the pair lists' depth fields (grop/pair_list.h: a view's `depth` and `depth_scale`,
// docs/depth.md) through ParsePairList: a list that parses keeps every view's depth and scale
// exactly through SerializePairList, gives each named depth a scale in range, and, with every
// depth removed, hashes as the same list written without depth ever having been there (so a list
// that never named depth keeps its published hash).
#include "fuzz_util.h"
#include "grop/pair_list.h"

using namespace grop;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text = fuzz::AsText(data, size);
  fuzz::ExpectOnly(
      [&] {
        PairList list = ParsePairList(text, "fuzz.json", {.verify_seal = false});
        for (const Pair& p : list.pairs)
          for (const PairView* v : {&p.reference, &p.query}) {
            if (v->depth.empty() != (v->depth_scale == 0))
              fuzz::Bug("a depth without a scale, or a scale without a depth");
            if (!v->depth.empty() &&
                !(v->depth_scale >= kMinDepthScaleMm && v->depth_scale <= kMaxDepthScaleMm))
              fuzz::Bug("a depth scale out of range was accepted");
            if (v->extra.contains("depth") || v->extra.contains("depth_scale"))
              fuzz::Bug("depth left among the unknown fields");
          }
        const std::string written = SerializePairList(list);
        PairList back;
        try {
          back = ParsePairList(written, "written.json");
        } catch (const std::exception& e) {
          fuzz::Bug(std::string("a list with depth does not read back: ") + e.what());
        }
        for (size_t i = 0; i < list.pairs.size(); ++i)
          for (auto [a, b] : {std::pair{&list.pairs[i].reference, &back.pairs[i].reference},
                              std::pair{&list.pairs[i].query, &back.pairs[i].query}})
            if (a->depth != b->depth || a->depth_scale != b->depth_scale)
              fuzz::Bug("a view's depth changed on its way through SerializePairList");
        // Without depth: the hash of the same pairs as JSON that never had the fields.
        PairList bare = list;
        Json pairs = PairsToJson(bare.pairs);
        for (Pair& p : bare.pairs)
          for (PairView* v : {&p.reference, &p.query}) v->depth.clear(), v->depth_scale = 0;
        for (Json& p : pairs)
          for (const char* role : {"reference", "query"})
            p[role].erase("depth"), p[role].erase("depth_scale");
        if (CanonicalPairsSha256(PairsToJson(bare.pairs)) != CanonicalPairsSha256(pairs))
          fuzz::Bug("a list without depth hashes differently from one that never had it");
      },
      "fuzz.json");
  return 0;
}
