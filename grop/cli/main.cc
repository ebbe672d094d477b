#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "grop/cli/commands.h"

int main(int argc, char** argv) {
  // `grop train`: LibTorch's OpenMP workers spin between parallel regions by default and starve
  // the thread that makes the next batch on small machines. Measured on 2 cores (default `ours`
  // model, batch 8, 256 hypotheses): 2.7 s per step with spinning, 1.8 s with passive waiting.
  // libgomp reads OMP_WAIT_POLICY once, when it is loaded (before main), so the only in-process
  // way to set it is to run this binary again with it set. A user's own setting wins; every
  // other subcommand starts once as before.
  if (argc > 1 && std::strcmp(argv[1], "train") == 0 && !std::getenv("OMP_WAIT_POLICY")) {
    ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    ::execv("/proc/self/exe", argv);  // returns only on failure: then train as we are
  }
  return grop::cli::Main(argc, argv);
}
