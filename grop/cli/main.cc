#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "grop/cli/commands.h"

int main(int argc, char** argv) {
  // The subcommands that run LibTorch models (`train`, and `run`/`sweep` for the learned
  // methods) want OpenMP's passive waiting: by default LibTorch's OpenMP workers spin between
  // parallel regions and starve every other thread on small machines. Measured on this
  // project's 2-core machine: a training step of the default `ours` (batch 8, 256 hypotheses)
  // 2.7 s spinning, 1.8 s passive; with 2 threads, RelPose's 50,000-rotation pair 226 ms vs
  // 105 ms and the 3D-aware encoder and reasoning 96 ms vs 32 ms (grop_learned_bench,
  // grop_ours_bench, OMP_WAIT_POLICY=ACTIVE vs PASSIVE). libgomp reads OMP_WAIT_POLICY once,
  // when it is loaded (before main), so the only in-process way to set it is to run this binary
  // again with it set. A user's own setting wins; other subcommands start once as before.
  const bool stoppable =
      argc > 1 && (std::strcmp(argv[1], "train") == 0 || std::strcmp(argv[1], "run") == 0 ||
                   std::strcmp(argv[1], "sweep") == 0);
  if (stoppable) {
    // These commands stop cleanly on SIGINT and SIGTERM (exit 130, --resume continues) once their
    // StopOnSignals guard is up (grop/runner.h). Until then, the signals are blocked, not fatal:
    // a signal during the re-exec below (LibTorch's libraries load again, some 0.3 s) or the
    // command's first steps stays pending, and the guard, which unblocks them, receives it. The
    // mask is inherited across execv. Only the first start's loading, before main, is uncovered.
    sigset_t stop;
    sigemptyset(&stop);
    sigaddset(&stop, SIGINT);
    sigaddset(&stop, SIGTERM);
    ::sigprocmask(SIG_BLOCK, &stop, nullptr);
  }
  if (stoppable && !std::getenv("OMP_WAIT_POLICY")) {
    ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    ::execv("/proc/self/exe", argv);  // returns only on failure: then run as we are
  }
  return grop::cli::Main(argc, argv);
}
