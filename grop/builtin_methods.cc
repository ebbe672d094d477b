#include "grop/builtin_methods.h"

#include "baselines/register.h"
#include "grop/exec_method.h"
#include "grop/trivial_methods.h"
#include "methods/ours/method.h"

namespace grop {

void RegisterBuiltinMethods(MethodRegistry& registry) {
  RegisterTrivialMethods(registry);  // identity, random
  RegisterExecMethod(registry);      // exec: external-process plugins
  for (auto& [info, factory] : baselines::FeatureMatchingMethods())  // sparse, dense
    registry.Register(std::move(info), std::move(factory));
  registry.Register(ours::OursMethodInfo(), ours::CreateOursMethod);  // ours
}

}  // namespace grop
