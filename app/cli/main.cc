#include <signal.h>

#include <cstdlib>
#include <cstring>

#include "app/cli/commands.h"

int main(int argc, char** argv) {
  // The subcommands that run LibTorch models (`train`, and `run`/`sweep` for the learned
  // methods) want OpenMP's passive waiting: by default LibTorch's OpenMP workers spin between
  // parallel regions and starve every other thread on small machines. Measured on this
  // project's 2-core machine: a training step of the default `ours` (batch 8, 256 hypotheses)
  // 2.7 s spinning, 1.8 s passive; with 2 threads, RelPose's 50,000-rotation pair 226 ms vs
  // 105 ms and the 3D-aware encoder and reasoning 96 ms vs 32 ms (grop_learned_bench,
  // grop_ours_bench, OMP_WAIT_POLICY=ACTIVE vs PASSIVE). libgomp reads OMP_WAIT_POLICY once,
  // when it is loaded; `grop` does not link it: it comes with LibTorch, in the module opened
  // when a learned method is first asked for (grop/torch_module.h), so setting the variable
  // here, before any thread exists, is enough. A user's own setting wins.
  const bool stoppable =
      argc > 1 && (std::strcmp(argv[1], "train") == 0 || std::strcmp(argv[1], "run") == 0 ||
                   std::strcmp(argv[1], "sweep") == 0);
  if (stoppable) {
    // These commands stop cleanly on SIGINT and SIGTERM (exit 130, --resume continues) once their
    // StopOnSignals guard is up (grop/runner.h). Until then, the signals are blocked, not fatal:
    // a signal while LibTorch's module loads (about a second) or during the command's first
    // steps stays pending, and the guard, which unblocks them, receives it. Only the dynamic
    // loading before main is uncovered.
    sigset_t stop;
    sigemptyset(&stop);
    sigaddset(&stop, SIGINT);
    sigaddset(&stop, SIGTERM);
    ::sigprocmask(SIG_BLOCK, &stop, nullptr);
    if (!std::getenv("OMP_WAIT_POLICY")) ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  }
  return grop::cli::Main(argc, argv);
}
