// Stand-ins for methods/ours/fast_verify.cc in fuzz_weights_config only: that file does not
// compile with clang 14 (target_clones on function templates is GCC-only), and the configuration
// readers the target fuzzes never score hypotheses. Calling either aborts the fuzzer.
#include "fuzz_util.h"
// The stand-ins use none of the class's fields.
#pragma clang diagnostic ignored "-Wunused-private-field"
#include "methods/ours/fast_verify.h"

namespace grop::ours {

FastVerifier::FastVerifier(OursNet&, const torch::Tensor&, const torch::Tensor&) {
  fuzz::Bug("FastVerifier is a stub in the fuzz build");
}

torch::Tensor FastVerifier::Score(const torch::Tensor&) const {
  fuzz::Bug("FastVerifier is a stub in the fuzz build");
}

}  // namespace grop::ours
