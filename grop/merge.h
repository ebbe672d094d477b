// Joining shard results (`grop run --shard I/N`) into one results file: `grop merge`.
//
// Checks, each refused with a message naming the files: every shard has its provenance; all come
// from the same method, the same options, the same input files (sha256, where recorded: a
// learned method's weights) and the same pair list (sha256); none has a torn last
// line; together they cover the list exactly once (a pair in two shards, a pair in none, or a pair
// not in the list is refused). Writes the merged CSV in list order and its provenance, both
// atomically; the provenance is that of a complete unsharded run, with `merged_from` listing each
// shard's file, shard and sessions.
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

namespace grop {

struct MergeSummary {
  size_t rows = 0, files = 0;
};

// `pairs`: the list to check against; when absent, the path recorded in the provenance (its
// sha256 is checked either way).
MergeSummary MergeShards(const std::vector<std::filesystem::path>& shards,
                         const std::filesystem::path& out,
                         const std::optional<std::filesystem::path>& pairs);

}  // namespace grop
