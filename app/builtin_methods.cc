#include "app/builtin_methods.h"

#include "baselines/register.h"
#include "grop/exec_method.h"
#include "grop/torch_module.h"
#include "grop/trivial_methods.h"

namespace grop {

void RegisterBuiltinMethods(MethodRegistry& registry) {
  RegisterTrivialMethods(registry);  // identity, random
  RegisterExecMethod(registry);      // exec: external-process plugins
  for (auto& [info, factory] : baselines::FeatureMatchingMethods())  // sparse, dense, inplane
    registry.Register(std::move(info), std::move(factory));
#if GROP_TORCH_METHODS  // grop/CMakeLists.txt
  // ours, relpose, regress, xfeat-lg, xfeat-dense (torch_methods.cc): in the LibTorch module,
  // loaded when one of them is first asked for (torch_module.h).
  RegisterDeferredTorchMethods(registry);
#endif
}

}  // namespace grop
