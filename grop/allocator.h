// Process-wide tuning of glibc's allocator for rendering throughput.
//
// Why: Mesa's llvmpipe allocates and frees several megabytes per frame (scene bins, tile
// buffers, vertex data). With glibc's defaults, freed memory above the trim threshold is returned
// to the kernel (trim or munmap) and the next frame page-faults it back in: on 2-core machines
// this made a 640x480 render of a 16k-face mesh about 4x slower (33 ms vs 8.4 ms for the BOP
// toolkit's renderer). Keeping freed memory in the process removes those faults.
#pragma once

#include <cstddef>

namespace grop {

// Sets, with mallopt:
//  - M_TRIM_THRESHOLD to 1 GiB: free memory at the top of a heap is kept, not returned;
//  - M_MMAP_THRESHOLD to 32 MiB (glibc's maximum on 64-bit): blocks below it come from the heap,
//    so freeing them does not munmap;
//  - M_TOP_PAD to 64 MiB: each heap extension grabs room for the next frames too.
// Idempotent and thread-safe in the sense of mallopt; call it once, early (grop::cli::Main does,
// and so do the renderer benchmarks). The price is a higher resident size: memory freed after a
// peak stays with the process until it exits. Returns false when glibc refused a setting.
bool TuneAllocatorForThroughput();

// For training (grop::learn::Train): also takes glibc's mmap out of use (M_MMAP_MAX 0) and turns
// trimming off (M_TRIM_THRESHOLD -1).
// Training tensors (hypothesis volumes, their planes and gradients) are hundreds of MB, above the
// largest mmap threshold (32 MiB), so each step mapped them and page-faulted them in afresh:
// measured on 2 cores with the default `ours` (batch 8, 256 hypotheses) 4.4 s per step before,
// 2.7 s after. With more hypotheses a step's peak passes the 1 GiB trim threshold (4.2 GiB resident
// at 1,024 a pair) and each step's frees gave the heap's top back: BM_OursTrainStep/1024/1 alone in
// its process, warm steps, 4.8-4.9 s at 1 GiB against 2.6-3.0 s at 2 GiB (December 24, 2 cores);
// and a peak above 2 GiB was given back again: with train_scoring=fast and 4,096 hypotheses a pair,
// 4.7 s a step at 2 GiB - 1 (a third of it the kernel's page faults), 1.6 s with trimming off. A
// user's MALLOC_MMAP_MAX_ and MALLOC_TRIM_THRESHOLD_ win. Returns false when glibc refused.
bool TuneAllocatorForTraining();

// Whether TuneAllocatorForThroughput() ran in this process.
bool AllocatorTuned();

}  // namespace grop
