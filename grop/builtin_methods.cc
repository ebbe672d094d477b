#include "grop/builtin_methods.h"

#include "grop/exec_method.h"
#include "grop/trivial_methods.h"

namespace grop {

void RegisterBuiltinMethods(MethodRegistry& registry) {
  RegisterTrivialMethods(registry);  // identity, random
  RegisterExecMethod(registry);      // exec: external-process plugins
}

}  // namespace grop
